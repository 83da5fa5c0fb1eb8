//! End-effector orientation at the control points (§5.3.4.1) and along the
//! curve (§5.3.4.2, eq. 5.6).
//!
//! * **Reduced wrist** ([`WristModel::Reduced`]: the session's robot reports
//!   [`ToolReach::ArmPlane`], e.g. the Scorbot ER-VII): the probe pose is
//!   mapped by [`RobotModel::reachable_tool_pose`] (§5.3.1); the EE axis then
//!   lies in the arm plane Π₀ of the point (the vertical plane through the
//!   point at the shoulder offset δ from the base axis), so it is the angle β
//!   to the base z-axis, `W = cos β ẑ + sin β r̂` (eq. 5.6), with `r̂` the
//!   horizontal in-plane direction away from the base axis. β is a profile in
//!   the normalised arc length `a` (the parameter of eq. 5.4) fitted by the
//!   active interpolator ([`Interpolator::fit_scalar`]). The roll about the
//!   (axis-symmetric) tool is not a task variable: the EE y-axis is kept along
//!   ±(plane normal), sign from the first control point's probe pose, so the
//!   roll joint stays put.
//! * **Full wrist** ([`WristModel::Full`], a robot reporting
//!   [`ToolReach::Full`]): the probe rotation is used as is and the rotations
//!   are interpolated by the active interpolator
//!   ([`Interpolator::fit_rotations`]); β is then unsigned.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::{ArmPlane, Interpolator, RobotModel, RotationProfile, ScalarProfile, ToolReach};

use crate::control_point::ControlPoint;
use crate::error::PathFollowError;

/// [`ArmPlane`]'s geometry with this crate's errors: a point inside the
/// shoulder-offset cylinder has no arm plane.
pub trait ArmPlaneExt {
    /// `(r̂, n̂)` at `p` ([`ArmPlane::axes`]).
    fn axes_at(&self, p: &Point3<f64>) -> Result<(Vector3<f64>, Vector3<f64>), PathFollowError>;
    /// Signed β of direction `o` at `p` ([`ArmPlane::beta_of`]).
    fn beta_at(&self, p: &Point3<f64>, o: &Vector3<f64>) -> Result<f64, PathFollowError>;
    /// `W(β)` at `p` ([`ArmPlane::direction`]).
    fn direction_at(&self, p: &Point3<f64>, beta: f64) -> Result<Vector3<f64>, PathFollowError>;
    /// The EE rotation of β and roll sign `sigma` at `p` ([`ArmPlane::rotation`]).
    fn rotation_at(&self, p: &Point3<f64>, beta: f64, sigma: f64) -> Result<UnitQuaternion<f64>, PathFollowError>;
}

impl ArmPlaneExt for ArmPlane {
    fn axes_at(&self, p: &Point3<f64>) -> Result<(Vector3<f64>, Vector3<f64>), PathFollowError> {
        self.axes(p).ok_or_else(|| inside(self, p))
    }
    fn beta_at(&self, p: &Point3<f64>, o: &Vector3<f64>) -> Result<f64, PathFollowError> {
        self.beta_of(p, o).ok_or_else(|| inside(self, p))
    }
    fn direction_at(&self, p: &Point3<f64>, beta: f64) -> Result<Vector3<f64>, PathFollowError> {
        self.direction(p, beta).ok_or_else(|| inside(self, p))
    }
    fn rotation_at(&self, p: &Point3<f64>, beta: f64, sigma: f64) -> Result<UnitQuaternion<f64>, PathFollowError> {
        self.rotation(p, beta, sigma).ok_or_else(|| inside(self, p))
    }
}

fn inside(plane: &ArmPlane, p: &Point3<f64>) -> PathFollowError {
    PathFollowError::Degenerate(format!(
        "point {:.3?} is {:.4} m from the base axis, inside the shoulder-offset cylinder",
        p.coords.as_slice(),
        plane.radius(p)
    ))
}

/// How EE orientations are mapped and interpolated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WristModel {
    /// A 5-DOF reduced wrist with its arm plane.
    Reduced(ArmPlane),
    /// A full wrist: orientations are taken as given.
    Full,
}

impl WristModel {
    /// The wrist of `robot` ([`RobotModel::tool_reach`]); without a robot
    /// orientations are taken as given.
    pub fn of(robot: Option<&dyn RobotModel>) -> Self {
        match robot.map(|r| r.tool_reach()) {
            Some(ToolReach::ArmPlane(plane)) => WristModel::Reduced(plane),
            _ => WristModel::Full,
        }
    }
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
    robot: Option<&dyn RobotModel>,
) -> Result<EeOrientation, PathFollowError> {
    let normal = cp.normal().ok_or(PathFollowError::NoFrame { k: cp.k })?;
    if !probe.coords.iter().all(|v| v.is_finite()) {
        return Err(PathFollowError::InvalidInput("probe rotation is not finite".into()));
    }
    let target = Isometry3::from_parts(Translation3::from(cp.p.coords), *probe);
    let (rotation, beta) = match wrist {
        WristModel::Reduced(plane) => {
            let robot = robot.ok_or_else(|| PathFollowError::WristMap { k: cp.k, reason: "no robot model for the 5-DOF mapping".into() })?;
            let mapped = robot.reachable_tool_pose(&target).map_err(|e| PathFollowError::WristMap { k: cp.k, reason: e.to_string() })?;
            let w = -(mapped.rotation * Vector3::z());
            // The mapping may pick the over-the-top plane; planning uses the
            // front branch, so project onto it (identity when already in it).
            let beta = plane.beta_at(&cp.p, &w)?;
            let (_, n) = plane.axes_at(&cp.p)?;
            let y = mapped.rotation * Vector3::y();
            let sigma = if y.dot(&n) < 0.0 { -1.0 } else { 1.0 };
            (plane.rotation_at(&cp.p, beta, sigma)?, beta)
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

/// The interpolated orientation profile along the curve (eq. 5.6), fitted by
/// the session's interpolator.
#[derive(Clone)]
pub enum OrientationProfile {
    /// β(a) profile in the arm plane (reduced wrist).
    Beta {
        /// β(a).
        beta: Arc<dyn ScalarProfile>,
        /// The arm plane.
        plane: ArmPlane,
        /// Roll sign (EE y = sigma · plane normal).
        sigma: f64,
    },
    /// Full rotations in a.
    Rotations(Arc<dyn RotationProfile>),
}

impl std::fmt::Debug for OrientationProfile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Beta { plane, sigma, .. } => f.debug_struct("Beta").field("plane", plane).field("sigma", sigma).finish_non_exhaustive(),
            Self::Rotations(_) => f.write_str("Rotations"),
        }
    }
}

impl OrientationProfile {
    /// Fits the profile through the control points' orientations (all set),
    /// `rotations[i]` being control point i's EE rotation, with `interp`.
    pub fn fit(wrist: &WristModel, cps: &[ControlPoint], rotations: &[UnitQuaternion<f64>], interp: &dyn Interpolator) -> Result<Self, PathFollowError> {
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
                let (_, n) = plane.axes_at(&cps[0].p)?;
                let sigma = if (rotations[0] * Vector3::y()).dot(&n) < 0.0 { -1.0 } else { 1.0 };
                Ok(Self::Beta { beta: Arc::from(interp.fit_scalar(&a, &beta)?), plane: *plane, sigma })
            }
            WristModel::Full => Ok(Self::Rotations(Arc::from(interp.fit_rotations(&a, rotations)?))),
        }
    }

    /// The EE rotation at normalised arc length `a`, curve point `p`.
    pub fn rotation(&self, a: f64, p: &Point3<f64>) -> Result<UnitQuaternion<f64>, PathFollowError> {
        match self {
            Self::Beta { beta, plane, sigma } => plane.rotation_at(p, beta.value(a), *sigma),
            Self::Rotations(q) => Ok(q.rotation(a)),
        }
    }

    /// The ruling direction `W` (tip → flange) at `a`, `p`.
    pub fn ruling(&self, a: f64, p: &Point3<f64>) -> Result<Vector3<f64>, PathFollowError> {
        match self {
            Self::Beta { beta, plane, .. } => plane.direction_at(p, beta.value(a)),
            Self::Rotations(q) => Ok(-(q.rotation(a) * Vector3::z())),
        }
    }
}
