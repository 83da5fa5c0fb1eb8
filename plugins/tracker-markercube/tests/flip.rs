//! The planar flip of a single marker seen by both cameras: the estimator
//! must return the true branch or nothing, never the mirrored pose.

use nalgebra::{Isometry3, Point2, Point3, Translation3, Unit, UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpar_tracker_markercube::detect::Detection;
use rpar_tracker_markercube::pose::CubePoseEstimator;
use rpar_tracker_markercube::stereo_rig::Side;
use rpar_tracker_markercube::{CubeModel, StereoRig};

/// A detection of marker `id` with corners `corners_c` (in C), pixel noise added.
fn detection(rig: &StereoRig, side: Side, id: i32, corners_c: &[Point3<f64>; 4], noise: &[Vector2<f64>; 4]) -> Option<Detection> {
    let mut pixels = [Point2::origin(); 4];
    let mut normalized = [Vector2::zeros(); 4];
    for k in 0..4 {
        let p = rig.project(side, &corners_c[k])? + noise[k];
        if !rig.in_image(&p, 5.0) {
            return None;
        }
        pixels[k] = p;
        normalized[k] = rig.camera(side).pixel_to_normalized(p);
    }
    Some(Detection { id, pixels, normalized, refined: true, edge_rms_px: 0.1 })
}

/// Counts of one scenario.
#[derive(Debug, Default)]
struct Counts {
    cases: usize,
    found: usize,
    /// Found poses whose marker normal is nearer the mirrored normal than the true one.
    flipped: usize,
    worst_flip_tip_mm: f64,
}

/// Marker 0 alone, seen by both cameras at 1.0–1.6 m, tilted 10–60° from
/// facing the left camera; corner noise `sigma_px` (uniform, that σ) in both
/// views, and `shift_px` added to corner 0 of the right view along the
/// baseline (a corner spoilt by an occluding finger: the triangulation
/// still passes, only that corner's depth is wrong).
fn single_marker_flips(sigma_px: f64, shift_px: f64, cases: usize) -> Counts {
    let rig = StereoRig::bumblebee2_like();
    let cube = CubeModel::default_probe();
    let est = CubePoseEstimator::new(rig.clone(), cube.clone()).expect("estimator");
    let m0 = cube.marker(0).expect("marker 0").clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut c = Counts::default();
    while c.cases < cases {
        let z = rng.random_range(1.0..1.6);
        let pos = Vector3::new(rng.random_range(-0.3..0.3) * z, rng.random_range(-0.2..0.2) * z, z);
        let tilt = rng.random_range(10.0f64..60.0).to_radians();
        let az = rng.random_range(0.0..std::f64::consts::TAU);
        let spin = rng.random_range(0.0..std::f64::consts::TAU);
        let to_cam = -pos.normalize();
        let face = UnitQuaternion::rotation_between(&Vector3::z(), &to_cam).expect("not opposite");
        let axis = Unit::new_normalize(Vector3::new(az.cos(), az.sin(), 0.0));
        let r_c_m = face * UnitQuaternion::from_axis_angle(&axis, tilt) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin);
        let t_c_t = Isometry3::from_parts(Translation3::from(pos), r_c_m) * m0.pose.inverse();
        let corners_c = m0.corners.map(|p| t_c_t.transform_point(&p));
        let mut noise = || [0; 4].map(|_| Vector2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * (sigma_px * 12f64.sqrt()));
        let nl = noise();
        let mut nr = noise();
        nr[0].x += shift_px;
        let (Some(l), Some(r)) = (detection(&rig, Side::Left, 0, &corners_c, &nl), detection(&rig, Side::Right, 0, &corners_c, &nr)) else {
            continue;
        };
        c.cases += 1;
        let Some(p) = est.solve([vec![l], vec![r]]).pose else { continue };
        c.found += 1;
        let n_true = t_c_t.rotation * m0.normal();
        let n_mirror = to_cam * (2.0 * n_true.dot(&to_cam)) - n_true;
        let n_est = p.rotation * m0.normal();
        if n_est.angle(&n_mirror) < n_est.angle(&n_true) {
            c.flipped += 1;
            let tip = (cube.tip_pose(&p).translation.vector - cube.tip_pose(&t_c_t).translation.vector).norm() * 1e3;
            c.worst_flip_tip_mm = c.worst_flip_tip_mm.max(tip);
        }
    }
    c
}

#[test]
fn single_marker_in_both_views_is_not_reported_flipped() {
    // Typical rendered corner noise (the synthetic sequences fit to 0.02–0.15 px).
    let clean = single_marker_flips(0.1, 0.0, 1000);
    // Noisier corners: the 120 mm baseline hardly separates the branches.
    let noisy = single_marker_flips(0.3, 0.0, 1000);
    // One spoilt corner in the right view.
    let spoilt = single_marker_flips(0.1, 4.0, 1000);
    println!("single marker in both views: clean {clean:?}\n  noisy {noisy:?}\n  spoilt corner {spoilt:?}");
    assert_eq!(clean.flipped, 0, "{clean:?}");
    assert!(clean.found * 100 >= 95 * clean.cases, "clear cases must still be tracked: {clean:?}");
    assert!(noisy.flipped * 1000 <= 5 * noisy.cases, "{noisy:?}");
    assert!(spoilt.flipped * 1000 <= 5 * spoilt.cases, "{spoilt:?}");
}
