//! A headless editor session (MinimalPlugins, no window): the providers,
//! the session, the interaction, the background re-plan and the views'
//! state, with a probe the caller moves. For tests, benchmarks and scripts.

use std::path::Path;
use std::sync::{Arc, Mutex};

use bevy::prelude::*;
use nalgebra::{Isometry3, Point3, UnitQuaternion};
use rpar_sdk::prelude::*;
use rpar_sdk::registry::TrackerKind;
use rpar_sdk::{RegistryError, Selection, TrackerError, TrackerStatus};

use crate::interaction::InteractionPlugin;
use crate::overlay_view::OverlayViewPlugin;
use crate::plan_view::PlanViewPlugin;
use crate::providers::ProvidersPlugin;
use crate::replan::ReplanPlugin;
use crate::robot_view::{LinkHighlight, RobotConfiguration};
use crate::session::SessionPlugin;

/// The provider id of [`ScriptedProbe`].
pub const SCRIPTED_PROBE_ID: &str = "tracker/scripted";

/// A probe whose tip pose (in B) is whatever was set last; `None`: not seen.
#[derive(Clone, Default)]
pub struct ScriptedProbe(pub Arc<Mutex<Option<Isometry3<f64>>>>);

impl ScriptedProbe {
    /// Puts the tip at `p`, identity orientation.
    pub fn set(&self, p: Option<Point3<f64>>) {
        self.set_pose(p.map(|p| Isometry3::from_parts(p.coords.into(), UnitQuaternion::identity())));
    }

    /// Puts the tip at a full pose `T_B_tip`.
    pub fn set_pose(&self, pose: Option<Isometry3<f64>>) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = pose;
    }
}

impl Tracker for ScriptedProbe {
    fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError> {
        Ok(self.0.lock().unwrap_or_else(|e| e.into_inner()).map(|iso| TrackedPose {
            stamp: now,
            tip: Pose::new(Frame::Base, Frame::Tip, iso),
            confidence: 1.0,
            stale: false,
        }))
    }
    fn status(&self) -> TrackerStatus {
        TrackerStatus::Tracking
    }
}

/// An app with the built-in providers plus [`ScriptedProbe`] as tracker,
/// `task` opened, autosaves in `autosave_dir`, updated twice (the mode's
/// step is the workflow state from then on).
pub fn headless_session_app(task: &Path, autosave_dir: &Path) -> Result<(App, ScriptedProbe), RegistryError> {
    headless_session_app_with(task, autosave_dir, &[])
}

/// [`headless_session_app`] with more plugins registered after the
/// built-ins (e.g. a third party's); the task names its providers by id.
pub fn headless_session_app_with(task: &Path, autosave_dir: &Path, plugins: &[&dyn RparPlugin]) -> Result<(App, ScriptedProbe), RegistryError> {
    let mut registry = crate::builtins::builtin_registry(&crate::assets::assets_root());
    for p in plugins {
        registry.add_plugin(*p)?;
    }
    headless_session_app_on(registry, task, autosave_dir)
}

/// [`headless_session_app`] on a registry the caller assembled (e.g. with
/// plugin libraries loaded at run time); [`ScriptedProbe`] is added to it.
pub fn headless_session_app_on(mut registry: Registry, task: &Path, autosave_dir: &Path) -> Result<(App, ScriptedProbe), RegistryError> {
    let probe = ScriptedProbe::default();
    let shared = probe.clone();
    registry.register::<TrackerKind>(ProviderInfo::builtin(SCRIPTED_PROBE_ID, "rpar-editor", env!("CARGO_PKG_VERSION"), "a probe moved by the caller")?, move |_: &ProviderConfig| {
        Ok(Box::new(shared.clone()) as Box<dyn Tracker>)
    })?;
    let registry = Arc::new(registry);
    let selection = Selection::default().select(SCRIPTED_PROBE_ID, ProviderConfig::default())?;
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .init_resource::<Assets<Mesh>>()
        .init_resource::<Assets<StandardMaterial>>()
        .init_resource::<ButtonInput<KeyCode>>()
        .add_plugins(ProvidersPlugin { registry: registry.clone(), selection })
        .add_plugins(SessionPlugin { registry, task: Some(task.to_owned()), autosave_dir: autosave_dir.to_owned() })
        .add_plugins((OverlayViewPlugin, InteractionPlugin, ReplanPlugin, PlanViewPlugin))
        .init_resource::<RobotConfiguration>()
        .init_resource::<LinkHighlight>();
    app.update();
    app.update();
    Ok((app, probe))
}

/// Presses `key` for one update and releases it for another (workflow
/// state transitions apply on the next frame), as a user's key stroke.
pub fn tap_key(app: &mut App, key: KeyCode) {
    app.world_mut().resource_mut::<ButtonInput<KeyCode>>().press(key);
    app.update();
    let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
    keys.release(key);
    keys.clear();
    app.update();
}
