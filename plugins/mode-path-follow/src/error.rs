//! Typed errors of the path-following mode.

use rpar_sdk::{IkError, InterpError, ModeError, PlanError, RobotError};
use thiserror::Error;

/// Everything that can go wrong in the path-following workflow.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PathFollowError {
    /// A step needs the curve model, which does not exist yet.
    #[error("no curve model yet: trace the curve first")]
    NoCurve,
    /// The CFV cannot hold the spheres.
    #[error(transparent)]
    Cfv(#[from] rpar_mode_kit::CfvError),
    /// The session has no interpolator to fit the curve and the orientations with.
    #[error("no active interpolator: path following fits the traced curve and the EE orientations with the session's interpolator")]
    NoInterpolator,
    /// Too few control points for the operation.
    #[error("need at least {needed} control points, have {got}")]
    TooFewControlPoints {
        /// Required count.
        needed: usize,
        /// Actual count.
        got: usize,
    },
    /// A control point index is out of range.
    #[error("no control point with index {0}")]
    NoSuchControlPoint(usize),
    /// The control point has no frame yet (define the frame at the first control point).
    #[error("control point {k} has no frame yet: define the frame at the first control point")]
    NoFrame {
        /// Control point index (1-based, as in eq. 5.5).
        k: usize,
    },
    /// The control point has no orientation yet.
    #[error("control point {k} has no orientation yet")]
    NoOrientation {
        /// Control point index (1-based).
        k: usize,
    },
    /// The EE orientation is outside the permitted inclination range (§5.3.4.1).
    #[error(
        "orientation at control point {k} is inclined {angle_deg:.1}° from the surface normal, outside its inclination range α = {alpha_deg:.1}°"
    )]
    InclinationExceeded {
        /// Control point index (1-based).
        k: usize,
        /// Inclination of the EE axis from the frame's normal axis (deg).
        angle_deg: f64,
        /// The permitted range α (deg).
        alpha_deg: f64,
    },
    /// The 5-DOF pose mapping failed.
    #[error("pose mapping failed at control point {k}: {reason}")]
    WristMap {
        /// Control point index (1-based).
        k: usize,
        /// Why.
        reason: String,
    },
    /// The EE at a control point is not reachable.
    #[error("orientation at control point {k} is not reachable: {source}")]
    Unreachable {
        /// Control point index (1-based).
        k: usize,
        /// The IK failure.
        source: IkError,
    },
    /// The EE at a control point leaves the CFV or hits an obstacle.
    #[error("orientation at control point {k} collides: {reason}")]
    Collides {
        /// Control point index (1-based).
        k: usize,
        /// What it hits.
        reason: String,
    },
    /// Degenerate geometry (zero tangent, probe tip on the tangent line, …).
    #[error("degenerate geometry: {0}")]
    Degenerate(String),
    /// IK failed along the ruled surface.
    #[error("IK failed at a = {a:.4}: {source}")]
    PathIk {
        /// Normalised arc length of the failing sample.
        a: f64,
        /// The IK failure.
        source: IkError,
    },
    /// The IK solution jumps to another branch between neighbouring samples.
    #[error("IK branch jump at a = {a:.4}: joint {joint} moves {jump:.3} rad in one step")]
    BranchJump {
        /// Normalised arc length.
        a: f64,
        /// Joint index (0-based).
        joint: usize,
        /// Size of the jump (rad).
        jump: f64,
    },
    /// Interpolation failed.
    #[error(transparent)]
    Interp(#[from] InterpError),
    /// A robot-model call failed.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// Planning failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A bad argument (non-finite value, empty input, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A task file could not be read or parsed.
    #[error("task file {file}: {message}")]
    Task {
        /// The file (or a label).
        file: String,
        /// What is wrong, with the location when known.
        message: String,
    },
}

impl From<PathFollowError> for ModeError {
    fn from(e: PathFollowError) -> Self {
        match e {
            PathFollowError::Interp(i) => ModeError::Interp(i),
            other => ModeError::Rejected(other.to_string()),
        }
    }
}
