//! # rpar-builtins
//!
//! The one list of the plugins compiled into an rpar build. Every host — the
//! editor, the `rpar` commands, the pipeline's tests — gets its providers from
//! the [`Registry`] [`builtin_registry`] fills, by id; no host names a
//! provider crate. Each plugin is behind its own cargo feature (all on by
//! default, grouped by `all-builtins`), so a build without one does not
//! link it (decision 0007).
//!
//! ```
//! use rpar_sdk::ProviderKind;
//!
//! let registry = rpar_builtins::builtin_registry(&rpar_builtins::repo_assets_root());
//! assert!(registry.load_errors().is_empty());
//! assert_eq!(registry.default_id(ProviderKind::Optimizer).unwrap().as_str(), "optimizer/log-barrier");
//! ```

use std::path::{Path, PathBuf};

use rpar_sdk::{Registry, RparPlugin};

/// The built-in plugins of this build, in registration order (the first
/// provider of a kind is its default). Robot presets are read from `assets_root`.
#[allow(unused_variables, unused_mut, clippy::vec_init_then_push)] // the pushes are feature-gated; with none nothing uses them
pub fn builtin_plugins(assets_root: &Path) -> Vec<Box<dyn RparPlugin>> {
    let mut plugins: Vec<Box<dyn RparPlugin>> = Vec::new();
    // The virtual probe first: it is the default tracker when no camera is configured.
    #[cfg(feature = "tracker-virtual")]
    plugins.push(Box::new(rpar_tracker_virtual::TrackerVirtualPlugin));
    #[cfg(feature = "tracker-markercube")]
    plugins.push(Box::new(rpar_tracker_markercube::TrackerMarkerCubePlugin));
    #[cfg(feature = "mode-pick-place")]
    plugins.push(Box::new(rpar_mode_pick_place::PickPlacePlugin));
    #[cfg(feature = "mode-path-follow")]
    plugins.push(Box::new(rpar_mode_path_follow::PathFollowPlugin));
    #[cfg(feature = "robot-serial")]
    plugins.push(Box::new(rpar_robot_serial::RobotSerialPlugin::new(assets_root)));
    #[cfg(feature = "interp-spline")]
    plugins.push(Box::new(rpar_interp_spline::InterpSplinePlugin));
    #[cfg(feature = "optim-logbarrier")]
    plugins.push(Box::new(rpar_optim_logbarrier::OptimLogBarrierPlugin));
    plugins
}

/// A registry holding every built-in provider. Plugins that fail to register
/// (or were built against another SDK) are recorded in
/// [`Registry::load_errors`] and do not stop the others.
pub fn builtin_registry(assets_root: &Path) -> Registry {
    let mut registry = Registry::new();
    add_builtins(&mut registry, assets_root);
    registry
}

/// Adds the built-in plugins to `registry` (e.g. after a host's own).
pub fn add_builtins(registry: &mut Registry, assets_root: &Path) {
    let plugins = builtin_plugins(assets_root);
    let refs: Vec<&dyn RparPlugin> = plugins.iter().map(|p| p.as_ref()).collect();
    registry.add_plugins(&refs);
}

/// Where this repository's `assets/` folder is (robots, tasks, tracking data).
pub fn repo_assets_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// Tools of the marker-cube tracker plugin that are not providers: the
/// ChArUco stereo calibration of `rpar calibrate` (and its printable board)
/// and the commissioning commands (`rpar register`, `calibrate-cube`,
/// `calibrate-tip`, `record`).
#[cfg(feature = "tracker-markercube")]
pub mod tracker_tools {
    pub use rpar_tracker_markercube::PROVIDER_ID;
    pub use rpar_tracker_markercube::charuco::CharucoBoardSpec;
    pub use rpar_tracker_markercube::cli::{calibrate_dirs, write_board_png};
    pub use rpar_tracker_markercube::commands::{Outcome, RecordReport, calibrate_cube_cmd, calibrate_tip_cmd, record_cmd, register_cmd};
    pub use rpar_tracker_markercube::commission::DEFAULT_MAX_FRAMES;
    pub use rpar_tracker_markercube::registration::Fiducial;
}
