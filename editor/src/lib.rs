//! # rpar-editor
//!
//! The rpar application: the command line (`rpar`), the Bevy editor and,
//! in later stages, the headless planning pipeline. Every robot, tracker,
//! mode, interpolator and optimiser comes from the provider [`Registry`]
//! of `rpar-sdk`; the editor itself knows none of them by name.
//!
//! [`Registry`]: rpar_sdk::Registry

pub mod ar_view;
pub mod assets;
pub mod builtins;
pub mod cell_setup;
pub mod cfv_surface;
pub mod cli;
pub mod cues;
pub mod cmd_new_plugin;
pub mod cmd_plan;
pub mod cmd_robot;
pub mod cmd_study;
pub mod cmd_topp;
pub mod cmd_track;
#[cfg(feature = "tracker-markercube")]
pub mod cmd_cell;
pub mod dock;
pub mod edit;
pub mod frames;
pub mod headless;
pub mod interaction;
pub mod overlay_view;
pub mod panels;
pub mod plan_view;
pub mod planning_panels;
pub mod providers;
pub mod replan;
pub mod resolve;
pub mod robot_view;
pub mod session;
pub mod spike_gate;
pub mod status_bar;
pub mod study;
pub mod study_panel;
#[cfg(test)]
mod session_tests;
#[cfg(test)]
mod study_tests;
#[cfg(test)]
mod panel_tests;
pub mod viewport;

pub use providers::{ProviderRegistry, Providers, ProvidersPlugin};
