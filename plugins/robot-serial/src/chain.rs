//! The one internal representation every model source is converted to: a
//! serial chain of bodies, each attached to its parent by a fixed transform
//! followed by a one-axis joint.
//!
//! Body `i` (1-based, as in D-H tables) has the frame `J_i`:
//!
//! ```text
//! T_B_J0 = base
//! T_B_Ji = T_B_J(i-1) · origin_i · motion_i(q_i + offset_i)
//! ```
//!
//! where `motion_i` is a rotation about (revolute) or translation along
//! (prismatic) the unit `axis_i`, expressed in `J_i`. Inertial data is stored in
//! `J_i`. The frame *reported* as link `i` is `T_B_Ji · link_offset_i` (the D-H
//! frame `i` for a D-H model, the URDF child link for a URDF model), the flange
//! is `T_B_Jn · flange` and the end-effector is `T_B_F · tool`.
//!
//! A standard D-H row `A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)` (Craig's *distal*
//! or "standard" convention, the one of Table 6-1) becomes `origin_i = post_(i-1)`,
//! `motion_i = Rz(q_i + θ_offset_i)`, `link_offset_i = post_i = Tz(d_i) Tx(a_i) Rx(α_i)`.
//! A URDF joint becomes `origin_i` = the joint's `<origin>` (times the fixed
//! joints in between), `link_offset_i = I`.

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};
use rpar_sdk::robot::LinkGeometry;
use rpar_sdk::{Friction, Limits};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// Largest number of movable joints; the dynamics use stack scratch of this size.
pub const MAX_DOF: usize = 16;

/// Kind of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the axis (rad).
    Revolute,
    /// Translation along the axis (m).
    Prismatic,
}

/// Mass properties of one body, in its joint frame `J_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in `J_i` (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the axes of `J_i` (kg·m²).
    pub inertia: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass, no inertia.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// The same body described in a frame `P` with `T_P_this = iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Self {
        let r = iso.rotation.to_rotation_matrix().into_inner();
        Self {
            mass: self.mass,
            com: iso.transform_point(&self.com.into()).coords,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// Rigidly merges `other` (same frame) into `self` (parallel-axis theorem).
    pub fn merged(&self, other: &Self) -> Self {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Self {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: self.inertia + other.inertia,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Self| {
            let d = b.com - com;
            b.inertia + b.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        Self {
            mass: m,
            com,
            inertia: shift(self) + shift(other),
        }
    }

    /// Checks mass ≥ 0, finite values and a symmetric positive semi-definite
    /// inertia. The triangle inequalities of principal moments are *not*
    /// required: Table 6-2 violates them (link 1: (0, 0.05, 0); link 3:
    /// 0.02 + 0.20 < 0.30), and those are the thesis' data.
    pub fn validate(&self, location: &str) -> Result<(), ModelError> {
        if !(self.mass.is_finite() && self.mass >= 0.0) {
            return Err(ModelError::invalid(location, format!("mass {} must be finite and ≥ 0", self.mass)));
        }
        if !self.com.iter().chain(self.inertia.iter()).all(|v| v.is_finite()) {
            return Err(ModelError::invalid(location, "centre of mass or inertia is not finite"));
        }
        let i = &self.inertia;
        let tol = 1e-12 * (1.0 + i.abs().max());
        if (i - i.transpose()).abs().max() > tol {
            return Err(ModelError::invalid(location, "inertia tensor is not symmetric"));
        }
        let eig = i.symmetric_eigenvalues();
        if eig.iter().any(|&e| e < -tol) {
            return Err(ModelError::invalid(location, "inertia tensor is not positive semi-definite"));
        }
        Ok(())
    }
}

/// One movable joint and the body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// `T_J(i-1)_origin`: fixed transform from the parent body frame.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in `J_i` (equal in the origin frame: the motion leaves it fixed).
    pub axis: Unit<Vector3<f64>>,
    /// Joint-coordinate offset: the motion is by `q + offset`.
    pub offset: f64,
    /// `T_Ji_Li`: from the body frame to the reported link frame.
    pub link_offset: Isometry3<f64>,
    /// Mass properties of the body, in `J_i`.
    pub inertia: BodyInertia,
    /// Reflected rotor inertia `I_m · r²` (kg·m²), added to `M_ii`.
    pub rotor_inertia: f64,
    /// Joint friction.
    pub friction: Friction,
}

/// A serial chain: the common model of D-H and URDF robots.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// Model name.
    pub name: String,
    /// `T_B_J0`.
    pub base: Isometry3<f64>,
    /// The movable joints from the base outwards.
    pub elements: Vec<Element>,
    /// `T_Jn_F`.
    pub flange: Isometry3<f64>,
    /// `T_F_E`, the tool transform.
    pub tool: Isometry3<f64>,
    /// Gravity in B (m/s²).
    pub gravity: Vector3<f64>,
    /// Joint limits.
    pub limits: Limits,
    /// Collision shapes per link, offsets in the *reported* link frames (0 = base, in B).
    pub geometry: Vec<LinkGeometry>,
    /// Display shapes, as `geometry`; empty: draw the collision shapes.
    pub visuals: Vec<LinkGeometry>,
    /// What loading noticed but got past (e.g. a visual mesh drawn as a placeholder).
    pub warnings: Vec<String>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.elements.len()
    }

    /// Validates the whole chain: sizes, finiteness, inertias, limits.
    pub fn validate(&self) -> Result<(), ModelError> {
        let n = self.dof();
        if n == 0 {
            return Err(ModelError::invalid("chain", "robot has no movable joint"));
        }
        if n > MAX_DOF {
            return Err(ModelError::TooManyJoints { got: n, max: MAX_DOF });
        }
        if self.limits.dof() != n {
            return Err(ModelError::invalid("limits", format!("{} limits for {n} joints", self.limits.dof())));
        }
        let iso_ok = |iso: &Isometry3<f64>| {
            iso.translation.vector.iter().chain(iso.rotation.coords.iter()).all(|v| v.is_finite())
        };
        for (what, iso) in [("base", &self.base), ("flange", &self.flange), ("tool", &self.tool)] {
            if !iso_ok(iso) {
                return Err(ModelError::invalid(what, "transform is not finite"));
            }
        }
        if !self.gravity.iter().all(|v| v.is_finite()) {
            return Err(ModelError::invalid("gravity", "not finite"));
        }
        for (i, e) in self.elements.iter().enumerate() {
            let loc = format!("joint {} ({})", i + 1, e.name);
            if !iso_ok(&e.origin) || !iso_ok(&e.link_offset) || !e.axis.iter().all(|v| v.is_finite()) || !e.offset.is_finite() {
                return Err(ModelError::invalid(loc, "transform, axis or offset is not finite"));
            }
            e.inertia.validate(&loc)?;
            let f = &e.friction;
            if !(e.rotor_inertia.is_finite() && e.rotor_inertia >= 0.0) {
                return Err(ModelError::invalid(loc, "rotor inertia must be finite and ≥ 0"));
            }
            if !(f.coulomb.is_finite() && f.coulomb >= 0.0 && f.viscous.is_finite() && f.viscous >= 0.0) {
                return Err(ModelError::invalid(loc, "friction coefficients must be finite and ≥ 0"));
            }
        }
        for g in self.geometry.iter().chain(&self.visuals) {
            if g.link > n {
                return Err(ModelError::invalid("geometry", format!("link index {} > {n}", g.link)));
            }
        }
        Ok(())
    }
}
