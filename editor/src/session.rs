//! The editing session inside the editor: opening a task or session file
//! into the active providers, recording the probe events the mode accepts,
//! save and autosave, and the background plan job (a mode snapshot planned
//! by the pipeline's [`PlanContext`] on a worker thread).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use bevy::prelude::*;
use rpar_pipeline::Progress;
use rpar_pipeline::plan::{PlanContext, reason_text};
use rpar_pipeline::journal::Journal;
use rpar_pipeline::plan::task::TaskFile;
use rpar_pipeline::session::{Session, latest_autosave};
use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
use rpar_sdk::{InteractionMode, ProviderKind, Registry};

use crate::interaction::{AcceptedEvents, AcceptedParameters, ModeFeedback};
use crate::replan::{PlanJob, PlanJobBuilder, PlanOutcome, PlanState};
use crate::providers::Providers;

/// Seconds between autosaves of a changed session.
pub const AUTOSAVE_PERIOD_S: f64 = 20.0;

/// Opens the session and keeps it.
pub struct SessionPlugin {
    /// The registry providers are created from.
    pub registry: Arc<Registry>,
    /// The task or session file to open (`None`: no session, default providers).
    pub task: Option<PathBuf>,
    /// Where autosaves go.
    pub autosave_dir: PathBuf,
    /// Keep a crash-safe journal of the session and replay it on open
    /// (off for study trials, which start from their profile's task).
    pub journal: bool,
    /// Without a task: start a blank one of the active robot and mode (a
    /// blank page that plans), instead of no session.
    pub blank: bool,
}

/// Why the requested file did not open, and the autosave the user may take instead.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadFailure {
    /// The file.
    pub path: PathBuf,
    /// What is wrong (with line and column where known).
    pub message: String,
    /// The newest autosave of that file, if any.
    pub autosave: Option<PathBuf>,
}

/// What "New task" starts from: a blank task of `mode` on `robot`
/// (provider ids), or a template's task without its events.
#[derive(Debug, Clone, PartialEq)]
pub struct NewTask {
    /// Interaction mode id (ignored with a template: the template's).
    pub mode: String,
    /// Robot id (ignored with a template: the template's).
    pub robot: String,
    /// A task file whose providers, section and settings the new task takes.
    pub template: Option<PathBuf>,
}

/// The task of `template` without its events and cell: the same providers,
/// section (volumes, start, goal, …) and settings, to be edited afresh.
pub fn template_task(template: &Path) -> Result<TaskFile, String> {
    let text = std::fs::read_to_string(template).map_err(|e| format!("{}: {e}", template.display()))?;
    let mut task: TaskFile = ron::from_str(&text).map_err(|e| format!("{}:{}:{}: {}", template.display(), e.span.start.line, e.span.start.col, e.code))?;
    task.events.clear();
    // A cell belongs to a site, not to a template.
    task.cell = None;
    let stem = template.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    task.name = format!("new task from {stem}");
    Ok(task)
}

/// The session being edited.
#[derive(Resource)]
pub struct EditorSession {
    /// The session (`None` when nothing is open).
    pub session: Option<Session>,
    /// Providers and settings of the background re-plan.
    pub context: Option<PlanContext>,
    /// Changed since the last save.
    pub dirty: bool,
    /// Autosave folder.
    pub autosave_dir: PathBuf,
    /// The last autosave written and when (seconds of app time).
    pub last_autosave: Option<(PathBuf, f64)>,
    /// The file that did not open, if that happened.
    pub load_failure: Option<LoadFailure>,
    /// The last save/load message for the status line.
    pub status: Option<String>,
    /// Also solve the κ_τ ladder on every re-plan (for the trajectory panel).
    pub ladder: bool,
    /// Run the simulation on every re-plan.
    pub simulate: bool,
    /// A save requested by a panel or a key (the path, or the session's own).
    pub save_request: Option<Option<PathBuf>>,
    /// A file to open in place of the current session (e.g. the autosave).
    pub open_request: Option<PathBuf>,
    /// A new task to start in place of the session.
    pub new_task_request: Option<NewTask>,
    /// A robot to plan the session with instead (provider id, options).
    pub robot_request: Option<(String, std::collections::BTreeMap<String, String>)>,
    /// The write-ahead journal beside the session file (every accepted
    /// event is appended and synced before it counts; see
    /// [`rpar_pipeline::journal`]). `None` for a session never saved.
    pub journal: Option<Journal>,
    /// Events replayed from the journal when the session was opened.
    pub recovered: Option<rpar_pipeline::journal::Recovered>,
    /// Whether sessions are journalled (see [`SessionPlugin::journal`]).
    pub journaling: bool,
    registry: Arc<Registry>,
}

impl EditorSession {
    /// Call after changing `session.task.plan` or `.simulation`: the plan
    /// settings follow, the session is marked changed and re-planned.
    pub fn settings_changed(&mut self, feedback: &mut ModeFeedback) {
        if let (Some(s), Some(c)) = (&self.session, &mut self.context) {
            c.task.plan = s.task.plan.clone();
            c.task.sim = s.task.simulation.clone();
        }
        self.dirty = true;
        feedback.path_generation += 1;
    }

    /// Re-opens the session with another robot (`id`, `options`, e.g. a
    /// `robot/serial-chain` with the `path` of a model saved from the robot
    /// panel): the same section and events replayed on the new model. On
    /// failure (the model cannot do what the session did) nothing changes
    /// and the status says why.
    pub fn use_robot(&mut self, id: &str, options: std::collections::BTreeMap<String, String>, providers: &mut Providers) -> bool {
        let Some(session) = &self.session else {
            self.status = Some("no session is open".into());
            return false;
        };
        let mut task = session.task.clone();
        task.robot = id.to_owned();
        task.robot_options = options;
        let candidate = Session { task, path: session.path.clone() };
        let text = match candidate.to_ron() {
            Ok(t) => t,
            Err(e) => {
                self.status = Some(format!("robot not applied: {e}"));
                return false;
            }
        };
        match Session::from_str(&text, "the session with the new robot", &self.registry) {
            Ok((mut s, planner)) => {
                s.path = candidate.path;
                self.install(s, planner, providers);
                self.dirty = true;
                self.status = Some(format!("now planning with {id}"));
                true
            }
            Err(e) => {
                self.status = Some(format!("robot not applied: {e}"));
                false
            }
        }
    }

    fn install(&mut self, session: Session, planner: rpar_pipeline::plan::Planner, providers: &mut Providers) {
        let context = planner.plan_context();
        for (kind, id) in [ProviderKind::Robot, ProviderKind::Mode, ProviderKind::Interpolator, ProviderKind::Optimizer].into_iter().zip(&planner.ids) {
            if let Ok(id) = rpar_sdk::ProviderId::parse(id) {
                providers.ids.insert(kind, id);
            }
        }
        providers.robot = Some(planner.robot.clone());
        providers.interpolator = Some(planner.interpolator.clone());
        providers.optimizer = Some(planner.optimizer.clone());
        providers.mode = Some(std::sync::Mutex::new(planner.mode));
        providers.error = None;
        self.session = Some(session);
        self.context = Some(context);
        self.load_failure = None;
    }

    /// Before the session is replaced: its unsaved changes go to an
    /// autosave; what to tell the user ("" when nothing was unsaved), or
    /// why the session must not be replaced yet.
    fn keep_unsaved(&self) -> Result<String, String> {
        match self.session.as_ref().filter(|_| self.dirty) {
            None => Ok(String::new()),
            Some(old) => match old.autosave(&self.autosave_dir) {
                Ok(p) => Ok(format!("; the previous session's unsaved changes are in {}", p.display())),
                Err(e) => Err(format!("the unsaved session could not be autosaved first ({e}); save it")),
            },
        }
    }

    /// Starts a new, never saved session (see [`NewTask`]) in place of the
    /// present one; on failure nothing changes and the status says why.
    pub fn new_task(&mut self, spec: &NewTask, providers: &mut Providers) -> bool {
        let task = match &spec.template {
            None => TaskFile::blank("untitled", &spec.robot, &spec.mode),
            Some(path) => match template_task(path) {
                Ok(t) => t,
                Err(e) => {
                    self.status = Some(format!("no new task: {e}"));
                    return false;
                }
            },
        };
        let kept = match self.keep_unsaved() {
            Ok(k) => k,
            Err(e) => {
                self.status = Some(format!("no new task: {e}"));
                return false;
            }
        };
        match Session::new_task(&task, &self.registry) {
            Ok((session, planner)) => {
                self.install(session, planner, providers);
                self.dirty = false;
                self.journal = None;
                self.recovered = None;
                self.last_autosave = None;
                self.status = Some(format!("new task ({} on {}): Save as task to keep it{kept}", task.mode, task.robot));
                true
            }
            Err(e) => {
                self.status = Some(format!("no new task: {e}"));
                false
            }
        }
    }

    /// Where the journal of the session file `path` lives: beside it, except
    /// for the shipped tasks (read-only, shared by every user), whose
    /// journals go to the autosave folder.
    pub fn journal_file(&self, path: &Path) -> PathBuf {
        journal_file_in(&self.autosave_dir, path)
    }

    /// Opens `path` and installs its providers; on failure the present
    /// session stays and [`load_failure`](Self::load_failure) says why.
    pub fn open(&mut self, path: &Path, providers: &mut Providers) -> bool {
        // A journal that continues the file is replayed (a crash loses no
        // acknowledged event); one that cannot be used is kept aside.
        let journal_file = self.journal_file(path);
        let opened = match self.journaling {
            false => Session::open(path, &self.registry).map(|(session, planner)| (session, planner, None, None, None)),
            true => match Session::open_recovering(path, &journal_file, &self.registry) {
                Ok((session, planner, journal, recovered)) => Ok((session, planner, Some(journal), recovered, None)),
                Err(journal_error) => Session::open(path, &self.registry).map(|(session, planner)| {
                    let kept = journal_file.with_extension("journal.unused");
                    let _ = std::fs::rename(&journal_file, &kept);
                    let journal = std::fs::read_to_string(path).ok().and_then(|text| Journal::start(&journal_file, &text).ok());
                    (session, planner, journal, None, Some(format!("the journal was not applied ({journal_error}); kept as {}", kept.display())))
                }),
            },
        };
        let kept = match &opened {
            Ok(_) => match self.keep_unsaved() {
                Ok(k) => k,
                Err(e) => {
                    self.status = Some(format!("{} not opened: {e}", path.display()));
                    return false;
                }
            },
            Err(_) => String::new(),
        };
        match opened {
            Ok((session, planner, journal, recovered, warning)) => {
                self.install(session, planner, providers);
                let opened = match (&recovered, warning) {
                    (Some(r), _) => format!("opened {} and recovered {} unsaved events from its journal (save to keep them)", path.display(), r.events),
                    (None, Some(w)) => format!("opened {}; {w}", path.display()),
                    (None, None) => format!("opened {}", path.display()),
                };
                self.status = Some(opened + &kept);
                self.dirty = recovered.is_some();
                self.journal = journal;
                self.recovered = recovered;
                true
            }
            Err(e) => {
                let autosave = latest_autosave(&self.autosave_dir, Some(path)).map(|(p, _)| p).filter(|p| p != path);
                error!("could not open {}: {e}", path.display());
                self.load_failure = Some(LoadFailure { path: path.to_owned(), message: e.to_string(), autosave });
                false
            }
        }
    }
}

impl Plugin for SessionPlugin {
    fn build(&self, app: &mut App) {
        let mut session = EditorSession {
            session: None,
            context: None,
            dirty: false,
            autosave_dir: self.autosave_dir.clone(),
            last_autosave: None,
            load_failure: None,
            status: None,
            ladder: true,
            simulate: true,
            save_request: None,
            open_request: None,
            new_task_request: None,
            robot_request: None,
            journal: None,
            recovered: None,
            journaling: self.journal,
            registry: self.registry.clone(),
        };
        {
            let world = app.world_mut();
            let mut providers = world.get_resource_mut::<Providers>().expect("SessionPlugin needs ProvidersPlugin first");
            match &self.task {
                Some(path) => {
                    session.open(path, &mut providers);
                }
                None if self.blank => {
                    let id = |k| providers.id(k).map(|i| i.to_string());
                    if let (Some(mode), Some(robot)) = (id(ProviderKind::Mode), id(ProviderKind::Robot)) {
                        session.new_task(&NewTask { mode, robot, template: None }, &mut providers);
                    }
                }
                None => {}
            }
        }
        app.insert_resource(session)
            .insert_resource(PlanJobBuilder(Arc::new(build_plan_job)))
            .init_resource::<AcceptedEvents>()
            .init_resource::<AcceptedParameters>()
            .add_systems(Startup, plan_opened_session)
            // After every Update system: an event the mode accepted this frame is
            // journalled in the same frame.
            .add_systems(PostUpdate, (record_events, save_and_open, autosave).chain());
    }
}

/// See [`EditorSession::journal_file`].
fn journal_file_in(autosave_dir: &Path, path: &Path) -> PathBuf {
    let shipped = crate::assets::assets_root().canonicalize().ok();
    let inside = path.canonicalize().ok().zip(shipped).is_some_and(|(p, root)| p.starts_with(root));
    if inside {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
        autosave_dir.join(format!("{name}.journal"))
    } else {
        rpar_pipeline::journal::journal_path(path)
    }
}

/// A task opened at start-up is planned at once.
fn plan_opened_session(es: Res<EditorSession>, feedback: Option<ResMut<ModeFeedback>>) {
    if es.session.is_some()
        && let Some(mut f) = feedback
    {
        f.path_generation += 1;
    }
}

fn record_events(mut accepted: ResMut<AcceptedEvents>, mut parameters: ResMut<AcceptedParameters>, mut es: ResMut<EditorSession>) {
    if accepted.0.is_empty() && parameters.0.is_empty() {
        return;
    }
    let events = std::mem::take(&mut accepted.0);
    let changes = std::mem::take(&mut parameters.0);
    let fresh = changes.len() + events.len();
    let es = &mut *es;
    let Some(session) = &mut es.session else {
        return;
    };
    // drive_mode applies a frame's parameters before its events.
    for (t, name, value) in changes {
        session.record_parameter(t, &name, value);
    }
    for e in &events {
        session.record(e);
    }
    es.dirty = true;
    // Appended and synced before the frame ends: acknowledged events
    // survive a crash.
    if let Some(journal) = &mut es.journal {
        let all = &session.task.events;
        for e in &all[all.len().saturating_sub(fresh)..] {
            if let Err(err) = journal.append(e) {
                warn!("journal: {err}");
                es.status = Some(format!("journal not written: {err}"));
                break;
            }
        }
    }
}

fn save_and_open(
    keys: Option<Res<ButtonInput<KeyCode>>>,
    mut es: ResMut<EditorSession>,
    mut providers: ResMut<Providers>,
    mut feedback: ResMut<ModeFeedback>,
) {
    if let Some(keys) = keys
        && keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight])
        && keys.just_pressed(KeyCode::KeyS)
    {
        es.save_request = Some(None);
    }
    if let Some(target) = es.save_request.take() {
        let es = &mut *es;
        match &mut es.session {
            None => es.status = Some("nothing to save: no session is open".into()),
            Some(session) => {
                let path = target.or_else(|| session.path.clone());
                match path {
                    None => es.status = Some("choose a file name to save the session".into()),
                    Some(p) => match session.save(&p) {
                        Ok(()) => {
                            es.dirty = false;
                            es.status = Some(format!("saved {}", p.display()));
                            // The saved text is the journal's new base.
                            es.recovered = None;
                            let file = journal_file_in(&es.autosave_dir, &p);
                            es.journal = if es.journaling { session.to_ron().ok().and_then(|text| Journal::start(&file, &text).map_err(|e| warn!("journal: {e}")).ok()) } else { None };
                        }
                        Err(e) => es.status = Some(format!("not saved: {e}")),
                    },
                }
            }
        }
    }
    if let Some(path) = es.open_request.take()
        && es.open(&path, &mut providers)
    {
        feedback.path_generation += 1;
    }
    if let Some(spec) = es.new_task_request.take()
        && es.new_task(&spec, &mut providers)
    {
        feedback.path_generation += 1;
    }
    if let Some((id, options)) = es.robot_request.take()
        && es.use_robot(&id, options, &mut providers)
    {
        feedback.path_generation += 1;
    }
}

fn autosave(time: Res<Time>, mut es: ResMut<EditorSession>) {
    let now = time.elapsed_secs_f64();
    let due = es.last_autosave.as_ref().is_none_or(|(_, t)| now - t >= AUTOSAVE_PERIOD_S);
    if !es.dirty || !due {
        return;
    }
    let Some(session) = &es.session else {
        return;
    };
    match session.autosave(&es.autosave_dir) {
        Ok(p) => es.last_autosave = Some((p, now)),
        Err(e) => {
            warn!("autosave failed: {e}");
            es.last_autosave = Some((PathBuf::new(), now));
        }
    }
}

/// The background job for the present state: a snapshot of the mode and
/// the shared providers, planned on a worker.
fn build_plan_job(world: &World) -> Option<PlanJob> {
    let es = world.get_resource::<EditorSession>()?;
    let context = es.context.clone()?;
    let (ladder, simulate) = (es.ladder, es.simulate);
    let providers = world.get_resource::<Providers>()?;
    let mode = providers.mode.as_ref()?.lock().unwrap_or_else(|e| e.into_inner()).snapshot();
    let Some(mode) = mode else {
        warn_once!("the active mode cannot be planned in the background (InteractionMode::snapshot is None)");
        return None;
    };
    mode.path_request()?;
    // The newest plan's b profile: the optimiser's warm start after an edit.
    let previous_b = world.get_resource::<PlanState>().and_then(newest_profile);
    Some(Box::new(move |progress: &Progress| run_plan_job(&context, &*mode, ladder, simulate, previous_b.as_deref(), progress)))
}

/// The b profile of the newest planned trajectory (current, else the one
/// shown greyed out), if any.
fn newest_profile(state: &PlanState) -> Option<Vec<f64>> {
    [&state.current, &state.previous]
        .into_iter()
        .flatten()
        .find_map(|(_, r)| r.as_ref().ok()?.replan.as_ref()?.plan.as_ref().map(|(_, traj, _)| traj.b.clone()))
}

/// Plans `mode`'s path: fit, checks, IK, TOPP (the task's κ, and the κ_τ
/// ladder when asked), simulation, and the §4.5.3 loop after a halt;
/// reports each stage to `progress` and stops early when it is cancelled
/// (see [`crate::replan`]). `previous_b` warm-starts the optimiser
/// ([`PlanContext::replan_warm`]).
pub fn run_plan_job(context: &PlanContext, mode: &dyn InteractionMode, ladder: bool, simulate: bool, previous_b: Option<&[f64]>, progress: &Progress) -> Result<PlanOutcome, String> {
    let t0 = Instant::now();
    progress.stage("planning: fit, checks, IK, TOPP, simulation", 1);
    let replan = context.replan_warm(mode, simulate, previous_b).map_err(|e| e.to_string())?;
    if progress.is_cancelled() {
        return Err("cancelled before the trajectory was planned".to_owned());
    }
    progress.advance();
    let mut cancelled = None;
    // A halt: what the §4.5.3 loop would do, offered to the user (never applied silently).
    let violates = replan.execution.as_ref().is_some_and(|c| !c.issues.is_empty());
    let needs_tuning = matches!(&replan.plan, Some((_, _, Some(sim))) if (sim.halt.is_some() || violates) && context.task.sim.tuning.enabled);
    // One prepared path for the ladder and the loop.
    let mut prepared = replan
        .plan
        .as_ref()
        .filter(|_| ladder || needs_tuning)
        .map(|(jp, _, _)| context.optimizer.prepare(&*context.robot, jp, context.robot.limits()));
    let rungs: Vec<_> = match prepared.as_mut() {
        Some(Ok(p)) if ladder => KAPPA_TAU_LADDER.iter().zip(context.ladder_observed(&mut **p, &KAPPA_TAU_LADDER, Some(progress))).map(|(&k, r)| (k, r.map_err(|e| e.to_string()))).collect(),
        Some(Err(e)) if ladder => KAPPA_TAU_LADDER.iter().map(|&k| (k, Err(e.to_string()))).collect(),
        _ => Vec::new(),
    };
    if ladder && rungs.len() < KAPPA_TAU_LADDER.len() {
        cancelled = Some(format!("κ_τ ladder: {} of {} rungs solved", rungs.len(), KAPPA_TAU_LADDER.len()));
    }
    let tuning = match prepared.as_mut() {
        Some(Ok(p)) if needs_tuning && !progress.is_cancelled() => context.tune_observed(&mut **p, mode, Some(progress)).ok().map(Arc::new),
        _ => None,
    };
    match &tuning {
        Some(t) if t.cancelled => cancelled = Some(format!("tuning loop (§4.5.3): stopped after {} attempts", t.attempts.len())),
        None if needs_tuning && progress.is_cancelled() && cancelled.is_none() => cancelled = Some("tuning loop (§4.5.3): not run".to_owned()),
        _ => {}
    }
    drop(prepared);
    let summary = match &replan.plan {
        Some((_, traj, sim)) => {
            let bound = format!(", {}", crate::planning_panels::Figures::of(traj).gap_text());
            let sim = match sim {
                Some(r) if r.completed() && violates => format!(
                    "; simulation completed (max m_u {:.3}) but the executed motion violates a check: {}",
                    r.max_mu(),
                    replan.execution.as_ref().and_then(|c| c.issues.iter().max_by(|a, b| a.depth.total_cmp(&b.depth))).map(rpar_pipeline::plan::report::motion_issue_text).unwrap_or_default()
                ),
                Some(r) if r.completed() => format!("; simulation completed, max m_u {:.3}", r.max_mu()),
                Some(r) => format!("; simulation halted: {}", r.halt.as_ref().map(|h| h.to_string()).unwrap_or_default()),
                None => String::new(),
            };
            format!("T = {:.4} s{bound}{sim}", traj.duration)
        }
        None if replan.infeasible.is_some() => replan.infeasible.as_ref().map(|i| i.to_string()).unwrap_or_default(),
        None => match replan.samples.issues.first() {
            Some(i) => format!("path check failed ({} issues): {}", replan.samples.issues.len(), reason_text(&i.reason)),
            None => "no joint path (IK failed)".to_owned(),
        },
    };
    let duration = replan.plan.as_ref().map(|(_, t, _)| t.duration);
    Ok(PlanOutcome { summary, duration, replan: Some(Arc::new(replan)), ladder: rungs, compute_ms: t0.elapsed().as_secs_f64() * 1e3, tuning, cancelled })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning_panels::tests::planned_outcome;

    fn trajectory(o: &PlanOutcome) -> &rpar_sdk::Trajectory {
        &o.replan.as_ref().expect("planned").plan.as_ref().expect("a trajectory").1
    }

    /// The next plan job starts the optimiser from the newest plan's b
    /// profile (the current one, else the one shown greyed out), and the
    /// warm job gives the cold job's trajectory in fewer Newton steps.
    #[test]
    fn the_plan_job_warm_starts_from_the_newest_plan() {
        let (_, planned) = planned_outcome("case1-pick-and-place.ron");
        let b = trajectory(&planned).b.clone();
        let mut state = PlanState::default();
        assert_eq!(newest_profile(&state), None);
        state.current = Some((2, Err("planning failed".into())));
        assert_eq!(newest_profile(&state), None);
        state.previous = Some((1, Ok(planned.clone())));
        assert_eq!(newest_profile(&state), Some(b.clone()), "the greyed-out plan when the current one failed");
        state.current = Some((2, Ok(planned.clone())));
        assert_eq!(newest_profile(&state), Some(b.clone()));

        let root = crate::assets::assets_root();
        let registry = crate::builtins::builtin_registry(&root);
        let (_, planner) = rpar_pipeline::session::Session::open(&root.join("tasks/case1-pick-and-place.ron"), &registry).expect("task opens");
        let warm = run_plan_job(&planner.plan_context(), &*planner.mode, false, false, Some(&b), &Progress::new()).expect("warm job");
        let (cold, warm) = (trajectory(&planned), trajectory(&warm));
        assert!(((warm.duration - cold.duration) / cold.duration).abs() < 1e-9, "T warm {} cold {}", warm.duration, cold.duration);
        assert!(warm.iterations < cold.iterations, "warm {} vs cold {} Newton steps", warm.iterations, cold.iterations);
    }
}
