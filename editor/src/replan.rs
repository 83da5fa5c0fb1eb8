//! Live re-planning off the main thread (Bevy's async compute pool).
//!
//! Every change of the mode's path request bumps
//! [`ModeFeedback::path_generation`]; this plugin then runs the plan job of
//! that generation in the background and publishes its result tagged with
//! the generation it was computed for. A result whose generation is older
//! than the newest request is kept as "previous" but never shown as current;
//! at most one job runs, and requests that arrive meanwhile collapse into
//! one follow-up job for the newest generation.
//!
//! A running job reports its progress ([`Progress`]: the κ_τ ladder's
//! rungs, the tuning loop's attempts) and can be cancelled
//! ([`PlanState::cancel`]): it stops after the unit of work running then.
//! A job cancelled before its trajectory was planned publishes nothing, so
//! the last good result stays shown; one cancelled later publishes what it
//! finished ([`PlanOutcome::cancelled`] says what was cut short). A
//! cancelled generation is not started again until the next edit.

use std::sync::Arc;

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};

use rpar_pipeline::{Progress, ProgressState, SimReport};
use rpar_pipeline::plan::Replan;
use rpar_sdk::Trajectory;

use crate::interaction::ModeFeedback;

/// A plan computed in the background: what the view shows.
#[derive(Clone, Default)]
pub struct PlanOutcome {
    /// One-line summary (duration, checks) for the panels.
    pub summary: String,
    /// Duration of the optimised trajectory (s), if planning got that far.
    pub duration: Option<f64>,
    /// The fitted path, its samples and checks, and the joint path,
    /// trajectory and simulation when the checks passed.
    pub replan: Option<Arc<Replan>>,
    /// The κ_τ ladder on the same joint path (κ_τ, trajectory or why not).
    pub ladder: Vec<(f64, Result<Trajectory, String>)>,
    /// Wall time of the job (ms).
    pub compute_ms: f64,
    /// The §4.5.3 loop, run when the simulation at the task's κ halted.
    pub tuning: Option<Arc<rpar_pipeline::TuningReport>>,
    /// What a cancel cut short (e.g. "κ_τ ladder: 3 of 5 rungs solved").
    pub cancelled: Option<String>,
}

impl std::fmt::Debug for PlanOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlanOutcome").field("summary", &self.summary).field("duration", &self.duration).finish_non_exhaustive()
    }
}

impl PlanOutcome {
    /// The optimised trajectory, if any.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.replan.as_ref()?.plan.as_ref().map(|(_, t, _)| t)
    }

    /// The simulation of the trajectory, if run.
    pub fn simulation(&self) -> Option<&SimReport> {
        self.replan.as_ref()?.plan.as_ref()?.2.as_ref()
    }

    /// The mode's check of the simulated motion, if simulated.
    pub fn execution(&self) -> Option<&rpar_sdk::mode::MotionCheck> {
        self.replan.as_ref()?.execution.as_ref()
    }
}

/// The work of one re-plan, built on the main thread from a snapshot of the
/// session (plain data and shared providers) and run on a worker, which
/// reports to and checks the [`Progress`] it is handed.
pub type PlanJob = Box<dyn FnOnce(&Progress) -> Result<PlanOutcome, String> + Send>;

/// Builds the job for the current session state; `None` when there is
/// nothing to plan yet. Set by whatever knows how to plan (the pipeline).
#[derive(Resource, Clone)]
pub struct PlanJobBuilder(pub Arc<BuildPlanJob>);

/// What a [`PlanJobBuilder`] calls.
pub type BuildPlanJob = dyn Fn(&World) -> Option<PlanJob> + Send + Sync;

/// The published plan state.
#[derive(Resource, Default)]
pub struct PlanState {
    /// Generation of the newest request.
    pub requested: u64,
    /// The result for `requested`, once available: the only one shown as current.
    pub current: Option<(u64, Result<PlanOutcome, String>)>,
    /// The newest older result, shown greyed out while the current one computes.
    pub previous: Option<(u64, Result<PlanOutcome, String>)>,
    /// The generation whose job was cancelled (not re-started until the
    /// next edit).
    pub cancelled: Option<u64>,
    running: Option<Running>,
}

struct Running {
    generation: u64,
    task: Task<Result<PlanOutcome, String>>,
    progress: Arc<Progress>,
}

impl PlanState {
    /// Whether a job is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// What the running job reports, if one runs (and has reported).
    pub fn progress(&self) -> Option<ProgressState> {
        self.running.as_ref().map(|r| r.progress.snapshot())
    }

    /// Whether the running job was asked to stop.
    pub fn cancelling(&self) -> bool {
        self.running.as_ref().is_some_and(|r| r.progress.is_cancelled())
    }

    /// Whether the newest request's job was cancelled (so the result shown,
    /// if any, is an older one).
    pub fn was_cancelled(&self) -> bool {
        self.cancelled == Some(self.requested)
    }

    /// Asks the running job to stop after its present unit of work.
    pub fn cancel(&mut self) {
        if let Some(r) = &self.running {
            r.progress.cancel();
            self.cancelled = Some(r.generation);
        }
    }
}

/// Schedules and collects background plans.
pub struct ReplanPlugin;

impl Plugin for ReplanPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<PlanState>()
            .add_systems(Update, (collect_finished, start_job).chain());
    }
}

fn collect_finished(mut state: ResMut<PlanState>) {
    let Some(running) = &mut state.running else {
        return;
    };
    let generation = running.generation;
    let Some(result) = check_ready(&mut running.task) else {
        return;
    };
    let cancelled = running.progress.is_cancelled();
    state.running = None;
    if cancelled && result.is_err() {
        // Nothing finished: the last good result stays shown.
        return;
    }
    if generation == state.requested {
        state.current = Some((generation, result));
    } else {
        state.previous = Some((generation, result));
    }
}

fn start_job(world: &mut World) {
    let wanted = world.resource::<ModeFeedback>().path_generation;
    let (requested, busy) = {
        let state = world.resource::<PlanState>();
        (state.requested, state.running.is_some())
    };
    if wanted != requested {
        let mut state = world.resource_mut::<PlanState>();
        state.requested = wanted;
        // The shown result is now out of date.
        if let Some(old) = state.current.take() {
            state.previous = Some(old);
        }
    }
    let state = world.resource::<PlanState>();
    let up_to_date = state.current.as_ref().is_some_and(|(g, _)| *g == wanted);
    if busy || up_to_date || wanted == 0 || state.was_cancelled() {
        return;
    }
    let Some(builder) = world.get_resource::<PlanJobBuilder>().cloned() else {
        return;
    };
    let Some(job) = (builder.0)(world) else {
        return;
    };
    let progress = Arc::new(Progress::new());
    let reported = progress.clone();
    // A provider that panics must not take the editor down with it.
    let task = AsyncComputeTaskPool::get().spawn(async move {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(&reported)))
            .unwrap_or_else(|_| Err("the plan job panicked (see the log)".to_owned()))
    });
    world.resource_mut::<PlanState>().running = Some(Running { generation: wanted, task, progress });
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::time::Duration;

    use super::*;

    fn app(delay_ms: u64, jobs: Arc<AtomicU64>) -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .init_resource::<ModeFeedback>()
            .insert_resource(PlanJobBuilder(Arc::new(move |world: &World| {
                let generation = world.resource::<ModeFeedback>().path_generation;
                jobs.fetch_add(1, Ordering::SeqCst);
                Some(Box::new(move |_: &Progress| {
                    std::thread::sleep(Duration::from_millis(delay_ms));
                    Ok(PlanOutcome {
                        summary: format!("plan of generation {generation}"),
                        duration: Some(generation as f64),
                        ..PlanOutcome::default()
                    })
                }) as PlanJob)
            })))
            .add_plugins(ReplanPlugin);
        app
    }

    fn bump(app: &mut App) {
        app.world_mut().resource_mut::<ModeFeedback>().path_generation += 1;
    }

    fn settle(app: &mut App) {
        for _ in 0..500 {
            app.update();
            let s = app.world().resource::<PlanState>();
            if !s.is_running() && s.current.is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        panic!("plan did not finish");
    }

    #[test]
    fn results_are_published_for_the_newest_request_only() {
        let jobs = Arc::new(AtomicU64::new(0));
        let mut app = app(30, jobs.clone());
        app.update();
        assert!(app.world().resource::<PlanState>().current.is_none(), "nothing requested yet");

        bump(&mut app);
        app.update(); // job for generation 1 starts
        // Three more edits while it runs: they collapse into one follow-up.
        for _ in 0..3 {
            bump(&mut app);
            app.update();
            let s = app.world().resource::<PlanState>();
            assert!(s.current.is_none(), "a result older than the request is never current");
        }
        settle(&mut app);
        let s = app.world().resource::<PlanState>();
        let (generation, result) = s.current.as_ref().expect("current");
        assert_eq!(*generation, 4);
        assert_eq!(result.as_ref().map(|o| o.duration), Ok(Some(4.0)));
        assert_eq!(s.previous.as_ref().map(|(g, _)| *g), Some(1), "the stale result is kept as previous");
        assert_eq!(jobs.load(Ordering::SeqCst), 2, "one job for generation 1, one for 4");
    }

    #[test]
    fn an_edit_demotes_the_current_result() {
        let jobs = Arc::new(AtomicU64::new(0));
        let mut app = app(0, jobs);
        bump(&mut app);
        settle(&mut app);
        bump(&mut app);
        app.update();
        let s = app.world().resource::<PlanState>();
        assert!(s.current.as_ref().is_none_or(|(g, _)| *g == 2));
        assert_eq!(s.previous.as_ref().map(|(g, _)| *g), Some(1));
    }

    /// A job of `units` steps of `step_ms` each that stops at a cancel
    /// (after `must_finish` steps, it has a result to publish).
    fn stepping_app(units: usize, step_ms: u64, must_finish: usize) -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .init_resource::<ModeFeedback>()
            .insert_resource(PlanJobBuilder(Arc::new(move |world: &World| {
                let generation = world.resource::<ModeFeedback>().path_generation;
                Some(Box::new(move |progress: &Progress| {
                    progress.stage("rungs", units);
                    let mut done = 0;
                    while done < units && !progress.is_cancelled() {
                        std::thread::sleep(Duration::from_millis(step_ms));
                        done += 1;
                        progress.advance();
                    }
                    if done < must_finish {
                        return Err("cancelled before a result".to_owned());
                    }
                    let cancelled = (done < units).then(|| format!("{done} of {units}"));
                    Ok(PlanOutcome { summary: format!("generation {generation}"), duration: Some(done as f64), cancelled, ..PlanOutcome::default() })
                }) as PlanJob)
            })))
            .add_plugins(ReplanPlugin);
        app
    }

    fn wait_until(app: &mut App, what: &str, done: impl Fn(&PlanState) -> bool) {
        for _ in 0..2000 {
            app.update();
            if done(app.world().resource::<PlanState>()) {
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        panic!("timed out waiting for {what}");
    }

    #[test]
    fn a_cancel_publishes_what_finished_and_is_not_restarted() {
        let mut app = stepping_app(50, 10, 1);
        bump(&mut app);
        wait_until(&mut app, "two steps", |s| s.progress().is_some_and(|p| p.done >= 2));
        let p = app.world().resource::<PlanState>().progress().expect("running");
        assert_eq!((p.what.as_str(), p.total), ("rungs", 50));
        app.world_mut().resource_mut::<PlanState>().cancel();
        assert!(app.world().resource::<PlanState>().cancelling());
        wait_until(&mut app, "the cancelled job", |s| !s.is_running());
        let s = app.world().resource::<PlanState>();
        let (g, r) = s.current.as_ref().expect("what finished is published");
        let o = r.as_ref().expect("ok");
        assert_eq!(*g, 1);
        let done = o.duration.expect("steps") as usize;
        assert!((2..50).contains(&done), "stopped early, after {done} steps");
        assert_eq!(o.cancelled.as_deref(), Some(format!("{done} of 50").as_str()));
        // Not started again by itself…
        for _ in 0..20 {
            app.update();
        }
        assert!(!app.world().resource::<PlanState>().is_running(), "a cancelled generation is not restarted");
        // …but the next edit plans again, in full.
        bump(&mut app);
        app.update();
        assert!(app.world().resource::<PlanState>().is_running());
    }

    #[test]
    fn a_job_cancelled_before_its_result_leaves_the_last_good_one_shown() {
        let mut app = stepping_app(3, 1, 3);
        bump(&mut app);
        wait_until(&mut app, "the first plan", |s| s.current.is_some() && !s.is_running());
        let app_state = |app: &mut App| app.world().resource::<PlanState>().current.as_ref().map(|(g, r)| (*g, r.is_ok()));
        assert_eq!(app_state(&mut app), Some((1, true)));
        // A slow job now: cancelled at once, it has nothing to publish.
        let mut slow = stepping_app(40, 10, 40);
        std::mem::swap(app.world_mut().resource_mut::<PlanJobBuilder>().as_mut(), slow.world_mut().resource_mut::<PlanJobBuilder>().as_mut());
        bump(&mut app);
        app.update();
        app.world_mut().resource_mut::<PlanState>().cancel();
        wait_until(&mut app, "the cancelled job", |s| !s.is_running());
        let s = app.world().resource::<PlanState>();
        assert!(s.current.is_none(), "no result for generation 2");
        assert_eq!(s.previous.as_ref().map(|(g, r)| (*g, r.is_ok())), Some((1, true)), "generation 1 stays shown (as older)");
        assert_eq!(s.cancelled, Some(2));
    }
}
