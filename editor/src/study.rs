//! `rpar study run`: an editor session locked to a condition profile
//! (thesis §6.6). The profile's providers are checked against the opened
//! task, its locked parameters applied, its panels alone shown; every edit
//! goes through an [`EditGate`] that classifies it ([`rpar_study::classify`])
//! and refuses what the condition does not allow. Everything that happens
//! is appended to a crash-safe trial log ([`rpar_study::TrialLog`]): the
//! profile's hash, steps entered and left, operations with their outcome,
//! plans with their checks and collisions, attempts, completion, the end of
//! the trial and the questionnaire (Appendix C, Part II).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bevy::prelude::*;
use rpar_sdk::mode::{EditState, IssueReason, ParamValue};
use rpar_sdk::{ProbeAction, ProviderConfig, ProviderKind, Selection};
use rpar_study::{Event, LoadedProfile, Operation, Outcome, Panel, Questionnaire, Refusal, StudyProfile, TrialLog, classify};

use crate::interaction::{EditGate, EditGateSlot, ModeFeedback};
use crate::planning_panels::{PanelAction, PanelActions};
use crate::providers::Providers;
use crate::replan::PlanState;
use crate::session::EditorSession;

/// Where a trial is in its course.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrialPhase {
    /// The participant works on the task.
    Running,
    /// The trial ended; the questionnaire is open.
    Questionnaire,
    /// The questionnaire is saved: nothing more to record.
    Finished,
}

/// What the study window (or a script) asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyCommand {
    /// The participant ends the trial.
    Finish,
    /// The questionnaire's answers.
    Submit(Questionnaire),
}

/// Commands queued this frame.
#[derive(Resource, Default, Debug)]
pub struct StudyCommands(pub Vec<StudyCommand>);

/// The log and the clock, shared by the gate and the study's systems.
struct Recorder {
    log: TrialLog,
    started: Instant,
    phase: TrialPhase,
    /// The last plan failed: the next point edit starts a new attempt.
    last_plan_failed: bool,
    attempts: u32,
    /// Point or orientation edits accepted so far (plans before the first are not the participant's).
    edits: u32,
    /// The last refusal, for the screen.
    refusal: Option<String>,
    /// A record that could not be written (shown; the trial must not go on unnoticed).
    log_error: Option<String>,
}

impl Recorder {
    fn record(&mut self, event: Event) {
        let t = self.started.elapsed().as_secs_f64();
        if let Err(e) = self.log.append(t, event) {
            error!("study log: {e}");
            self.log_error = Some(e.to_string());
        }
    }

    fn refuse(&mut self, r: Refusal) -> String {
        self.record(Event::Operation { operation: r.operation, outcome: Outcome::Refused { reason: r.reason.clone() } });
        self.refusal = Some(r.reason.clone());
        r.reason
    }

    /// `Err` once the trial is over: nothing more is carried out.
    fn running(&self) -> Result<(), String> {
        if self.phase == TrialPhase::Running { Ok(()) } else { Err("the trial has ended".into()) }
    }

    /// Checks `op` against the profile; logs it either way.
    fn operation(&mut self, profile: &StudyProfile, op: Operation) -> Result<(), String> {
        self.running()?;
        match profile.check(op) {
            Ok(()) => {
                self.record(Event::Operation { operation: op, outcome: Outcome::Accepted });
                Ok(())
            }
            Err(r) => Err(self.refuse(r)),
        }
    }
}

/// The running trial.
#[derive(Resource, Clone)]
pub struct StudyRun {
    /// The profile.
    pub profile: Arc<LoadedProfile>,
    /// Anonymised participant id.
    pub participant: String,
    /// The trial log.
    pub log_path: PathBuf,
    recorder: Arc<Mutex<Recorder>>,
}

impl StudyRun {
    fn recorder(&self) -> std::sync::MutexGuard<'_, Recorder> {
        self.recorder.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Where the trial is.
    pub fn phase(&self) -> TrialPhase {
        self.recorder().phase
    }

    /// The last refused operation's reason, if any.
    pub fn last_refusal(&self) -> Option<String> {
        self.recorder().refusal.clone()
    }

    /// A log write that failed, if any.
    pub fn log_error(&self) -> Option<String> {
        self.recorder().log_error.clone()
    }

    /// Seconds since the trial started.
    pub fn elapsed_s(&self) -> f64 {
        self.recorder().started.elapsed().as_secs_f64()
    }

    /// Asks for `op` (e.g. an export from its panel): `Err` with the reason
    /// when the profile refuses it; logged either way.
    pub fn request(&self, op: Operation) -> Result<(), String> {
        self.recorder().operation(&self.profile.profile, op)
    }
}

/// The profile as an [`EditGate`].
struct ProfileGate {
    profile: Arc<LoadedProfile>,
    recorder: Arc<Mutex<Recorder>>,
}

impl EditGate for ProfileGate {
    fn review(&mut self, action: ProbeAction, before: &EditState, after: &EditState) -> Result<(), String> {
        let ops = classify(before, after, Some(action));
        let mut r = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        r.running()?;
        if ops.is_empty() {
            return Ok(());
        }
        if let Err(refusal) = self.profile.profile.check_edit(&ops, after.control_points.len()) {
            return Err(r.refuse(refusal));
        }
        let point_edit = ops.iter().any(|o| matches!(o, Operation::CreatePoint | Operation::InsertPoint | Operation::DeletePoint | Operation::MovePoint));
        if r.last_plan_failed && point_edit {
            r.last_plan_failed = false;
            r.attempts += 1;
            let number = r.attempts;
            r.record(Event::Attempt { number });
        }
        for op in ops {
            r.record(Event::Operation { operation: op, outcome: Outcome::Accepted });
        }
        r.edits += 1;
        Ok(())
    }

    fn review_parameter(&mut self, name: &str, _value: &ParamValue) -> Result<(), String> {
        let mut r = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        let profile = &self.profile.profile;
        if profile.parameters.contains_key(&format!("mode.{name}")) {
            let reason = format!("mode.{name} is fixed by this condition ({})", profile.name);
            return Err(r.refuse(Refusal { operation: Operation::ChangeParameter, reason }));
        }
        r.operation(profile, Operation::ChangeParameter)
    }
}

/// Why a study session cannot start.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The participant id is not an anonymised code.
    #[error("participant id {0:?}: use an anonymised code of letters, digits, '-' or '_' (at most 32), e.g. P07 — never a name")]
    Participant(String),
    /// The task did not open.
    #[error("the profile's task did not open: {0}")]
    Task(String),
    /// The task's providers are not the profile's.
    #[error("{kind}: the task uses {task}, the profile locks {profile}")]
    Provider {
        /// The kind.
        kind: String,
        /// The task's provider.
        task: String,
        /// The profile's.
        profile: String,
    },
    /// A locked parameter the mode does not take.
    #[error("parameters.{name}: {message}")]
    Parameter {
        /// `KIND.NAME`.
        name: String,
        /// Why.
        message: String,
    },
    /// The trial log could not be created.
    #[error("{0}")]
    Log(String),
}

/// Checks an anonymised participant id.
pub fn check_participant(id: &str) -> Result<(), StudyError> {
    let ok = !id.is_empty() && id.len() <= 32 && id.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok { Ok(()) } else { Err(StudyError::Participant(id.to_owned())) }
}

/// The provider selection of a profile: its provider per kind, with its
/// locked `KIND.NAME` parameters (other than the mode's) as options.
pub fn profile_selection(profile: &StudyProfile) -> Result<Selection, String> {
    let mut selection = Selection::default();
    for (kind, id) in &profile.providers {
        let mut config = ProviderConfig::default();
        for (key, value) in &profile.parameters {
            if let Some(name) = key.strip_prefix(&format!("{kind}.")).filter(|_| kind != "mode") {
                config = config.with(name, value);
            }
        }
        selection = selection.select(id, config).map_err(|e| e.to_string())?;
    }
    Ok(selection)
}

/// The log file of a trial: `OUT/<participant>_<profile>_<unix seconds>.jsonl`.
pub fn log_path(out: &Path, participant: &str, profile: &str) -> PathBuf {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    out.join(format!("{participant}_{profile}_{secs}.jsonl"))
}

/// Locks the app's opened session to `profile` and starts the trial:
/// checks the providers, applies the locked parameters, shows only the
/// profile's panels, creates the log (never overwriting one) and records
/// the start. The app must have the session, providers and interaction
/// plugins already.
pub fn start_trial(app: &mut App, profile: LoadedProfile, participant: &str, log: &Path) -> Result<StudyRun, StudyError> {
    check_participant(participant)?;
    let world = app.world_mut();
    let es = world.resource::<EditorSession>();
    if let Some(f) = &es.load_failure {
        return Err(StudyError::Task(format!("{}: {}", f.path.display(), f.message)));
    }
    if es.session.is_none() {
        return Err(StudyError::Task("no session is open".into()));
    }
    let providers = world.resource::<Providers>();
    for (kind, id) in &profile.profile.providers {
        let Some(k) = ProviderKind::from_prefix(kind) else { continue };
        if k == ProviderKind::Tracker {
            continue; // the run's own (the command line selects the profile's)
        }
        let active = providers.ids.get(&k).map_or_else(|| "none".to_owned(), |i| i.as_str().to_owned());
        if &active != id {
            return Err(StudyError::Provider { kind: kind.clone(), task: active, profile: id.clone() });
        }
    }
    if let Some(mode) = &providers.mode {
        let mut mode = mode.lock().unwrap_or_else(|e| e.into_inner());
        if mode.snapshot().is_none() {
            return Err(StudyError::Task("the task's mode gives no snapshot of its state, so its edits cannot be checked".into()));
        }
        let declared = mode.parameters();
        for (key, text) in &profile.profile.parameters {
            let Some(name) = key.strip_prefix("mode.") else { continue };
            let bad = |message: String| StudyError::Parameter { name: key.clone(), message };
            let current = declared.iter().find(|p| p.name == name).ok_or_else(|| bad("the mode has no such parameter".into()))?;
            let value = parse_like(&current.value, text).map_err(bad)?;
            mode.set_parameter(name, value).map_err(|e| bad(e.to_string()))?;
        }
    }
    let mut es = world.resource_mut::<EditorSession>();
    es.simulate = profile.profile.allowed.contains(&Operation::Simulate);
    let trial_log = TrialLog::create(log).map_err(|e| StudyError::Log(e.to_string()))?;
    let recorder = Arc::new(Mutex::new(Recorder {
        log: trial_log,
        started: Instant::now(),
        phase: TrialPhase::Running,
        last_plan_failed: false,
        attempts: 1,
        edits: 0,
        refusal: None,
        log_error: None,
    }));
    let p = &profile.profile;
    recorder.lock().unwrap_or_else(|e| e.into_inner()).record(Event::TrialStart {
        participant: participant.to_owned(),
        profile: p.name.clone(),
        profile_hash: profile.hash.clone(),
        study_task: p.study_task,
        condition: p.condition,
        task: profile.task.clone(),
    });
    if let Some(e) = recorder.lock().unwrap_or_else(|e| e.into_inner()).log_error.clone() {
        return Err(StudyError::Log(e));
    }
    world.insert_resource(crate::panels::ShownPanels(Some(profile.profile.panels.clone())));
    let profile = Arc::new(profile);
    let run = StudyRun { profile: profile.clone(), participant: participant.to_owned(), log_path: log.to_owned(), recorder: recorder.clone() };
    world.resource_mut::<EditGateSlot>().0 = Some(Box::new(ProfileGate { profile, recorder }));
    world.insert_resource(run.clone());
    world.init_resource::<StudyCommands>();
    world.init_resource::<PanelActions>();
    app.add_systems(PreUpdate, filter_requests.after(bevy::input::InputSystems))
        .add_systems(PostUpdate, (apply_commands, log_steps, log_plans).chain());
    Ok(run)
}

/// A profile's parameter text as a value of the parameter's type.
fn parse_like(current: &ParamValue, text: &str) -> Result<ParamValue, String> {
    let t = text.trim();
    match current {
        ParamValue::Bool(_) => t.parse().map(ParamValue::Bool).map_err(|_| format!("{t:?}: expected true or false")),
        ParamValue::Int(_) => t.parse().map(ParamValue::Int).map_err(|_| format!("{t:?}: expected an integer")),
        ParamValue::Float(_) => t.parse::<f64>().ok().filter(|v| v.is_finite()).map(ParamValue::Float).ok_or_else(|| format!("{t:?}: expected a number")),
        ParamValue::Choice(_) => Ok(ParamValue::Choice(t.to_owned())),
    }
}

/// Requests a panel or key made that the profile may refuse: provider and
/// task changes always, saving and settings by the profile.
fn filter_requests(
    run: Res<StudyRun>,
    mut actions: ResMut<PanelActions>,
    mut es: ResMut<EditorSession>,
    keys: Option<ResMut<ButtonInput<KeyCode>>>,
    mut feedback: ResMut<ModeFeedback>,
) {
    let profile = &run.profile.profile;
    let mut r = run.recorder();
    let mut refusals: Vec<String> = Vec::new();
    actions.0.retain(|a| match a {
        PanelAction::SetKappa { .. } | PanelAction::SetLadder(_) | PanelAction::SetGains { .. } | PanelAction::SetLaw(_) => {
            !refused(&mut r, profile, Operation::ChangeParameter, &mut refusals)
        }
        PanelAction::Save(_) => !refused(&mut r, profile, Operation::Save, &mut refusals),
        PanelAction::Open(path) => {
            let reason = format!("A study trial keeps its task ({}); {} not opened", profile.name, path.display());
            refusals.push(r.refuse(Refusal { operation: Operation::ChangeProvider, reason }));
            false
        }
        _ => true,
    });
    if let Some(mut keys) = keys
        && keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight])
        && keys.just_pressed(KeyCode::KeyS)
        && refused(&mut r, profile, Operation::Save, &mut refusals)
    {
        keys.clear_just_pressed(KeyCode::KeyS);
    }
    if es.save_request.is_some() && refused(&mut r, profile, Operation::Save, &mut refusals) {
        es.save_request = None;
    }
    let requests = [
        es.robot_request.take().map(|(id, _)| id),
        es.open_request.take().map(|p| p.display().to_string()),
        es.new_task_request.take().map(|n| format!("a new {} task", n.template.as_ref().map(|t| t.display().to_string()).unwrap_or(n.mode))),
    ];
    for request in requests.into_iter().flatten() {
        let reason = format!("Providers and the task are fixed by this condition ({}); {request} not opened", profile.name);
        refusals.push(r.refuse(Refusal { operation: Operation::ChangeProvider, reason }));
    }
    if let Some(last) = refusals.pop() {
        feedback.last_error = Some(last);
    }
}

/// Checks and logs `op`; `true` (with the reason kept) when refused.
fn refused(r: &mut Recorder, profile: &StudyProfile, op: Operation, refusals: &mut Vec<String>) -> bool {
    match r.operation(profile, op) {
        Ok(()) => false,
        Err(why) => {
            refusals.push(why);
            true
        }
    }
}

fn apply_commands(run: Res<StudyRun>, mut commands: ResMut<StudyCommands>) {
    for c in commands.0.drain(..) {
        let mut r = run.recorder();
        match (c, r.phase) {
            (StudyCommand::Finish, TrialPhase::Running) => {
                r.record(Event::TrialEnd { reason: "confirmed".into() });
                r.phase = TrialPhase::Questionnaire;
            }
            (StudyCommand::Submit(q), TrialPhase::Questionnaire) => match q.validate() {
                Ok(()) => {
                    r.record(Event::Questionnaire(q));
                    r.phase = TrialPhase::Finished;
                }
                Err(e) => r.refusal = Some(format!("questionnaire: {e}")),
            },
            (c, phase) => warn!("study: {c:?} ignored while {phase:?}"),
        }
    }
}

/// Steps entered and left, by the mode's step ids.
fn log_steps(run: Res<StudyRun>, providers: Res<Providers>, mut shown: Local<Option<String>>) {
    let Some(mode) = &providers.mode else { return };
    // The mode's own step: the editor's state follows it a frame later.
    let id = {
        let m = mode.lock().unwrap_or_else(|e| e.into_inner());
        m.steps().get(m.current_step()).map(|s| s.id.clone())
    };
    if *shown == id {
        return;
    }
    let mut r = run.recorder();
    if r.phase != TrialPhase::Running {
        return;
    }
    if let Some(old) = shown.take() {
        r.record(Event::StepLeft { step: old });
    }
    if let Some(new) = &id {
        r.record(Event::StepEntered { step: new.clone() });
    }
    *shown = id;
}

/// Each plan of the participant's edits, with its checks; the completion
/// rule (every check passed, the fixed number of points placed) ends the trial.
fn log_plans(run: Res<StudyRun>, plans: Res<PlanState>, providers: Res<Providers>, mut logged: Local<Option<u64>>) {
    let Some((generation, result)) = &plans.current else { return };
    if *generation != plans.requested || *logged == Some(*generation) {
        return;
    }
    *logged = Some(*generation);
    let mut r = run.recorder();
    if r.phase != TrialPhase::Running || r.edits == 0 {
        return; // the task as opened, before the participant did anything
    }
    let (passed, duration_s, failures, collisions) = match result {
        Ok(outcome) => {
            let issues = outcome.replan.as_ref().map(|p| p.samples.issues.clone()).unwrap_or_default();
            let failures: Vec<String> = issues.iter().map(|i| format!("s {:.3}–{:.3}: {}", i.s_start, i.s_end, i.reason)).collect();
            let collisions = issues.iter().filter(|i| i.reason == IssueReason::OutsideVolume).count() as u32;
            let planned = outcome.trajectory().is_some();
            let failures = if planned || !failures.is_empty() { failures } else { vec![outcome.summary.clone()] };
            (planned && issues.is_empty(), outcome.duration, failures, collisions)
        }
        Err(e) => (false, None, vec![e.clone()], 0),
    };
    r.record(Event::Plan { passed, duration_s, failures, collisions });
    r.last_plan_failed = !passed;
    let points = providers.mode.as_ref().map_or(0, |m| m.lock().unwrap_or_else(|e| e.into_inner()).edit_state().control_points.len());
    let enough = run.profile.profile.control_points.is_none_or(|n| points == n);
    if passed && enough {
        r.record(Event::Completed);
        r.record(Event::TrialEnd { reason: "completed".into() });
        r.phase = TrialPhase::Questionnaire;
    }
}

/// Whether `panel` is among those a study profile shows (always, outside a study).
pub fn shows(panels: Option<&crate::panels::ShownPanels>, panel: Panel) -> bool {
    panels.and_then(|p| p.0.as_ref()).is_none_or(|list| list.contains(&panel))
}
