//! The providers compiled into this build.
//!
//! Each built-in plugin crate is an optional dependency behind its own cargo
//! feature (grouped by `all-builtins`) and is added here; nothing else in the
//! editor names a provider.

use std::path::Path;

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
/// are recorded in [`Registry::load_errors`] and do not stop the others.
pub fn builtin_registry(assets_root: &Path) -> Registry {
    let plugins = builtin_plugins(assets_root);
    let refs: Vec<&dyn RparPlugin> = plugins.iter().map(|p| p.as_ref()).collect();
    let mut registry = Registry::new();
    registry.add_plugins(&refs);
    registry
}
