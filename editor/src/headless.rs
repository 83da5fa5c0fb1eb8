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
    let selection = Selection::default().select(SCRIPTED_PROBE_ID, ProviderConfig::default())?;
    Ok((headless_app_with_selection(Arc::new(registry), selection, task, autosave_dir), probe))
}

/// The headless session of `task` with the providers of `selection` (e.g. a
/// cell's real tracker, polled every frame).
pub fn headless_app_with_selection(registry: Arc<Registry>, selection: Selection, task: &Path, autosave_dir: &Path) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .init_resource::<Assets<Mesh>>()
        .init_resource::<Assets<StandardMaterial>>()
        .init_resource::<ButtonInput<KeyCode>>()
        .add_plugins(ProvidersPlugin { registry: registry.clone(), selection })
        .add_plugins(SessionPlugin { registry, task: Some(task.to_owned()), autosave_dir: autosave_dir.to_owned(), journal: true, blank: false })
        .add_plugins((OverlayViewPlugin, InteractionPlugin, ReplanPlugin, PlanViewPlugin))
        .init_resource::<RobotConfiguration>()
        .init_resource::<LinkHighlight>();
    app.update();
    app.update();
    app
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

/// One step of a headless script: where the probe tip is (mm in B; `None`:
/// not seen) and the action taken there, if any.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptStep {
    /// Tip position (mm, B).
    pub tip_mm: Option<[f64; 3]>,
    /// The action of this frame.
    #[serde(default)]
    pub action: Option<ProbeAction>,
}

/// `rpar edit TASK --headless-script SCRIPT.jsonl`: the editor's session
/// without a window, driven by a script (one [`ScriptStep`] per line), one
/// step per line read from stdin (so a caller paces it), printing
/// `accepted N` after every step that journalled events (N: the journal's
/// events so far, each synced to disk before it is printed). For testing
/// crash safety from outside the process.
pub fn run_script(task: &Path, script: &Path, autosave_dir: &Path) -> Result<(), String> {
    use std::io::{BufRead, Write};
    let text = std::fs::read_to_string(script).map_err(|e| format!("{}: {e}", script.display()))?;
    let steps: Vec<ScriptStep> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("{}:{}: {e}", script.display(), i + 1)))
        .collect::<Result<_, _>>()?;
    let (mut app, probe) = headless_session_app(task, autosave_dir).map_err(|e| e.to_string())?;
    let journalled = |app: &App| app.world().resource::<crate::session::EditorSession>().journal.as_ref().map_or(0, |j| j.events());
    if let Some(f) = &app.world().resource::<crate::session::EditorSession>().load_failure {
        return Err(format!("{}: {}", f.path.display(), f.message));
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready {}", journalled(&app)).map_err(|e| e.to_string())?;
    out.flush().map_err(|e| e.to_string())?;
    let mut input = std::io::stdin().lock();
    let mut line = String::new();
    for step in steps {
        line.clear();
        if input.read_line(&mut line).map_err(|e| e.to_string())? == 0 {
            break;
        }
        let before = journalled(&app);
        probe.set(step.tip_mm.map(|[x, y, z]| Point3::new(x, y, z) * 1e-3));
        app.update();
        if let Some(a) = step.action {
            app.world_mut().resource_mut::<crate::interaction::PendingActions>().0.push(a);
            app.update();
        }
        if let Some(e) = app.world_mut().resource_mut::<crate::interaction::ModeFeedback>().last_error.take() {
            eprintln!("refused: {e}");
        }
        let after = journalled(&app);
        if after != before {
            writeln!(out, "accepted {after}").map_err(|e| e.to_string())?;
            out.flush().map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}
