//! Live re-planning off the main thread (Bevy's async compute pool).
//!
//! Every change of the mode's path request bumps
//! [`ModeFeedback::path_generation`]; this plugin then runs the plan job of
//! that generation in the background and publishes its result tagged with
//! the generation it was computed for. A result whose generation is older
//! than the newest request is kept as "previous" but never shown as current;
//! at most one job runs, and requests that arrive meanwhile collapse into
//! one follow-up job for the newest generation.

use std::sync::Arc;

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};

use rpar_pipeline::SimReport;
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
/// session (plain data and shared providers) and run on a worker.
pub type PlanJob = Box<dyn FnOnce() -> Result<PlanOutcome, String> + Send>;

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
    running: Option<(u64, Task<Result<PlanOutcome, String>>)>,
}

impl PlanState {
    /// Whether a job is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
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
    let Some((generation, task)) = &mut state.running else {
        return;
    };
    let generation = *generation;
    let Some(result) = check_ready(task) else {
        return;
    };
    state.running = None;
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
    if busy || up_to_date || wanted == 0 {
        return;
    }
    let Some(builder) = world.get_resource::<PlanJobBuilder>().cloned() else {
        return;
    };
    let Some(job) = (builder.0)(world) else {
        return;
    };
    // A provider that panics must not take the editor down with it.
    let task = AsyncComputeTaskPool::get().spawn(async move {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
            .unwrap_or_else(|_| Err("the plan job panicked (see the log)".to_owned()))
    });
    world.resource_mut::<PlanState>().running = Some((wanted, task));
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
                Some(Box::new(move || {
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
}
