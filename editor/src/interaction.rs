//! Tracker → mode: polls the active tracker, maps keys to semantic probe
//! actions, feeds both to the active interaction mode as [`ProbeEvent`]s,
//! and publishes the mode's overlay and workflow step.
//!
//! Everything here goes through the SDK traits, so any tracker and any mode
//! (built-in or third-party) work without editor changes.

use bevy::prelude::*;
use rpar_sdk::mode::{EditState, ModeContext, ModeResponse, ParamValue};
use rpar_sdk::{ManualInput, ProbeAction, ProbeEvent, TrackedPose, TrackerStatus};

use crate::overlay_view::ActiveOverlay;
use crate::providers::Providers;

/// Tracker polling, key mapping, mode driving.
pub struct InteractionPlugin;

impl Plugin for InteractionPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<bevy::state::app::StatesPlugin>() {
            app.add_plugins(bevy::state::app::StatesPlugin);
        }
        app.init_resource::<ProbeState>()
            .init_resource::<ModeFeedback>()
            .init_resource::<PendingActions>()
            .init_resource::<ManualProbe>()
            .init_resource::<AcceptedEvents>()
            .init_resource::<PendingParameters>()
            .init_resource::<AcceptedParameters>()
            .init_resource::<TrackerFeed>()
            .init_resource::<EditGateSlot>()
            .init_state::<WorkflowStep>()
            .add_systems(Startup, publish_initial_overlay)
            .add_systems(Update, (manual_probe_input, poll_tracker, keyboard_actions, drive_mode).chain().in_set(ProbeInput));
    }
}

/// The systems that read the probe and drive the mode: what reacts to the
/// probe in the same frame runs after them.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct ProbeInput;

/// The active mode's workflow step (an index into its `steps()`), as a Bevy state.
#[derive(States, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct WorkflowStep(pub usize);

/// The newest probe pose and the tracker's status.
#[derive(Resource, Debug, Clone, Default)]
pub struct ProbeState {
    /// The last pose the tracker reported (possibly stale: see its flag).
    pub pose: Option<TrackedPose>,
    /// Tracker status, or `None` without a tracker.
    pub status: Option<TrackerStatus>,
    /// The standard deviation (m) of the measured tip behind `pose`, when
    /// the tracker estimates one ([`rpar_sdk::Measurement::tip_sigma_m`]).
    pub tip_sigma_m: Option<f64>,
}

/// What the mode said about the last events, for the workflow panel.
#[derive(Resource, Debug, Clone, Default)]
pub struct ModeFeedback {
    /// The last rejection or error, with the action that caused it.
    pub last_error: Option<String>,
    /// Incremented whenever the mode's path request changed: re-plan.
    pub path_generation: u64,
}

/// Actions queued for the mode this frame (from keys, panels or tests).
#[derive(Resource, Debug, Clone, Default)]
pub struct PendingActions(pub Vec<ProbeAction>);

/// Events the mode accepted this frame (the session records them, so
/// replaying them restores the state).
#[derive(Resource, Debug, Clone, Default)]
pub struct AcceptedEvents(pub Vec<ProbeEvent>);

/// Mode parameter changes queued by the panels (name, value).
#[derive(Resource, Debug, Clone, Default)]
pub struct PendingParameters(pub Vec<(String, rpar_sdk::mode::ParamValue)>);

/// Parameter changes the mode accepted this frame (time, name, value), for the session.
#[derive(Resource, Debug, Clone, Default)]
pub struct AcceptedParameters(pub Vec<(f64, String, rpar_sdk::mode::ParamValue)>);

/// A host-side rule over the user's edits (e.g. a user-study profile).
/// While an [`EditGateSlot`] holds one, each probe action is first handled
/// on a copy of the mode ([`InteractionMode::snapshot`]); the gate sees the
/// edit state before and after, and a refused edit never reaches the mode.
///
/// [`InteractionMode::snapshot`]: rpar_sdk::InteractionMode::snapshot
pub trait EditGate: Send + Sync + 'static {
    /// `Ok` lets the edit stand; `Err` is the sentence shown to the user.
    fn review(&mut self, action: ProbeAction, before: &EditState, after: &EditState) -> Result<(), String>;
    /// `Ok` lets a parameter change through; `Err` says why not.
    fn review_parameter(&mut self, name: &str, value: &ParamValue) -> Result<(), String>;
}

/// The active [`EditGate`], if any.
#[derive(Resource, Default)]
pub struct EditGateSlot(pub Option<Box<dyn EditGate>>);

/// The editor's key bindings: key (with Ctrl?) → action.
pub const KEY_BINDINGS: [(KeyCode, bool, ProbeAction, &str); 11] = [
    (KeyCode::Space, false, ProbeAction::Primary, "Space: record / place / select"),
    (KeyCode::KeyX, false, ProbeAction::Secondary, "X: secondary (e.g. redefine the nearest orientation)"),
    (KeyCode::KeyR, false, ProbeAction::Release, "R: end the current stroke"),
    (KeyCode::Enter, false, ProbeAction::Confirm, "Enter: confirm the step"),
    (KeyCode::Escape, false, ProbeAction::Cancel, "Esc: cancel"),
    (KeyCode::Delete, false, ProbeAction::Delete, "Delete: delete the highlighted item"),
    (KeyCode::Insert, false, ProbeAction::Insert, "Insert: insert at the highlighted gap"),
    (KeyCode::KeyZ, true, ProbeAction::Undo, "Ctrl+Z: undo"),
    (KeyCode::KeyY, true, ProbeAction::Redo, "Ctrl+Y: redo"),
    (KeyCode::PageDown, false, ProbeAction::NextStep, "PageDown: next step"),
    (KeyCode::PageUp, false, ProbeAction::PreviousStep, "PageUp: previous step"),
];

/// Keys that move a user-driven probe (x, y, z of B, negative then positive).
pub const PROBE_MOVE_KEYS: [(KeyCode, KeyCode); 3] = [(KeyCode::KeyS, KeyCode::KeyW), (KeyCode::KeyA, KeyCode::KeyD), (KeyCode::KeyQ, KeyCode::KeyE)];

/// Whether the tracker is driven by the user's mouse and keys (a virtual
/// probe): it took a still input when asked once.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManualProbe(pub bool);

/// Mouse and keys to a user-driven tracker ([`Tracker::manual_input`]):
/// Shift + left drag moves the probe in the view plane, Shift + right drag
/// turns it, Shift + wheel moves it in depth, W/S A/D Q/E along x, y, z of B,
/// Home puts it back at its start pose.
#[allow(clippy::too_many_arguments)]
fn manual_probe_input(
    time: Res<Time>,
    providers: Res<Providers>,
    mut manual: ResMut<ManualProbe>,
    mut asked: Local<bool>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    buttons: Option<Res<ButtonInput<MouseButton>>>,
    motion: Option<Res<bevy::input::mouse::AccumulatedMouseMotion>>,
    scroll: Option<Res<bevy::input::mouse::AccumulatedMouseScroll>>,
) {
    let (Some(tracker), Some(keys)) = (&providers.tracker, keys) else {
        return;
    };
    if !*asked {
        *asked = true;
        // A still input (no time, no motion) changes nothing.
        let used = tracker.lock().unwrap_or_else(|e| e.into_inner()).manual_input(&ManualInput::default());
        if manual.0 != used {
            manual.0 = used;
        }
    }
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let axis = |(neg, pos): (KeyCode, KeyCode)| f64::from(i8::from(keys.pressed(pos)) - i8::from(keys.pressed(neg)));
    let mut input = ManualInput { dt: time.delta_secs_f64(), ..ManualInput::default() };
    if !ctrl {
        input.keys_move = PROBE_MOVE_KEYS.map(axis);
    }
    if shift {
        if let Some(m) = motion {
            input.mouse_px = [f64::from(m.delta.x), f64::from(m.delta.y)];
        }
        if let Some(b) = buttons {
            input.drag_translate = b.pressed(MouseButton::Left);
            input.drag_rotate = b.pressed(MouseButton::Right);
        }
        if let Some(s) = scroll {
            input.wheel = f64::from(s.delta.y);
        }
    }
    input.reset = keys.just_pressed(KeyCode::Home);
    let idle = !input.reset && input.keys_move == [0.0; 3] && input.wheel == 0.0 && !(input.mouse_px != [0.0; 2] && (input.drag_translate || input.drag_rotate));
    if !idle {
        tracker.lock().unwrap_or_else(|e| e.into_inner()).manual_input(&input);
    }
}

/// How the tracker is polled: on the main thread every frame (headless
/// tests, cheap trackers), or on a background thread at its own rate, the
/// editor's default (a camera tracker takes tens of ms per stereo pair).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrackerPolling {
    /// Poll in `Update`, every frame.
    #[default]
    EveryFrame,
    /// Poll on a worker thread at up to `hz`.
    Background {
        /// Highest poll rate (Hz).
        hz: u32,
    },
}

/// What the tracker gave besides poses: its camera image and registration
/// (for the AR view).
#[derive(Resource, Debug, Clone, Default)]
pub struct TrackerFeed {
    /// The newest camera image.
    pub view: Option<rpar_sdk::CameraView>,
    /// `T_C_B`, once known.
    pub registration: Option<rpar_sdk::Pose>,
    /// The tracker's running or last finished commissioning step (the cell setup panel).
    pub setup: Option<rpar_sdk::setup::SetupProgress>,
    /// Fresh poses per second the tracker delivered over the last second
    /// (counted where it is polled, so independent of the frame rate).
    pub rate_hz: f64,
}

/// One poll's results.
struct Polled {
    pose: Result<Option<TrackedPose>, rpar_sdk::TrackerError>,
    status: TrackerStatus,
    view: Option<rpar_sdk::CameraView>,
    registration: Option<rpar_sdk::Pose>,
    setup: Option<rpar_sdk::setup::SetupProgress>,
    rate_hz: f64,
    /// The tip σ of the measurement behind a fresh pose.
    tip_sigma_m: Option<f64>,
}

/// The times (s) of the fresh poses of the last second: the tracker's rate.
#[derive(Debug, Default)]
struct RateMeter {
    fresh: std::collections::VecDeque<f64>,
}

impl RateMeter {
    /// Counts a poll at `now` (s) and returns fresh poses per second.
    fn record(&mut self, fresh: bool, now: f64) -> f64 {
        if fresh {
            self.fresh.push_back(now);
        }
        while self.fresh.front().is_some_and(|t| now - t > 1.0) {
            self.fresh.pop_front();
        }
        self.fresh.len() as f64
    }
}

fn poll_once(tracker: &mut dyn rpar_sdk::Tracker, now: f64, meter: &mut RateMeter) -> Polled {
    let pose = tracker.poll(now);
    let fresh = matches!(&pose, Ok(Some(p)) if !p.stale);
    let rate_hz = meter.record(fresh, now);
    let tip_sigma_m = if fresh { measured_tip_sigma(tracker.last_measurement()) } else { None };
    Polled { pose, status: tracker.status(), view: tracker.camera_view(), registration: tracker.registration(), setup: tracker.setup_progress(), rate_hz, tip_sigma_m }
}

/// The tip σ of a measurement that found the probe, if it is a usable number.
fn measured_tip_sigma(m: Option<rpar_sdk::Measurement>) -> Option<f64> {
    m.filter(|m| m.found).and_then(|m| m.tip_sigma_m).filter(|s| s.is_finite() && *s >= 0.0)
}

/// The background poller: the newest result waits in `latest` until the
/// main thread takes it; the thread ends when this resource is dropped.
#[derive(Resource)]
struct TrackerWorker {
    latest: std::sync::Arc<std::sync::Mutex<Option<Polled>>>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for TrackerWorker {
    fn drop(&mut self) {
        // Let the poll in progress finish: a camera library torn down under
        // a running poll at process exit crashes.
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn start_worker(providers: &Providers, hz: u32) -> Option<TrackerWorker> {
    let tracker = providers.tracker.clone()?;
    let latest = std::sync::Arc::new(std::sync::Mutex::new(None));
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (slot, halt) = (latest.clone(), stop.clone());
    let period = std::time::Duration::from_secs_f64(1.0 / f64::from(hz.max(1)));
    let started = std::time::Instant::now();
    let spawned = std::thread::Builder::new().name("rpar-tracker".into()).spawn(move || {
        let mut meter = RateMeter::default();
        while !halt.load(std::sync::atomic::Ordering::Relaxed) {
            let t0 = std::time::Instant::now();
            let polled = {
                let mut t = tracker.lock().unwrap_or_else(|e| e.into_inner());
                // A panicking tracker stops polling; the editor keeps running.
                match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| poll_once(&mut **t, started.elapsed().as_secs_f64(), &mut meter))) {
                    Ok(p) => p,
                    Err(_) => Polled {
                        pose: Ok(None),
                        status: TrackerStatus::Failed("the tracker panicked (see the log)".into()),
                        view: None,
                        registration: None,
                        setup: None,
                        rate_hz: 0.0,
                        tip_sigma_m: None,
                    },
                }
            };
            let failed = matches!(polled.status, TrackerStatus::Failed(_));
            *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(polled);
            if failed {
                break;
            }
            if let Some(rest) = period.checked_sub(t0.elapsed()) {
                std::thread::sleep(rest);
            }
        }
    });
    match spawned {
        Ok(thread) => Some(TrackerWorker { latest, stop, thread: Some(thread) }),
        Err(e) => {
            error!("could not start the tracker thread: {e}");
            None
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn poll_tracker(
    mut commands: Commands,
    time: Res<Time>,
    polling: Option<Res<TrackerPolling>>,
    worker: Option<Res<TrackerWorker>>,
    providers: Res<Providers>,
    mut probe: ResMut<ProbeState>,
    mut feed: ResMut<TrackerFeed>,
    mut started: Local<bool>,
    mut gate: Local<crate::spike_gate::SpikeGate>,
    mut meter: Local<RateMeter>,
) {
    let Some(tracker) = &providers.tracker else {
        return;
    };
    let polled = match polling.as_deref().copied().unwrap_or_default() {
        TrackerPolling::EveryFrame => {
            let mut t = tracker.lock().unwrap_or_else(|e| e.into_inner());
            Some(poll_once(&mut **t, time.elapsed_secs_f64(), &mut meter))
        }
        TrackerPolling::Background { hz } => {
            if !*started {
                *started = true;
                if let Some(w) = start_worker(&providers, hz) {
                    commands.insert_resource(w);
                }
                return;
            }
            worker.and_then(|w| w.latest.lock().unwrap_or_else(|e| e.into_inner()).take())
        }
    };
    // No new poll this frame (background): nothing changed.
    let Some(polled) = polled else {
        return;
    };
    match polled.pose {
        // A fresh pose the probe cannot have reached: hold the last one, stale.
        Ok(Some(pose)) if pose.tip.is_finite() && !pose.stale && !gate.admit(&pose) => {
            if probe.pose.as_ref().is_some_and(|p| !p.stale)
                && let Some(p) = &mut probe.pose
            {
                p.stale = true;
            }
        }
        Ok(Some(pose)) if pose.tip.is_finite() => {
            // Only a new pose is a change (the mode sees motion, not polls).
            let same = probe.pose.as_ref().is_some_and(|p| p.tip == pose.tip && p.stale == pose.stale);
            if !same {
                probe.pose = Some(pose);
                probe.tip_sigma_m = polled.tip_sigma_m;
            }
        }
        Ok(Some(_)) => warn!("tracker returned a non-finite pose; ignored"),
        // Not seen: keep the last pose but never as fresh.
        Ok(None) => {
            if probe.pose.as_ref().is_some_and(|p| !p.stale)
                && let Some(p) = &mut probe.pose
            {
                p.stale = true;
            }
        }
        Err(e) => warn!("tracker: {e}"),
    }
    let status = Some(polled.status);
    if probe.status != status {
        probe.status = status;
    }
    if polled.view.as_ref().map(|v| v.sequence) != feed.view.as_ref().map(|v| v.sequence) {
        feed.view = polled.view;
    }
    if polled.setup != feed.setup {
        feed.setup = polled.setup;
    }
    if polled.rate_hz != feed.rate_hz {
        feed.rate_hz = polled.rate_hz;
    }
    if polled.registration != feed.registration {
        feed.registration = polled.registration;
    }
}

fn keyboard_actions(keys: Option<Res<ButtonInput<KeyCode>>>, mut pending: ResMut<PendingActions>) {
    let Some(keys) = keys else {
        return;
    };
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    for (key, needs_ctrl, action, _) in KEY_BINDINGS {
        if keys.just_pressed(key) && ctrl == needs_ctrl {
            pending.0.push(action);
        }
    }
}

fn publish_initial_overlay(providers: Res<Providers>, mut overlay: ResMut<ActiveOverlay>) {
    if let Some(mode) = &providers.mode {
        overlay.overlay = mode.lock().unwrap_or_else(|e| e.into_inner()).overlay();
    }
}

#[allow(clippy::too_many_arguments)]
fn drive_mode(
    time: Res<Time>,
    providers: Res<Providers>,
    probe: Res<ProbeState>,
    mut pending: ResMut<PendingActions>,
    mut feedback: ResMut<ModeFeedback>,
    mut accepted: ResMut<AcceptedEvents>,
    mut parameters: (ResMut<PendingParameters>, ResMut<AcceptedParameters>),
    mut overlay: ResMut<ActiveOverlay>,
    step: Res<State<WorkflowStep>>,
    mut next_step: ResMut<NextState<WorkflowStep>>,
    mut gate: ResMut<EditGateSlot>,
) {
    let Some(mode) = &providers.mode else {
        pending.0.clear();
        parameters.0.0.clear();
        return;
    };
    let mut mode = mode.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = ModeContext {
        robot: providers.robot.as_deref(),
        interpolator: providers.interpolator.as_deref(),
    };
    // A stale pose is not a probe position the user is holding now.
    let tip = probe.pose.as_ref().filter(|p| !p.stale).map(|p| p.tip.clone());
    let mut actions: Vec<Option<ProbeAction>> = pending.0.drain(..).map(Some).collect();
    if actions.is_empty() && probe.is_changed() && tip.is_some() {
        actions.push(None); // motion only: lets the mode update its highlight
    }
    // A mode just installed (a task opened, a new task) shows its own overlay.
    let mut redraw = providers.is_changed();
    // Parameters first: an action this frame sees the new values.
    for (name, value) in parameters.0.0.drain(..) {
        if let Some(g) = gate.0.as_mut()
            && let Err(why) = g.review_parameter(&name, &value)
        {
            feedback.last_error = Some(format!("parameter {name}: {why}"));
            continue;
        }
        match mode.set_parameter(&name, value.clone()) {
            Ok(()) => {
                parameters.1.0.push((time.elapsed_secs_f64(), name, value));
                feedback.path_generation += 1;
                redraw = true;
            }
            Err(e) => feedback.last_error = Some(format!("parameter {name}: {e}")),
        }
    }
    for action in actions {
        let event = ProbeEvent {
            time: time.elapsed_secs_f64(),
            tip: tip.clone(),
            action,
        };
        // Motion is part of the session only while the mode takes it as
        // input (a stroke being recorded), and only if it changed something.
        let motion_counts = action.is_some() || mode.motion_is_input();
        if let (Some(a), Some(g)) = (action, gate.0.as_mut())
            && let Err(why) = gated(&**mode, g.as_mut(), a, &event, &ctx)
        {
            feedback.last_error = Some(format!("{a}: {why}"));
            continue;
        }
        let response = mode.handle(&event, &ctx);
        if motion_counts && matches!(&response, Ok(r) if action.is_some() || *r != ModeResponse::Unchanged) {
            accepted.0.push(event.clone());
        }
        match response {
            Ok(ModeResponse::Unchanged) => {}
            Ok(ModeResponse::OverlayChanged) => redraw = true,
            Ok(ModeResponse::PathChanged) => {
                feedback.path_generation += 1;
                redraw = true;
            }
            Ok(ModeResponse::StepChanged { .. }) => redraw = true,
            Err(e) => {
                let what = action.map_or("probe motion".to_owned(), |a| a.to_string());
                feedback.last_error = Some(format!("{what}: {e}"));
            }
        }
    }
    if redraw {
        overlay.overlay = mode.overlay();
    }
    let current = mode.current_step();
    if step.get().0 != current {
        next_step.set(WorkflowStep(current));
    }
}

/// Runs `event` on a copy of `mode` and lets `gate` review the edit: `Ok`
/// apply it (also when the mode refuses it: its own message then shows),
/// `Err` refused by the gate, with the reason.
fn gated(mode: &dyn rpar_sdk::InteractionMode, gate: &mut dyn EditGate, action: ProbeAction, event: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<(), String> {
    let Some(mut copy) = mode.snapshot() else {
        return Err("this mode cannot be restricted (it gives no snapshot of its state)".into());
    };
    let before = mode.edit_state();
    if copy.handle(event, ctx).is_err() {
        return Ok(());
    }
    gate.review(action, &before, &copy.edit_state())
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::providers::ProvidersPlugin;
    use nalgebra::{Isometry3, Point3};
    use rpar_sdk::mode::{PathRequest, StepInfo};
    use rpar_sdk::prelude::*;
    use rpar_sdk::registry::{ModeKind, TrackerKind};
    use rpar_sdk::{ModeError, OverlayItem, Rgba, Selection, Shape, Style, TrackerError};

    #[test]
    fn the_rate_counts_fresh_poses_of_the_last_second() {
        let mut meter = RateMeter::default();
        let mut hz = 0.0;
        for k in 0..90 {
            hz = meter.record(true, f64::from(k) / 30.0);
            meter.record(false, (f64::from(k) + 0.5) / 30.0); // a poll without a fresh pose counts nothing
        }
        assert!((hz - 31.0).abs() <= 1.0, "{hz}");
        assert_eq!(meter.record(false, 90.0 / 30.0 + 5.0), 0.0);
    }

    #[test]
    fn only_a_found_measurement_with_a_usable_sigma_is_shown() {
        let m = |found, tip_sigma_m| rpar_sdk::Measurement {
            found,
            position: None,
            quaternion: None,
            tip: None,
            markers: Vec::new(),
            reprojection_px: None,
            tip_sigma_m,
            solve_us: 0,
        };
        assert_eq!(measured_tip_sigma(Some(m(true, Some(0.0011)))), Some(0.0011));
        assert_eq!(measured_tip_sigma(Some(m(false, Some(0.0011)))), None, "no probe, no σ");
        assert_eq!(measured_tip_sigma(Some(m(true, Some(f64::NAN)))), None);
        assert_eq!(measured_tip_sigma(Some(m(true, Some(-1.0)))), None);
        assert_eq!(measured_tip_sigma(Some(m(true, None))), None);
        assert_eq!(measured_tip_sigma(None), None);
    }

    /// Two steps: record points on Primary, Confirm moves on; Delete is refused.
    #[derive(Default)]
    struct Recorder {
        points: Vec<Point3<f64>>,
        step: usize,
    }
    impl InteractionMode for Recorder {
        fn steps(&self) -> Vec<StepInfo> {
            ["record", "done"]
                .map(|id| StepInfo { id: id.into(), title: id.into(), hint: String::new() })
                .to_vec()
        }
        fn current_step(&self) -> usize {
            self.step
        }
        fn handle(&mut self, e: &ProbeEvent, _: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
            match (e.action, &e.tip) {
                (Some(ProbeAction::Primary), Some(tip)) => {
                    self.points.push(Point3::from(tip.translation()));
                    Ok(ModeResponse::PathChanged)
                }
                (Some(ProbeAction::Confirm), _) => {
                    self.step = 1;
                    Ok(ModeResponse::StepChanged { to: "done".into() })
                }
                (Some(a), _) => Err(ModeError::NotAllowed { action: a.to_string(), step: "record".into() }),
                (None, _) => Ok(ModeResponse::Unchanged),
            }
        }
        fn path_request(&self) -> Option<PathRequest> {
            None
        }
        fn overlay(&self) -> Overlay {
            Overlay {
                items: vec![OverlayItem {
                    id: "points".into(),
                    shape: Shape::Points(self.points.clone()),
                    style: Style { color: Rgba::GREEN, width: 1.0 },
                    highlight: false,
                    tooltip: None,
                }],
            }
        }
    }

    /// A probe moving along x by 1 cm per poll.
    struct Sweep(u32);
    impl Tracker for Sweep {
        fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError> {
            self.0 += 1;
            let tip = Pose::new(Frame::Base, Frame::Tip, Isometry3::translation(0.01 * self.0 as f64, 0.0, 0.3));
            Ok(Some(TrackedPose { stamp: now, tip, confidence: 1.0, stale: false }))
        }
        fn status(&self) -> TrackerStatus {
            TrackerStatus::Tracking
        }
    }

    fn app() -> App {
        let mut r = Registry::new();
        r.register::<ModeKind>(ProviderInfo::builtin("mode/recorder", "tests", "0", "").expect("id"), |_: &ProviderConfig| {
            Ok(Box::new(Recorder::default()) as Box<dyn InteractionMode>)
        })
        .expect("register");
        r.register::<TrackerKind>(ProviderInfo::builtin("tracker/sweep", "tests", "0", "").expect("id"), |_: &ProviderConfig| {
            Ok(Box::new(Sweep(0)) as Box<dyn Tracker>)
        })
        .expect("register");
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(ProvidersPlugin { registry: Arc::new(r), selection: Selection::default() })
            .init_resource::<ActiveOverlay>()
            .init_resource::<ButtonInput<KeyCode>>()
            .add_plugins(InteractionPlugin);
        app.update();
        app
    }

    fn press(app: &mut App, key: KeyCode) {
        let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        keys.release_all();
        keys.clear();
        keys.press(key);
        app.update();
        let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        keys.release(key);
        keys.clear();
    }

    fn overlay_points(app: &App) -> Vec<Point3<f64>> {
        match &app.world().resource::<ActiveOverlay>().overlay.items[0].shape {
            Shape::Points(p) => p.clone(),
            other => panic!("unexpected shape {other:?}"),
        }
    }

    #[test]
    fn keys_and_tracked_poses_drive_the_mode_and_its_overlay() {
        let mut app = app();
        assert!(matches!(app.world().resource::<ProbeState>().status, Some(TrackerStatus::Tracking)));
        press(&mut app, KeyCode::Space);
        press(&mut app, KeyCode::Space);
        let points = overlay_points(&app);
        assert_eq!(points.len(), 2);
        assert!(points[1].x > points[0].x, "second point recorded where the probe moved to");
        assert_eq!(app.world().resource::<ModeFeedback>().path_generation, 2);

        // Refused actions are reported, not applied.
        press(&mut app, KeyCode::Delete);
        let err = app.world().resource::<ModeFeedback>().last_error.clone().expect("error");
        assert!(err.starts_with("Delete: action Delete is not allowed"), "{err}");
        assert_eq!(overlay_points(&app).len(), 2);

        // Confirm moves the workflow state.
        assert_eq!(*app.world().resource::<State<WorkflowStep>>().get(), WorkflowStep(0));
        press(&mut app, KeyCode::Enter);
        app.update(); // state transitions apply on the next frame
        assert_eq!(*app.world().resource::<State<WorkflowStep>>().get(), WorkflowStep(1));
    }

    #[test]
    fn ctrl_bindings_need_ctrl() {
        let mut app = app();
        {
            let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
            keys.press(KeyCode::ControlLeft);
            keys.press(KeyCode::KeyZ);
        }
        // Run only the key mapping: Undo is queued, no bare Z action.
        app.world_mut().run_system_cached(keyboard_actions).expect("run");
        assert_eq!(app.world().resource::<PendingActions>().0, vec![ProbeAction::Undo]);
    }
}
