//! # rpar-sdk
//!
//! The contract between the rpar editor and its plugins: plain domain data
//! (poses with named frames, joint vectors, paths, trajectories, limits), the
//! five plugin kinds as object-safe traits, and the [`Registry`] through which
//! providers are registered by kind and string id and instantiated per session.
//!
//! The crate has no Bevy dependency: every plugin builds and tests against it
//! in seconds. All quantities are SI (m, rad, s, N·m); frames follow §3.3.3 of
//! the thesis (see [`frame::Frame`]).
//!
//! ```
//! use rpar_sdk::prelude::*;
//!
//! let registry = Registry::new();
//! assert!(registry.providers(ProviderKind::Robot).next().is_none());
//! ```
//!
//! The trait surfaces take slices and plain structs and have no generic
//! methods, so each can later be wrapped behind a `#[repr(C)]` function table
//! for dynamically loaded plugins (see `docs/decisions/0002-sdk-trait-set.md`).

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod abi;
pub mod cell;
pub mod control;
pub mod error;
pub mod export;
pub mod fork;
pub mod frame;
pub mod interp;
pub mod joint;
pub mod limits;
pub mod mode;
pub mod optimizer;
pub mod overlay;
pub mod path;
pub mod plugin;
pub mod reach;
pub mod registry;
pub mod robot;
pub mod robot_edit;
pub mod setup;
pub mod tracker;
pub mod trajectory;

pub use error::{massless_joints,
    Constraint, PluginFault,
    ExportError, IkError, InterpError, ModeError, PlanError, ProviderError, RegistryError,
    RobotError, TrackerError,
};
pub use control::ControllerGains;
pub use export::{Exporter, ExportRequest};
pub use frame::{Frame, Pose};
pub use interp::{FitOptions, Interpolator, KnotStamps, RotationProfile, ScalarProfile, SmoothedCurve};
pub use joint::{JointTable, JointVector};
pub use limits::{JointLimit, Limits};
pub use mode::{InteractionMode, ModeContext, ModeResponse, ProbeAction, ProbeEvent, StepInfo};
pub use optimizer::{Optimizer, OptimizerContext, OptimizerParams};
pub use overlay::{Overlay, OverlayItem, Rgba, Shape, Style};
pub use path::{GeometricPath, JointPath};
pub use plugin::RparPlugin;
pub use reach::{ArmPlane, ToolReach};
pub use robot_edit::{LinkParameters, RobotParameters};
pub use registry::{
    ActiveProviders, Origin, ProviderConfig, ProviderId, ProviderInfo, ProviderKind, Registry,
    Selection,
};
pub use robot::{DynamicsTerms, Friction, JointDescription, LinkGeometry, LinkPoses, PathDynamics, RobotDescription, RobotModel};
pub use tracker::{CameraView, ManualInput, Measurement, PinholeIntrinsics, TrackedPose, Tracker, TrackerStatus};
pub use trajectory::Trajectory;

/// Version of this SDK, reported by `rpar plugins` and checked by the plugin ABI.
pub const SDK_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The types most plugins and hosts need, for a single `use`.
pub mod prelude {
    pub use crate::{
        ActiveProviders, DynamicsTerms, Exporter, FitOptions, Frame, GeometricPath,
        InteractionMode, Interpolator, JointLimit, JointPath, JointTable, KnotStamps, Limits,
        Optimizer, OptimizerParams, Overlay, PlanError, Pose, ProbeAction, ProbeEvent,
        ProviderConfig, ProviderId, ProviderInfo, ProviderKind, Registry, RobotModel, RparPlugin,
        Tracker, TrackedPose, Trajectory,
    };
    pub use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
}
