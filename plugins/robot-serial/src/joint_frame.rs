//! The joint-frame convention the dynamics kernels are instantiated for:
//! how a joint's transform is formed and how its motion subspace `S`
//! (revolute `[a; 0]`, prismatic `[0; a]`, a = the joint axis) acts.
//!
//! [`GeneralFrame`] takes any axis and origin. [`DhFrame`] is the D-H
//! convention (twisted origin `Rx(α)`, axis = body z): its rotations are
//! [`DhRotation`]s and every product with `S` picks or swaps components
//! instead of multiplying by the axis. Both give the same numbers to
//! round-off; [`FastChain::dh_form`](crate::rnea::FastChain) says which applies.

use nalgebra::Vector3;

use crate::joint_rotation::{DhRotation, JointRotation, Twist};
use crate::rnea::{FastJoint, dh_transform, joint_transform};
use crate::spatial::RigidInertia;

/// A joint-frame convention.
pub trait JointFrame {
    /// The joint rotation's form.
    type Rotation: JointRotation;
    /// `(R_i, p_i)` of joint `j` at the joint value `qi`.
    fn transform(j: &FastJoint, qi: f64) -> (Self::Rotation, Vector3<f64>);
    /// `a x`, a = the joint axis.
    fn scaled_axis(j: &FastJoint, x: f64) -> Vector3<f64>;
    /// `S x`, as motion `[ω; v]`.
    #[inline(always)]
    fn along_axis(j: &FastJoint, x: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (z, a) = (Vector3::zeros(), Self::scaled_axis(j, x));
        if j.prismatic { (z, a) } else { (a, z) }
    }
    /// `Sᵀ F` for the force `[n; f]`.
    fn project(j: &FastJoint, n: &Vector3<f64>, f: &Vector3<f64>) -> f64;
    /// `I S` for a rigid inertia.
    fn times_axis(ic: &RigidInertia, j: &FastJoint) -> (Vector3<f64>, Vector3<f64>);
    /// `w × (a x)`, a = the joint axis.
    fn cross_axis(j: &FastJoint, w: &Vector3<f64>, x: f64) -> Vector3<f64>;
    /// The velocity-product acceleration `v ×m S q̇` of a body moving at
    /// `[ω; v]`: `[ω × a q̇; v × a q̇]` (revolute), `[0; ω × a q̇]` (prismatic).
    #[inline(always)]
    fn velocity_product(j: &FastJoint, w: &Vector3<f64>, v: &Vector3<f64>, qd: f64) -> (Vector3<f64>, Vector3<f64>) {
        if j.prismatic { (Vector3::zeros(), Self::cross_axis(j, w, qd)) } else { (Self::cross_axis(j, w, qd), Self::cross_axis(j, v, qd)) }
    }
}

/// Any axis and origin: the transform as a matrix.
pub struct GeneralFrame;

impl JointFrame for GeneralFrame {
    type Rotation = nalgebra::Matrix3<f64>;

    #[inline(always)]
    fn transform(j: &FastJoint, qi: f64) -> (Self::Rotation, Vector3<f64>) {
        joint_transform(j, qi)
    }

    #[inline(always)]
    fn scaled_axis(j: &FastJoint, x: f64) -> Vector3<f64> {
        j.axis * x
    }

    #[inline(always)]
    fn project(j: &FastJoint, n: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
        crate::spatial::project(j, n, f)
    }

    #[inline(always)]
    fn times_axis(ic: &RigidInertia, j: &FastJoint) -> (Vector3<f64>, Vector3<f64>) {
        crate::spatial::rigid_times_axis(ic, j)
    }

    #[inline(always)]
    fn cross_axis(j: &FastJoint, w: &Vector3<f64>, x: f64) -> Vector3<f64> {
        w.cross(&j.axis) * x
    }
}

/// The D-H convention: twisted origin, axis = body z.
pub struct DhFrame;

/// `a × (x e_z)`.
#[inline(always)]
fn cross_z(a: &Vector3<f64>, x: f64) -> Vector3<f64> {
    Vector3::new(a.y * x, -a.x * x, 0.0)
}

impl JointFrame for DhFrame {
    type Rotation = DhRotation;

    #[inline(always)]
    fn transform(j: &FastJoint, qi: f64) -> (Self::Rotation, Vector3<f64>) {
        debug_assert!(j.twist.is_some() && j.axis_is_z, "DhFrame on a joint not in D-H form");
        dh_transform(j, j.twist.unwrap_or(Twist::NONE), qi)
    }

    #[inline(always)]
    fn scaled_axis(_: &FastJoint, x: f64) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, x)
    }

    #[inline(always)]
    fn project(j: &FastJoint, n: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
        if j.prismatic { f.z } else { n.z }
    }

    #[inline(always)]
    fn times_axis(ic: &RigidInertia, j: &FastJoint) -> (Vector3<f64>, Vector3<f64>) {
        if j.prismatic {
            (Vector3::new(ic.h.y, -ic.h.x, 0.0), Vector3::new(0.0, 0.0, ic.m))
        } else {
            (ic.a.column(2).into_owned(), Vector3::new(-ic.h.y, ic.h.x, 0.0))
        }
    }

    #[inline(always)]
    fn cross_axis(_: &FastJoint, w: &Vector3<f64>, x: f64) -> Vector3<f64> {
        cross_z(w, x)
    }
}
