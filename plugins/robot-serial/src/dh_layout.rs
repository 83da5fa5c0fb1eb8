//! The standard D-H layout of a chain read from another source (a URDF),
//! when its joint frames admit one: every joint axis is +z of its frame and
//! every fixed transform between joints is `Tz(d) Tx(a) Rx(α) · Rz(θ₀)`.
//! The layout has the same joint variables and the same FK (checked), so
//! the closed-form solvers written for D-H rows (the 5-DOF arm, §5.3.1)
//! serve such a model too. A URDF written from a `robot.ron`
//! ([`to_urdf`](crate::urdf::to_urdf)) always has one.

use nalgebra::{Isometry3, Rotation3, Vector3};

use crate::chain::{Chain, JointKind};
use crate::dh::DhRow;
use crate::kinematics::end_effector;

const TOL: f64 = 1e-9;

/// `M = Tz(d) Tx(a) Rx(α) · Rz(θ₀)` → `(d, a, α, θ₀)`, if `M` has that form.
fn split(m: &Isometry3<f64>) -> Option<(f64, f64, f64, f64)> {
    let r = m.rotation.to_rotation_matrix();
    let t = m.translation.vector;
    // Rx(α) Rz(θ₀) keeps x·… : its z column is (0, −sin α, cos α), and the
    // translation of Tz(d) Tx(a) is (a, 0, d).
    if r[(0, 2)].abs() > TOL || t.y.abs() > TOL {
        return None;
    }
    let alpha = (-r[(1, 2)]).atan2(r[(2, 2)]);
    let rz = Rotation3::from_axis_angle(&Vector3::x_axis(), -alpha) * r;
    if (rz[(2, 2)] - 1.0).abs() > TOL {
        return None;
    }
    Some((t.z, t.x, alpha, rz[(1, 0)].atan2(rz[(0, 0)])))
}

/// The D-H layout of `chain` and its rows, or `None` when the chain has no
/// such layout (or its FK differs from the chain's by more than 1e-9 m / rad
/// at test configurations).
pub fn dh_layout(chain: &Chain) -> Option<(Chain, Vec<DhRow>)> {
    let n = chain.dof();
    if n == 0 || chain.elements.iter().any(|e| e.kind != JointKind::Revolute || (e.axis.into_inner() - Vector3::z()).norm() > TOL) {
        return None;
    }
    let mut layout = chain.clone();
    let mut rows = Vec::with_capacity(n);
    // Joint 1: its fixed transform joins the base.
    layout.base = chain.base * chain.elements[0].origin;
    layout.elements[0].origin = Isometry3::identity();
    let mut theta = chain.elements[0].offset;
    for i in 1..n {
        let (d, a, alpha, theta0) = split(&chain.elements[i].origin)?;
        rows.push(DhRow { kind: JointKind::Revolute, theta, d, a, alpha });
        let post = Isometry3::translation(0.0, 0.0, d) * Isometry3::translation(a, 0.0, 0.0) * Isometry3::rotation(Vector3::x() * alpha);
        layout.elements[i].origin = post;
        layout.elements[i].offset = chain.elements[i].offset + theta0;
        theta = layout.elements[i].offset;
    }
    // The last row from the flange when it has the form, else zero (the
    // flange keeps the rest; the solvers read the last row's θ only).
    let last = match split(&chain.flange) {
        Some((d, a, alpha, theta0)) if theta0.abs() < TOL => DhRow { kind: JointKind::Revolute, theta, d, a, alpha },
        _ => DhRow { kind: JointKind::Revolute, theta, d: 0.0, a: 0.0, alpha: 0.0 },
    };
    rows.push(last);
    // The same FK at a few configurations inside the ranges.
    for k in 0..5 {
        let q: Vec<f64> = chain
            .limits
            .joints()
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let u = (0.37 * (k * n + j + 1) as f64).fract();
                l.position_min + u * (l.position_max - l.position_min)
            })
            .collect();
        let (a, b) = (end_effector(chain, &q), end_effector(&layout, &q));
        if (a.translation.vector - b.translation.vector).norm() > TOL || a.rotation.angle_to(&b.rotation) > TOL {
            return None;
        }
    }
    Some((layout, rows))
}
