//! The planner of one task file: its providers created from a registry
//! by id, the mode section loaded and the events replayed.

use std::path::Path;
use std::sync::Arc;

use rpar_sdk::mode::ModeContext;
use rpar_sdk::registry::{InterpolatorKind, ModeKind, OptimizerKind, RobotKind};
use rpar_sdk::{InteractionMode, Interpolator, JointPath, Optimizer, ProviderConfig, Registry, RobotModel, Selection};

use crate::simulate::SimConfig;
use crate::tuning::TuningReport;
use super::task::{TaskFile, line_col, section_origin};
use super::*;

/// The instantiated providers and the mode of one planning session.
pub struct Planner {
    /// The robot.
    pub robot: Arc<dyn RobotModel>,
    /// The interpolator.
    pub interpolator: Arc<dyn Interpolator>,
    /// The optimiser.
    pub optimizer: Arc<dyn Optimizer>,
    /// The mode.
    pub mode: Box<dyn InteractionMode>,
    /// Provider ids (robot, mode, interpolator, optimiser).
    pub ids: Vec<String>,
    /// Settings.
    pub task: TaskSettings,
    /// The task file as read (the base of a session, see [`crate::session`]).
    pub file: TaskFile,
    /// The b profile of the last [`replan`](Self::replan)'s trajectory, the
    /// optimiser's warm start for the next one (empty before the first).
    last_b: std::sync::Mutex<Vec<f64>>,
}


/// The cell file a task names, resolved against the task's folder.
pub fn task_cell_path(task: &TaskFile, task_file: &str) -> Option<std::path::PathBuf> {
    let dir = Path::new(task_file).parent().unwrap_or(Path::new(""));
    task.cell.as_ref().map(|c| dir.join(c))
}

/// A task's cell must load and stand the task's robot.
fn check_cell(t: &TaskFile, text: &str, file: &str) -> Result<(), PlanFailure> {
    let Some(path) = task_cell_path(t, file) else { return Ok(()) };
    let (line, column) = text.find("cell").map(|o| line_col(text, o)).unwrap_or((1, 1));
    let bad = |message: String| PlanFailure::TaskSyntax { file: file.to_owned(), line, column, message };
    let cell = rpar_sdk::cell::Cell::load(&path).map_err(|e| bad(format!("cell: {e}")))?;
    match &cell.robot {
        Some(r) if *r != t.robot => Err(bad(format!("the cell {} stands {r}, but the task plans for {}", path.display(), t.robot))),
        _ => Ok(()),
    }
}

impl Planner {
    /// Reads and validates a task file, creates its providers from
    /// `registry` by id, loads the mode section and replays the events.
    pub fn from_task(task_path: &Path, registry: &Registry) -> Result<Self, PlanFailure> {
        let file = task_path.display().to_string();
        let text = std::fs::read_to_string(task_path).map_err(|source| PlanFailure::Io { path: file.clone(), source })?;
        Self::from_task_str(&text, &file, registry)
    }

    /// [`from_task`](Self::from_task) with providers chosen over the task's
    /// (see [`from_task_str_with`](Self::from_task_str_with)).
    pub fn from_task_with(task_path: &Path, registry: &Registry, overrides: &Selection) -> Result<Self, PlanFailure> {
        let file = task_path.display().to_string();
        let text = std::fs::read_to_string(task_path).map_err(|source| PlanFailure::Io { path: file.clone(), source })?;
        Self::from_task_str_with(&text, &file, registry, overrides)
    }

    /// As [`from_task`](Self::from_task), from the file's text (`file`
    /// names it in errors).
    pub fn from_task_str(text: &str, file: &str, registry: &Registry) -> Result<Self, PlanFailure> {
        Self::from_task_str_with(text, file, registry, &Selection::default())
    }

    /// As [`from_task_str`](Self::from_task_str), with providers chosen
    /// over the task's (e.g. `rpar plan --use interp/natural-cubic`): a kind
    /// in `overrides` takes its id, and its options are laid over the
    /// task's options for that kind when the id is the task's, or replace
    /// them when the id differs.
    pub fn from_task_str_with(text: &str, file: &str, registry: &Registry, overrides: &Selection) -> Result<Self, PlanFailure> {
        let mut t: TaskFile = ron::from_str(text).map_err(|e| PlanFailure::TaskSyntax {
            file: file.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        check_cell(&t, text, file)?;
        apply_overrides(&mut t, overrides, registry);
        let prov = |what: &'static str| move |e: rpar_sdk::RegistryError| PlanFailure::Provider { file: file.to_owned(), what, message: e.to_string() };
        let robot: Arc<dyn RobotModel> = Arc::from(registry.create::<RobotKind>(&t.robot, &config(&t.robot_options)).map_err(prov("robot"))?);
        let default = |k| registry.default_id(k).map(|i| i.to_string()).unwrap_or_default();
        let interp_id = t.interpolator.clone().unwrap_or_else(|| default(rpar_sdk::ProviderKind::Interpolator));
        let opt_id = t.optimizer.clone().unwrap_or_else(|| default(rpar_sdk::ProviderKind::Optimizer));
        let interpolator: Arc<dyn Interpolator> =
            Arc::from(registry.create::<InterpolatorKind>(&interp_id, &config(&t.interpolator_options)).map_err(prov("interpolator"))?);
        let optimizer: Arc<dyn Optimizer> =
            Arc::from(registry.create::<OptimizerKind>(&opt_id, &config(&t.optimizer_options)).map_err(prov("optimizer"))?);
        let mut mode = registry.create::<ModeKind>(&t.mode, &config(&t.mode_options)).map_err(prov("mode"))?;
        let section = t.mode_section.get_ron();
        let ctx = ModeContext { robot: Some(&*robot), interpolator: Some(&*interpolator) };
        // A blank task: the mode starts at its first step, the events do the rest.
        if t.has_section() {
            mode.load_task_section(section, &ctx).map_err(|e| {
                let (l0, c0) = section_origin(text, section);
                let (line, column) = match e.position {
                    Some((1, c)) => (l0, c0 + c - 1),
                    Some((l, c)) => (l0 + l - 1, c),
                    None => (l0, c0),
                };
                PlanFailure::ModeSection { file: file.to_owned(), line, column, field: e.field, message: e.message }
            })?;
        }
        for (index, ev) in t.events.iter().enumerate() {
            if let Some((w, x, y, z)) = ev.quat_wxyz {
                let norm = (w * w + x * x + y * y + z * z).sqrt();
                if norm.is_nan() || (norm - 1.0).abs() > 1e-6 {
                    return Err(PlanFailure::Event { file: file.to_owned(), index, time: ev.time_s, message: format!("quat_wxyz has norm {norm}, expected a unit quaternion") });
                }
            }
            let event_error = |e: rpar_sdk::ModeError| PlanFailure::Event { file: file.to_owned(), index, time: ev.time_s, message: e.to_string() };
            match &ev.set_parameter {
                Some((name, value)) => mode.set_parameter(name, value.clone()).map_err(event_error)?,
                None => {
                    mode.handle(&ev.to_event(), &ctx).map_err(event_error)?;
                }
            }
        }
        if t.plan.segments < 2 || t.plan.segments > 100_000 {
            let (line, column) = text.find("segments").map(|o| line_col(text, o)).unwrap_or((1, 1));
            return Err(PlanFailure::TaskSyntax { file: file.to_owned(), line, column, message: format!("plan.segments = {} must be in 2 ..= 100000", t.plan.segments) });
        }
        let at = |key: &str| text.find(key).map(|o| line_col(text, o)).unwrap_or((1, 1));
        let bad = |key: &str, message: String| {
            let (line, column) = at(key);
            PlanFailure::TaskSyntax { file: file.to_owned(), line, column, message }
        };
        if let Some(p) = t.simulation.control_period_s
            && !(p.is_finite() && p > 0.0)
        {
            return Err(bad("control_period_s", format!("simulation.control_period_s = {p} must be > 0")));
        }
        for (key, k) in [("kappa_tau", t.plan.kappa_tau), ("kappa_v", t.plan.kappa_v)] {
            if !(k.is_finite() && k > 0.0 && k <= 1e6) {
                return Err(bad(key, format!("plan.{key} = {k} must be in (0, 1e6]")));
            }
        }
        if !(t.plan.period_s.is_finite() && t.plan.period_s > 0.0) {
            return Err(bad("period_s", format!("plan.period_s = {} must be > 0", t.plan.period_s)));
        }
        let tu = &t.simulation.tuning;
        if tu.tries_per_kappa == 0 || tu.tries_per_kappa > 100 {
            return Err(bad("tries_per_kappa", format!("simulation.tuning.tries_per_kappa = {} must be in 1 ..= 100", tu.tries_per_kappa)));
        }
        if let Some(l) = &tu.kappa_ladder
            && (l.is_empty() || l.len() > 64 || l.iter().any(|k| !(k.is_finite() && *k > 0.0 && *k <= 1e6)))
        {
            return Err(bad("kappa_ladder", format!("simulation.tuning.kappa_ladder {l:?} must hold 1 … 64 values of κ in (0, 1e6]")));
        }
        Ok(Self {
            robot,
            interpolator,
            optimizer,
            mode,
            ids: vec![t.robot.clone(), t.mode.clone(), interp_id, opt_id],
            task: TaskSettings { name: t.name.clone(), plan: t.plan.clone(), sim: t.simulation.clone() },
            file: t,
            last_b: std::sync::Mutex::default(),
        })
    }

    /// The context the mode sees.
    pub fn context(&self) -> ModeContext<'_> {
        ModeContext { robot: Some(&*self.robot), interpolator: Some(&*self.interpolator) }
    }

    /// The shared providers and settings, detached from the mode: what a
    /// host needs to re-plan a mode snapshot on another thread.
    pub fn plan_context(&self) -> PlanContext {
        PlanContext {
            robot: self.robot.clone(),
            interpolator: self.interpolator.clone(),
            optimizer: self.optimizer.clone(),
            task: self.task.clone(),
        }
    }

    /// Fit → samples → checks → joint path → optimise (κ of the task) →
    /// simulate. No file is written. After the first, each call warm-starts
    /// the optimiser from the previous call's trajectory
    /// ([`PlanContext::replan_warm`]), as an editor re-plans after each edit.
    pub fn replan(&self) -> Result<Replan, PlanFailure> {
        // Copied out: the lock is not held while planning.
        let previous = self.last_b.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let r = self.plan_context().replan_warm(&*self.mode, !self.task.sim.skip, (!previous.is_empty()).then_some(&previous[..]))?;
        if let Some((_, traj, _)) = &r.plan {
            self.last_b.lock().unwrap_or_else(|e| e.into_inner()).clone_from(&traj.b);
        }
        Ok(r)
    }

    pub(crate) fn replan_with(&self, simulate: bool) -> Result<Replan, PlanFailure> {
        self.plan_context().replan(&*self.mode, simulate)
    }

    /// The simulation settings of the task (see [`PlanContext::sim_config`]).
    pub fn sim_config(&self) -> SimConfig {
        self.plan_context().sim_config()
    }

    /// The §4.5.3 loop (see [`PlanContext::tune`]).
    pub fn tune(&self, jp: &JointPath) -> Result<TuningReport, PlanFailure> {
        self.plan_context().tune(jp, &*self.mode)
    }

    pub(crate) fn issues(&self, r: &Replan) -> Vec<IssueReport> {
        r.samples
            .issues
            .iter()
            .map(|i| {
                let (a, b) = (segment_of(&r.stamps, i.s_start), segment_of(&r.stamps, i.s_end));
                let what = reason_text(&i.reason);
                let seg = if a == b { format!("segment {a}") } else { format!("segments {a}–{b}") };
                IssueReport {
                    segment: a,
                    segment_end: b,
                    s_start: i.s_start,
                    s_end: i.s_end,
                    reason: i.reason.clone(),
                    description: format!("{seg} (s = {:.3} … {:.3}): {what}", i.s_start, i.s_end),
                }
            })
            .collect()
    }
}

fn config(map: &std::collections::BTreeMap<String, String>) -> ProviderConfig {
    ProviderConfig { options: map.clone() }
}

/// Lays `overrides` over the task's provider choices (see
/// [`Planner::from_task_str_with`]).
fn apply_overrides(t: &mut TaskFile, overrides: &Selection, registry: &Registry) {
    use rpar_sdk::ProviderKind as K;
    let default = |k| registry.default_id(k).map(|i| i.to_string()).unwrap_or_default();
    for (kind, sel) in &overrides.providers {
        let (id, options): (&mut String, &mut std::collections::BTreeMap<String, String>) = match kind {
            K::Robot => (&mut t.robot, &mut t.robot_options),
            K::Mode => (&mut t.mode, &mut t.mode_options),
            K::Interpolator => (t.interpolator.get_or_insert_with(|| default(K::Interpolator)), &mut t.interpolator_options),
            K::Optimizer => (t.optimizer.get_or_insert_with(|| default(K::Optimizer)), &mut t.optimizer_options),
            K::Tracker => continue,
        };
        if *id != sel.id {
            options.clear();
            *id = sel.id.clone();
        }
        options.extend(sel.config.options.clone());
    }
}
