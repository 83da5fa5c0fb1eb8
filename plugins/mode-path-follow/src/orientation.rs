//! End-effector orientation at the control points (§5.3.4.1) and along the
//! curve (§5.3.4.2, eq. 5.6).
//!
//! * **Reduced wrist** ([`WristModel::Reduced`], a [`SerialRobot`] with the
//!   Scorbot-type 5-DOF structure): the probe pose is mapped by
//!   [`SerialRobot::reduce_pose`] (§5.3.1); the EE axis then lies in the arm
//!   plane Π₀ of the point (the vertical plane through the point at the
//!   shoulder offset δ from the base axis), so it is the angle β to the base
//!   z-axis, `W = cos β ẑ + sin β r̂` (eq. 5.6), with `r̂` the horizontal
//!   in-plane direction away from the base axis. β is a cubic spline in the
//!   normalised arc length `a` (the parameter of eq. 5.4). The roll about the
//!   (axis-symmetric) tool is not a task variable: the EE y-axis is kept along
//!   ±(plane normal), sign from the first control point's probe pose, so the
//!   roll joint stays put.
//! * **Full wrist** ([`WristModel::Full`], any other robot, or a robot that is
//!   not a `SerialRobot`: the SDK has no generic pose-mapping call yet): the
//!   probe rotation is used as is and full rotations are interpolated by the
//!   spherical cubic of `rpar-interp-spline`; β is then unsigned.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rpar_interp_spline::cubic::ScalarEnds;
use rpar_interp_spline::orientation::{AngleProfile, RotationEnds, SphericalCubic};
use rpar_robot_serial::SerialRobot;

use crate::control_point::ControlPoint;
use crate::error::PathFollowError;
use nalgebra::Point3;

/// The arm plane Π₀ of a reduced-wrist arm: the vertical plane through a
/// point at signed offset `delta_k` from the base axis (see `rpar_robot_serial::wrist`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPlane {
    /// `T_B_0`, the D-H base frame.
    pub base: Isometry3<f64>,
    /// Signed lateral offset k·δ (m).
    pub delta_k: f64,
}

impl ArmPlane {
    /// The arm plane of a Scorbot-type robot; `None` for other robots.
    pub fn from_robot(robot: &SerialRobot) -> Option<Self> {
        let arm = robot.five_dof_arm()?;
        let k1 = -arm.rows()[0].alpha.sin();
        Some(Self { base: robot.chain().base, delta_k: arm.delta * k1 })
    }

    /// `(r̂, n̂)`: the horizontal in-plane direction away from the base axis and
    /// the plane normal, in B, of the front branch `θ₁ = φ − asin(kδ/r)`.
    pub fn axes(&self, p: &Point3<f64>) -> Result<(Vector3<f64>, Vector3<f64>), PathFollowError> {
        let p0 = self.base.inverse_transform_point(p);
        let r = p0.x.hypot(p0.y);
        // NaN-safe: a non-finite radius is refused as well.
        if r.is_nan() || r <= self.delta_k.abs() + 1e-9 {
            return Err(PathFollowError::Degenerate(format!(
                "point {:.3?} is {r:.4} m from the base axis, inside the shoulder-offset cylinder",
                p.coords.as_slice()
            )));
        }
        let t1 = p0.y.atan2(p0.x) - (self.delta_k / r).asin();
        let (s1, c1) = t1.sin_cos();
        let rot = self.base.rotation;
        Ok((rot * Vector3::new(c1, s1, 0.0), rot * Vector3::new(-s1, c1, 0.0)))
    }

    /// The base z-axis in B.
    pub fn up(&self) -> Vector3<f64> {
        self.base.rotation * Vector3::z()
    }

    /// Signed β of a direction `o` at `p`: `atan2(o·r̂, o·ẑ)`.
    pub fn beta_of(&self, p: &Point3<f64>, o: &Vector3<f64>) -> Result<f64, PathFollowError> {
        let (r, _) = self.axes(p)?;
        Ok(o.dot(&r).atan2(o.dot(&self.up())))
    }

    /// `W(β) = cos β ẑ + sin β r̂` at `p` (eq. 5.6).
    pub fn direction(&self, p: &Point3<f64>, beta: f64) -> Result<Vector3<f64>, PathFollowError> {
        let (r, _) = self.axes(p)?;
        Ok(self.up() * beta.cos() + r * beta.sin())
    }

    /// The EE rotation with tool axis `−W(β)` and y-axis `sigma·n̂`.
    pub fn rotation(&self, p: &Point3<f64>, beta: f64, sigma: f64) -> Result<UnitQuaternion<f64>, PathFollowError> {
        let (r, n) = self.axes(p)?;
        let w = self.up() * beta.cos() + r * beta.sin();
        let z = -w;
        let y = n * sigma;
        let x = y.cross(&z);
        Ok(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]))))
    }
}

/// How EE orientations are mapped and interpolated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WristModel {
    /// A 5-DOF reduced wrist with its arm plane.
    Reduced(ArmPlane),
    /// A full wrist: orientations are taken as given.
    Full,
}

/// The EE orientation chosen at one control point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EeOrientation {
    /// The EE rotation (after the 5-DOF mapping), in B.
    pub rotation: UnitQuaternion<f64>,
    /// o: the unit direction tip → flange.
    pub o: Vector3<f64>,
    /// β (signed for a reduced wrist).
    pub beta: f64,
    /// Inclination ∠(o, frame normal) (rad).
    pub inclination: f64,
}

/// Maps the probe rotation at control point `cp` to an EE orientation
/// (§5.3.1 for a reduced wrist) and checks it against the inclination range
/// α (§5.3.4.1). `robot` must be given for [`WristModel::Reduced`].
pub fn orientation_at(
    cp: &ControlPoint,
    probe: &UnitQuaternion<f64>,
    wrist: &WristModel,
    robot: Option<&SerialRobot>,
) -> Result<EeOrientation, PathFollowError> {
    let normal = cp.normal().ok_or(PathFollowError::NoFrame { k: cp.k })?;
    if !probe.coords.iter().all(|v| v.is_finite()) {
        return Err(PathFollowError::InvalidInput("probe rotation is not finite".into()));
    }
    let target = Isometry3::from_parts(Translation3::from(cp.p.coords), *probe);
    let (rotation, beta) = match wrist {
        WristModel::Reduced(plane) => {
            let robot = robot.ok_or_else(|| PathFollowError::WristMap { k: cp.k, reason: "no robot model for the 5-DOF mapping".into() })?;
            let mapped = robot.reduce_pose(&target).map_err(|e| PathFollowError::WristMap { k: cp.k, reason: e.to_string() })?;
            let w = -(mapped.rotation * Vector3::z());
            // reduce_pose may pick the over-the-top plane; planning uses the
            // front branch, so project onto it (identity when already in it).
            let beta = plane.beta_of(&cp.p, &w)?;
            let (_, n) = plane.axes(&cp.p)?;
            let y = mapped.rotation * Vector3::y();
            let sigma = if y.dot(&n) < 0.0 { -1.0 } else { 1.0 };
            (plane.rotation(&cp.p, beta, sigma)?, beta)
        }
        WristModel::Full => {
            let w = -(probe * Vector3::z());
            (*probe, w.z.clamp(-1.0, 1.0).acos())
        }
    };
    let o = -(rotation * Vector3::z());
    let inclination = o.angle(&normal);
    if inclination > cp.alpha + 1e-12 {
        return Err(PathFollowError::InclinationExceeded { k: cp.k, angle_deg: inclination.to_degrees(), alpha_deg: cp.alpha.to_degrees() });
    }
    Ok(EeOrientation { rotation, o, beta, inclination })
}

/// The interpolated orientation profile along the curve (eq. 5.6).
#[derive(Clone, Debug, PartialEq)]
pub enum OrientationProfile {
    /// β(a) spline in the arm plane (reduced wrist).
    Beta {
        /// β(a).
        beta: AngleProfile,
        /// The arm plane.
        plane: ArmPlane,
        /// Roll sign (EE y = sigma · plane normal).
        sigma: f64,
    },
    /// Spherical cubic of full rotations in a.
    Rotations(SphericalCubic),
}

impl OrientationProfile {
    /// Fits the profile through the control points' orientations (all set),
    /// `rotations[i]` being control point i's EE rotation.
    pub fn fit(wrist: &WristModel, cps: &[ControlPoint], rotations: &[UnitQuaternion<f64>]) -> Result<Self, PathFollowError> {
        if cps.len() < 2 {
            return Err(PathFollowError::TooFewControlPoints { needed: 2, got: cps.len() });
        }
        if rotations.len() != cps.len() {
            return Err(PathFollowError::InvalidInput(format!("{} rotations for {} control points", rotations.len(), cps.len())));
        }
        let a: Vec<f64> = cps.iter().map(|c| c.a).collect();
        match wrist {
            WristModel::Reduced(plane) => {
                let beta: Vec<f64> = cps.iter().map(|c| c.beta.ok_or(PathFollowError::NoOrientation { k: c.k })).collect::<Result<_, _>>()?;
                let (_, n) = plane.axes(&cps[0].p)?;
                let sigma = if (rotations[0] * Vector3::y()).dot(&n) < 0.0 { -1.0 } else { 1.0 };
                Ok(Self::Beta { beta: AngleProfile::fit(&a, &beta, ScalarEnds::Natural)?, plane: *plane, sigma })
            }
            WristModel::Full => Ok(Self::Rotations(SphericalCubic::fit(&a, rotations, RotationEnds::Free)?)),
        }
    }

    /// The EE rotation at normalised arc length `a`, curve point `p`.
    pub fn rotation(&self, a: f64, p: &Point3<f64>) -> Result<UnitQuaternion<f64>, PathFollowError> {
        match self {
            Self::Beta { beta, plane, sigma } => plane.rotation(p, beta.beta(a), *sigma),
            Self::Rotations(q) => Ok(q.eval(a)),
        }
    }

    /// The ruling direction `W` (tip → flange) at `a`, `p`.
    pub fn ruling(&self, a: f64, p: &Point3<f64>) -> Result<Vector3<f64>, PathFollowError> {
        match self {
            Self::Beta { beta, plane, .. } => plane.direction(p, beta.beta(a)),
            Self::Rotations(q) => Ok(-(q.eval(a) * Vector3::z())),
        }
    }
}
