//! # rpar-mode-path-follow
//!
//! The `mode/path-following` interaction mode (thesis ch. 5, Class II tasks):
//! trace a visible curve → curve model (§5.3.2) → CFV along it → control
//! points on the curve (eq. 4.4) → control frames (Fig. 5.10) → EE
//! orientations inside the inclination range, mapped to the 5-DOF wrist
//! (§5.3.1, §5.3.4.1) → ruled surface (eq. 5.6–5.7) checked against the CFV
//! and obstacles → joint path (IK) for the optimiser.

pub mod check;
pub mod control_point;
pub mod error;
pub mod frames;
pub mod generate;
pub mod indicatrix;
pub mod joint_path;
pub mod orientation;
pub mod overlay;
pub mod planning;
pub mod plugin;
pub mod ruled_surface;
pub mod section;
pub mod synth;
pub mod task;
pub mod workflow;

pub use rpar_mode_kit::Cfv;
pub use check::{Obstacle, SweepIssue, SweepModel, SweepReason};
pub use control_point::ControlPoint;
pub use error::PathFollowError;
pub use indicatrix::{Indicatrix, indicatrix, total_turning};
pub use joint_path::{JointPathOptions, JointPathResult, SingularityReport, joint_path};
pub use orientation::{ArmPlaneExt, EeOrientation, OrientationProfile, WristModel};
pub use rpar_sdk::ArmPlane;
pub use ruled_surface::{Directrix, RuledSurface, Ruling};
pub use workflow::{CurveStats, PathFollowMode, Settings, Step};
pub use plugin::PathFollowPlugin;
pub use section::{PathFollowSection, ScriptStep};
