//! Spatial algebra in 3×3 blocks (Featherstone, *Rigid Body Dynamics
//! Algorithms*, ch. 2) for the mass matrix and the forward dynamics.
//!
//! Motion vectors `[ω; v]`, force vectors `[n; f]`, in body coordinates. The
//! transform parent → body is `X = [E 0; −E[p]× E]` with `E = Rᵀ` (R: body
//! axes in the parent, p: body origin in the parent, as [`crate::rnea::Kin`]).
//! It is never formed as a 6×6 matrix: a force goes to the parent as
//! `Xᵀ f = [R n + p × (R f); R f]`, a rigid inertia as its ten parameters
//! ([`RigidInertia::to_parent`]).

use nalgebra::{Matrix3, Vector3};

use crate::joint_rotation::JointRotation;
use crate::rnea::FastJoint;

/// A rigid body's spatial inertia about a body origin, by its ten
/// parameters: mass m, first moment h = m c, rotational inertia A about the
/// origin (`[A [h]×; [h]×ᵀ m·1]`). A composite of rigid bodies is rigid,
/// so the mass matrix's subtree inertias stay in this form, whose transform
/// to the parent is much cheaper than the general congruence:
///
/// ```text
/// m'' = m,   h'' = h' + m p,   A'' = A' − (h' pᵀ + p h'ᵀ) + 2 (p·h') 1 − m (p pᵀ − |p|² 1)
/// ```
///
/// with `h' = R h`, `A' = R A Rᵀ` (from `[a]×[b]× = b aᵀ − (a·b) 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub m: f64,
    /// First moment m·c (kg·m).
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin (kg·m²).
    pub a: Matrix3<f64>,
}

impl RigidInertia {
    /// No mass.
    pub const ZERO: Self = Self { m: 0.0, h: Vector3::new(0.0, 0.0, 0.0), a: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) };

    /// The sum of two inertias about the same origin.
    #[inline]
    pub fn plus(&self, o: &Self) -> Self {
        Self { m: self.m + o.m, h: self.h + o.h, a: self.a + o.a }
    }

    /// `I·[ω; v] = [A ω + h × v; m v − h × ω]`.
    #[inline]
    pub fn mul(&self, w: &Vector3<f64>, v: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.a * w + self.h.cross(v), v * self.m - self.h.cross(w))
    }

    /// `Xᵀ I X` for the transform of (R, p).
    #[inline(always)]
    pub fn to_parent(&self, r: &impl JointRotation, p: &Vector3<f64>) -> Self {
        let h1 = r.rotate(&self.h);
        let a1 = r.rotate_symmetric(&self.a);
        let diag = 2.0 * p.dot(&h1) + self.m * p.norm_squared();
        // The six distinct entries of the symmetric result.
        let e = |i: usize, j: usize| a1[(i, j)] - (h1[i] * p[j] + p[i] * h1[j]) - self.m * p[i] * p[j];
        let (a00, a11, a22) = (e(0, 0) + diag, e(1, 1) + diag, e(2, 2) + diag);
        let (a01, a02, a12) = (e(0, 1), e(0, 2), e(1, 2));
        Self { m: self.m, h: h1 + p * self.m, a: Matrix3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22) }
    }
}

/// Spatial force cross product `v ×f f` for `v = [ω; vl]`, `f = [n; fl]`.
#[inline]
pub fn cross_force(w: &Vector3<f64>, vl: &Vector3<f64>, n: &Vector3<f64>, fl: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (w.cross(n) + vl.cross(fl), w.cross(fl))
}

/// `Xᵀ f` for the transform of (R, p): a force `[n; f]` on the body, seen
/// from the parent: `[R n + p × (R f); R f]`.
#[inline]
pub fn force_to_parent(r: &impl JointRotation, p: &Vector3<f64>, n: &Vector3<f64>, f: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let rf = r.rotate(f);
    (r.rotate(n) + p.cross(&rf), rf)
}

/// `S_jᵀ F`: the joint's share of the force `[n; f]` (n·axis revolute, f·axis prismatic).
#[inline]
pub fn project(j: &FastJoint, n: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
    if j.prismatic { j.axis.dot(f) } else { j.axis.dot(n) }
}

/// `I S_j` for a rigid inertia: `[A s; s × h]` (revolute) or `[h × s; m s]` (prismatic).
#[inline]
pub fn rigid_times_axis(ic: &RigidInertia, j: &FastJoint) -> (Vector3<f64>, Vector3<f64>) {
    let s = &j.axis;
    if j.prismatic {
        (ic.h.cross(s), s * ic.m)
    } else if j.axis_is_z {
        (ic.a.column(2).into_owned(), Vector3::new(-ic.h.y, ic.h.x, 0.0))
    } else {
        (ic.a * s, s.cross(&ic.h))
    }
}

/// A joint body's own rigid inertia about its origin.
#[inline]
pub fn body_inertia(j: &FastJoint) -> RigidInertia {
    RigidInertia { m: j.mass, h: j.com * j.mass, a: j.inertia_origin }
}
