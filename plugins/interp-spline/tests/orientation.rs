//! Orientation interpolation (§5.3.4.2, eq. 5.6–5.7).

use nalgebra::{UnitQuaternion, Vector3};
use rpar_interp_spline::orientation::{RotationEnds, SphericalCubic};

fn keys() -> (Vec<f64>, Vec<UnitQuaternion<f64>>) {
    let params = vec![0.0, 0.15, 0.5, 0.6, 1.0];
    let q = vec![
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0),
        UnitQuaternion::from_euler_angles(0.4, -0.2, 0.9),
        UnitQuaternion::from_euler_angles(0.1, 0.6, 2.0),
        UnitQuaternion::from_euler_angles(-0.3, 0.5, 2.6),
        UnitQuaternion::from_euler_angles(0.2, 0.1, -2.9),
    ];
    (params, q)
}

#[test]
fn spherical_cubic_passes_through_keys_with_unit_norm() {
    let (params, q) = keys();
    for ends in [RotationEnds::Free, RotationEnds::Zero] {
        let sc = SphericalCubic::fit(&params, &q, ends).expect("valid");
        for (t, k) in params.iter().zip(&q) {
            assert!(sc.eval(*t).angle_to(k) < 1e-12, "{ends:?} at {t}");
        }
        for i in 0..=1000 {
            let r = sc.eval(i as f64 / 1000.0);
            assert!((r.quaternion().norm() - 1.0).abs() < 1e-12);
        }
        if ends == RotationEnds::Zero {
            // One-sided difference over 1e-6: O(h) of the angular acceleration.
            assert!(sc.angular_velocity(0.0).norm() < 1e-3);
            assert!(sc.angular_velocity(1.0).norm() < 1e-3);
        }
    }
}

#[test]
fn spherical_cubic_is_c1_at_keys() {
    let (params, q) = keys();
    let sc = SphericalCubic::fit(&params, &q, RotationEnds::Free).expect("valid");
    let h = 1e-7;
    for &t in &params[1..params.len() - 1] {
        let left = sc.eval(t - h);
        let right = sc.eval(t + h);
        let at = sc.eval(t);
        // Continuous value (and quaternion sign).
        assert!(at.coords.dot(&left.coords) > 0.0 && at.coords.dot(&right.coords) > 0.0);
        // One-sided body angular velocities agree.
        let wl = (left.inverse() * at).scaled_axis() / h;
        let wr = (at.inverse() * right).scaled_axis() / h;
        assert!((wl - wr).norm() < 1e-4 * (1.0 + wl.norm()), "at {t}: {wl} vs {wr}");
    }
}

#[test]
fn shortest_arc_handles_q_and_minus_q() {
    let (params, q) = keys();
    let flipped: Vec<UnitQuaternion<f64>> = q
        .iter()
        .enumerate()
        .map(|(i, k)| if i % 2 == 1 { UnitQuaternion::new_unchecked(-k.into_inner()) } else { *k })
        .collect();
    let a = SphericalCubic::fit(&params, &q, RotationEnds::Free).expect("valid");
    let b = SphericalCubic::fit(&params, &flipped, RotationEnds::Free).expect("valid");
    let mut prev = b.eval(0.0);
    for i in 0..=2000 {
        let s = i as f64 / 2000.0;
        let (ra, rb) = (a.eval(s), b.eval(s));
        assert!(ra.angle_to(&rb) < 1e-9, "same rotations at {s}");
        // No jump and no long way round: small steps, continuous sign.
        assert!(prev.angle_to(&rb) < 0.05, "step at {s}");
        assert!(prev.coords.dot(&rb.coords) > 0.0, "sign continuity at {s}");
        prev = rb;
    }
    // Two keys 170° apart about z, the second given as −q: the path turns
    // through 170°, never 190°.
    let q1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 170f64.to_radians());
    let sc = SphericalCubic::fit(&[0.0, 1.0], &[UnitQuaternion::identity(), UnitQuaternion::new_unchecked(-q1.into_inner())], RotationEnds::Free)
        .expect("valid");
    let mid = sc.eval(0.5);
    assert!((mid.angle() - 85f64.to_radians()).abs() < 1e-9, "{}", mid.angle().to_degrees());
}

#[test]
fn too_few_keys_are_an_error() {
    assert!(SphericalCubic::fit(&[0.0], &[UnitQuaternion::identity()], RotationEnds::Free).is_err());
}
