//! The planning panels (bevy_egui, thesis ch. 6.2, Fig. 6.1–6.2):
//! trajectory (κ, plots, unified outputs, §4.4.4), simulation (gains,
//! playback, m_u, tuning hints, §4.5.2), robot model (Fig. 6.1), export,
//! and the session (save, undo, the file that did not open).
//!
//! The panels never change the session directly: they queue
//! [`PanelAction`]s, and one ordinary `Update` system applies them (so the
//! effects are testable without an egui context). Results for an older
//! request are shown greyed out and labelled, never as current.

pub(crate) mod export;
pub(crate) mod robot;
pub(crate) mod session;
pub(crate) mod simulation;
pub(crate) mod trajectory;

use std::path::PathBuf;

use bevy::prelude::*;
use bevy_egui::{EguiPrimaryContextPass, egui};
use rpar_pipeline::ControlLaw;
use rpar_sdk::ProbeAction;

use crate::interaction::{ModeFeedback, PendingActions};
use crate::panels::panel_shown;
use rpar_study::Panel;
use crate::plan_view::{Playback, current_outcome};
use crate::replan::{PlanOutcome, PlanState};
use crate::session::EditorSession;

pub use export::{ExportReport, export_current};
pub use robot::use_robot_request as robot_request_for;
pub use simulation::{HintAction, TuningHint, loop_hint, tuning_hints};
pub use trajectory::Figures;

/// Every planning panel.
pub struct PlanningPanelsPlugin;

impl Plugin for PlanningPanelsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<PanelActions>()
            .init_resource::<crate::dock::Dock>()
            .init_resource::<trajectory::TrajectoryPanel>()
            .init_resource::<simulation::SimulationPanel>()
            .init_resource::<export::ExportPanel>()
            .init_resource::<session::SessionPanel>()
            .add_systems(Update, apply_panel_actions)
            .add_systems(
                EguiPrimaryContextPass,
                (
                    session::session_panel.run_if(panel_shown(Panel::Session)),
                    trajectory::trajectory_panel.run_if(panel_shown(Panel::Trajectory)),
                    simulation::simulation_panel.run_if(panel_shown(Panel::Simulation)),
                    export::export_panel.run_if(panel_shown(Panel::Export)),
                )
                    .in_set(crate::panels::PanelsSet),
            );
        app.init_resource::<robot::RobotPanel>().add_systems(EguiPrimaryContextPass, robot::robot_panel.run_if(panel_shown(Panel::RobotModel)).in_set(crate::panels::PanelsSet));
    }
}

/// What a panel asks for; applied by [`apply_panel_actions`] in `Update`.
#[derive(Clone, Debug, PartialEq)]
pub enum PanelAction {
    /// κ_τ and κ_v of the reported trajectory (§4.4.4): re-plan.
    SetKappa {
        /// κ_τ.
        tau: f64,
        /// κ_v.
        v: f64,
    },
    /// Also solve the κ_τ ladder on every re-plan.
    SetLadder(bool),
    /// PD gains of the simulated controller (§4.5.2): re-simulate.
    SetGains {
        /// Kp per joint.
        kp: Vec<f64>,
        /// Kd per joint.
        kd: Vec<f64>,
    },
    /// The control law of the simulated controller.
    SetLaw(ControlLaw),
    /// Play the trajectory from where it is.
    Play,
    /// Stop time.
    Pause,
    /// Advance one control period and stop.
    Step,
    /// Back to t = 0 and play.
    Restart,
    /// Show the trajectory at this time (s), paused.
    Seek(f64),
    /// Leave playback: the robot follows the probe again.
    FollowProbe,
    /// Undo the mode's last edit.
    Undo,
    /// Redo it.
    Redo,
    /// Save the session (to this file, or to its own).
    Save(Option<PathBuf>),
    /// Open this file in place of the session (e.g. the autosave).
    Open(PathBuf),
    /// Close the "could not open" window.
    DismissLoadFailure,
    /// Start a new task in place of the session.
    NewTask(crate::session::NewTask),
    /// Stop the running plan job after its present unit of work.
    CancelPlan,
    /// Plan the present state again (after a cancel).
    Replan,
}

/// Actions queued by the panels this frame.
#[derive(Resource, Debug, Default, Clone)]
pub struct PanelActions(pub Vec<PanelAction>);

/// Which result the panels show, and whether it is current.
#[derive(Debug, Clone, Copy)]
pub enum ShownPlan<'a> {
    /// The result for the newest request.
    Current(&'a PlanOutcome),
    /// An older result while the newest is computed: grey, labelled.
    Stale(&'a PlanOutcome),
    /// The newest (or, while re-planning, the older) job failed.
    Failed {
        /// Why.
        message: &'a str,
        /// Whether this failure is of an older request.
        stale: bool,
    },
    /// Nothing planned yet.
    Nothing,
}

impl<'a> ShownPlan<'a> {
    /// The outcome shown, current or stale.
    pub fn outcome(&self) -> Option<&'a PlanOutcome> {
        match *self {
            ShownPlan::Current(o) | ShownPlan::Stale(o) => Some(o),
            _ => None,
        }
    }

    /// Whether what is shown is older than the newest request.
    pub fn is_stale(&self) -> bool {
        matches!(self, ShownPlan::Stale(_) | ShownPlan::Failed { stale: true, .. })
    }
}

/// The result to show: the current one, else the previous one marked stale.
pub fn shown_plan(state: &PlanState) -> ShownPlan<'_> {
    match (&state.current, &state.previous) {
        (Some((_, Ok(o))), _) => ShownPlan::Current(o),
        (Some((_, Err(e))), _) => ShownPlan::Failed { message: e, stale: false },
        (None, Some((_, Ok(o)))) => ShownPlan::Stale(o),
        (None, Some((_, Err(e)))) => ShownPlan::Failed { message: e, stale: true },
        (None, None) => ShownPlan::Nothing,
    }
}

/// The banner above a stale result (§6.2: stale results are never shown as current).
fn stale_banner(ui: &mut egui::Ui, shown: &ShownPlan<'_>, state: &PlanState) {
    if shown.is_stale() {
        let why = if state.is_running() {
            "re-planning…"
        } else if state.was_cancelled() {
            "re-plan cancelled"
        } else {
            "waiting for the re-plan"
        };
        ui.colored_label(egui::Color32::from_rgb(230, 180, 60), format!("⏳ {why} — the result below is out of date"));
    }
    if let ShownPlan::Failed { message, .. } = shown {
        ui.colored_label(egui::Color32::LIGHT_RED, format!("plan failed: {message}"));
    }
}

/// The running job's progress bar (what it does, how far) and its Cancel
/// button; after a cancel, what was cut short and a Re-plan button.
/// `compact`: a narrow bar without text (the status bar says it beside).
pub(crate) fn job_progress(ui: &mut egui::Ui, state: &PlanState, actions: &mut PanelActions, compact: bool) {
    if let Some(p) = state.progress() {
        let text = if state.cancelling() { "cancelling…".to_owned() } else { p.to_string() };
        let bar = egui::ProgressBar::new(p.fraction());
        ui.add(if compact { bar.desired_width(80.0).desired_height(10.0) } else { bar.desired_width(220.0).text(text) });
        if ui.add_enabled(!state.cancelling(), egui::Button::new("Cancel")).on_hover_text("stop after the present step; the last good result stays").clicked() {
            actions.0.push(PanelAction::CancelPlan);
        }
        return;
    }
    let cut_short = match shown_plan(state) {
        ShownPlan::Current(o) => o.cancelled.clone(),
        _ if state.was_cancelled() => Some("the re-plan: the result shown is the last one finished".to_owned()),
        _ => None,
    };
    if let Some(what) = cut_short {
        ui.colored_label(egui::Color32::from_rgb(230, 180, 60), format!("cancelled — {what}"));
        if ui.button("Re-plan").on_hover_text("compute the whole plan again").clicked() {
            actions.0.push(PanelAction::Replan);
        }
    }
}

/// Trajectory end time and control period of the current result (for stepping).
fn playback_extent(state: &PlanState, es: &EditorSession) -> Option<(f64, f64)> {
    let o = current_outcome(state)?;
    let end = o.trajectory()?.duration;
    let period = o
        .simulation()
        .map(|s| s.period)
        .or_else(|| es.session.as_ref().map(|s| s.task.simulation.control_period_s.unwrap_or(s.task.plan.period_s)))
        .unwrap_or(rpar_pipeline::simulate::DEFAULT_CONTROL_PERIOD);
    Some((end, period))
}

/// Applies the queued panel actions to the session, the playback and the mode.
pub fn apply_panel_actions(
    mut actions: ResMut<PanelActions>,
    es: Option<ResMut<EditorSession>>,
    mut feedback: ResMut<ModeFeedback>,
    mut playback: ResMut<Playback>,
    mut pending: ResMut<PendingActions>,
    mut state: ResMut<PlanState>,
) {
    if actions.0.is_empty() {
        return;
    }
    let Some(mut es) = es else {
        actions.0.clear();
        return;
    };
    let extent = playback_extent(&state, &es);
    for action in std::mem::take(&mut actions.0) {
        match action {
            PanelAction::SetKappa { tau, v } => {
                if let Some(s) = &mut es.session {
                    s.task.plan.kappa_tau = tau;
                    s.task.plan.kappa_v = v;
                    es.settings_changed(&mut feedback);
                }
            }
            PanelAction::SetLadder(on) => {
                if es.ladder != on {
                    es.ladder = on;
                    if on && es.session.is_some() {
                        feedback.path_generation += 1; // solve the ladder now
                    }
                }
            }
            PanelAction::SetGains { kp, kd } => {
                if let Some(s) = &mut es.session {
                    s.task.simulation.kp = Some(kp);
                    s.task.simulation.kd = Some(kd);
                    es.settings_changed(&mut feedback);
                }
            }
            PanelAction::SetLaw(law) => {
                if let Some(s) = &mut es.session {
                    s.task.simulation.law = law;
                    es.settings_changed(&mut feedback);
                }
            }
            PanelAction::Play => {
                playback.active = true;
                playback.playing = true;
                if let Some((end, _)) = extent
                    && playback.time >= end
                {
                    playback.time = 0.0;
                }
            }
            PanelAction::Pause => playback.playing = false,
            PanelAction::Step => {
                if let Some((end, period)) = extent {
                    simulation::step_playback(&mut playback, period, end);
                }
            }
            PanelAction::Restart => playback.restart(),
            PanelAction::Seek(t) => {
                let end = extent.map(|(e, _)| e).unwrap_or(t);
                playback.active = true;
                playback.playing = false;
                playback.time = if t.is_finite() { t.clamp(0.0, end.max(0.0)) } else { 0.0 };
            }
            PanelAction::FollowProbe => {
                playback.active = false;
                playback.playing = false;
            }
            PanelAction::Undo => pending.0.push(ProbeAction::Undo),
            PanelAction::Redo => pending.0.push(ProbeAction::Redo),
            PanelAction::Save(path) => es.save_request = Some(path),
            PanelAction::Open(path) => es.open_request = Some(path),
            PanelAction::DismissLoadFailure => es.load_failure = None,
            PanelAction::NewTask(spec) => es.new_task_request = Some(spec),
            PanelAction::CancelPlan => state.cancel(),
            PanelAction::Replan => {
                if es.session.is_some() {
                    feedback.path_generation += 1;
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::session::SessionPlugin;

    /// Opens `assets/tasks/<task>` and plans it as the editor does (no
    /// simulation, no ladder): the robot and the outcome.
    pub(crate) fn planned_outcome(task: &str) -> (Arc<dyn rpar_sdk::RobotModel>, PlanOutcome) {
        let root = crate::assets::assets_root();
        let registry = crate::builtins::builtin_registry(&root);
        let (_, planner) = rpar_pipeline::session::Session::open(&root.join("tasks").join(task), &registry).expect("task opens");
        let outcome = crate::session::run_plan_job(&planner.plan_context(), &*planner.mode, false, false, None, &rpar_pipeline::Progress::new()).expect("plan job");
        (planner.robot.clone(), outcome)
    }

    fn outcome(duration: f64) -> PlanOutcome {
        PlanOutcome { duration: Some(duration), ..PlanOutcome::default() }
    }

    #[test]
    fn a_result_older_than_the_request_is_shown_stale() {
        let mut state = PlanState::default();
        assert!(matches!(shown_plan(&state), ShownPlan::Nothing));
        state.previous = Some((1, Ok(outcome(1.0))));
        let shown = shown_plan(&state);
        assert!(shown.is_stale());
        assert_eq!(shown.outcome().and_then(|o| o.duration), Some(1.0));
        state.current = Some((2, Ok(outcome(2.0))));
        let shown = shown_plan(&state);
        assert!(!shown.is_stale());
        assert_eq!(shown.outcome().and_then(|o| o.duration), Some(2.0));
        state.current = Some((3, Err("no IK".into())));
        assert!(matches!(shown_plan(&state), ShownPlan::Failed { message: "no IK", stale: false }));
    }

    fn headless_app(task: Option<PathBuf>) -> App {
        let root = crate::assets::assets_root();
        let registry = Arc::new(crate::builtins::builtin_registry(&root));
        let dir = std::env::temp_dir().join(format!("rpar-panels-test-{}", std::process::id()));
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(crate::providers::ProvidersPlugin { registry: registry.clone(), selection: rpar_sdk::Selection::default() })
            .add_plugins(SessionPlugin { registry, task, autosave_dir: dir, journal: false, blank: false })
            .init_resource::<ModeFeedback>()
            .init_resource::<PendingActions>()
            .init_resource::<crate::interaction::AcceptedEvents>()
            .init_resource::<Playback>()
            .init_resource::<PlanState>()
            .add_plugins(PlanningPanelsPlugin);
        app
    }

    /// The plugin builds and its non-egui system runs headless (the egui
    /// systems need a render context: `EguiPrimaryContextPass` never runs here).
    #[test]
    fn the_plugin_builds_headless_and_applies_actions() {
        let task = crate::assets::assets_root().join("tasks/case1-three-points.ron");
        let mut app = headless_app(Some(task));
        app.update();
        assert!(app.world().resource::<EditorSession>().session.is_some(), "the task opened");
        let generation = app.world().resource::<ModeFeedback>().path_generation;
        app.world_mut().resource_mut::<PanelActions>().0.extend([
            PanelAction::SetKappa { tau: 2.51, v: 0.631 },
            PanelAction::SetGains { kp: vec![1.0; 5], kd: vec![2.0; 5] },
            PanelAction::SetLaw(ControlLaw::PdGravity),
            PanelAction::Undo,
            PanelAction::Seek(-3.0),
        ]);
        app.update();
        let world = app.world();
        let es = world.resource::<EditorSession>();
        let task = &es.session.as_ref().expect("session").task;
        assert_eq!((task.plan.kappa_tau, task.plan.kappa_v), (2.51, 0.631));
        assert_eq!(task.simulation.kp.as_deref(), Some(&[1.0; 5][..]));
        assert_eq!(task.simulation.law, ControlLaw::PdGravity);
        assert!(es.dirty);
        assert_eq!(es.context.as_ref().map(|c| c.task.plan.kappa_tau), Some(2.51), "the re-plan settings follow");
        assert!(world.resource::<ModeFeedback>().path_generation > generation, "a re-plan was requested");
        let playback = world.resource::<Playback>();
        assert!(playback.active && !playback.playing && playback.time == 0.0);
        assert!(world.resource::<PanelActions>().0.is_empty());
    }

    #[test]
    fn without_a_session_actions_change_nothing_and_do_not_panic() {
        let mut app = headless_app(None);
        app.world_mut().resource_mut::<PanelActions>().0.extend([
            PanelAction::SetKappa { tau: 0.01, v: 0.04 },
            PanelAction::Step,
            PanelAction::Save(None),
            PanelAction::Redo,
        ]);
        app.update();
        app.update();
        let world = app.world();
        assert!(!world.resource::<EditorSession>().dirty);
        assert_eq!(world.resource::<ModeFeedback>().path_generation, 0);
        assert!(world.resource::<EditorSession>().status.as_deref().is_some_and(|s| s.contains("nothing to save")));
    }
}
