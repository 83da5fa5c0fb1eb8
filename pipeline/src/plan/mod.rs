//! `rpar plan`: the headless pick-and-place / path-following pipeline.
//!
//! task file → registry providers → mode section + replayed probe events →
//! [`path_request`](rpar_sdk::InteractionMode::path_request) → interpolator
//! fit → arc-length rows (eq. 5.4) → the mode's
//! [`sample_path`](rpar_sdk::InteractionMode::sample_path) (poses, IK on one
//! branch, checks) → [`JointPath`] → optimiser (κ ladder) → simulation
//! ([`crate::simulate`]) → export ([`crate::export`]) → `report.json`, files
//! and SVG plots. The pipeline knows no mode: everything mode-specific goes
//! through the SDK seam (see `pipeline/README.md`, "Task files and the mode seam").

pub mod jointpath;
pub mod plots;
pub mod task;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rpar_sdk::mode::{IssueReason, ModeContext, SampledPath};
use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
use rpar_sdk::registry::{InterpolatorKind, ModeKind, OptimizerKind, RobotKind};
use rpar_sdk::{
    GeometricPath, InteractionMode, Interpolator, JointPath, Optimizer, OptimizerContext, OptimizerParams, ProviderConfig, Registry,
    RobotModel, Selection, Trajectory,
};
use serde::{Deserialize, Serialize};

use crate::simulate::{Halt, SimConfig, SimReport, simulate_trajectory};
use crate::tuning::{Outcome, TuningConfig, TuningReport, tune_prepared};
use task::{TaskFile, line_col, section_origin};

/// Why `rpar plan` failed: what, and where.
#[derive(Debug, thiserror::Error)]
pub enum PlanFailure {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The task file is not valid RON for the task format.
    #[error("{file}:{line}:{column}: {message}")]
    TaskSyntax {
        /// The task file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A provider could not be created.
    #[error("{file}: {what}: {message}")]
    Provider {
        /// The task file.
        file: String,
        /// Which field (`robot`, `mode`, …).
        what: &'static str,
        /// The registry's message.
        message: String,
    },
    /// The mode refused its section.
    #[error("{file}:{line}:{column}: mode_section{}: {message}", .field.as_ref().map(|f| format!(".{f}")).unwrap_or_default())]
    ModeSection {
        /// The task file.
        file: String,
        /// 1-based line (of the error, or of the section).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The offending field.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A scripted event was refused (the mode is left as before that event).
    #[error("{file}: events[{index}] (t = {time} s): {message}")]
    Event {
        /// The task file.
        file: String,
        /// Index of the event.
        index: usize,
        /// Its time (s).
        time: f64,
        /// The mode's error.
        message: String,
    },
    /// The mode has no path to plan yet.
    #[error("the mode has no path to plan (need start, goal and a complete workflow)")]
    NoPath,
    /// A pipeline stage failed.
    #[error("{stage}: {message}")]
    Stage {
        /// `fit`, `sample`, `joint-path`, `optimise`, `simulate`, `export`, `plot`.
        stage: &'static str,
        /// What went wrong.
        message: String,
    },
    /// The path failed the mode's checks; `report.json` lists them.
    #[error("path checks failed: {}", .issues.iter().map(|i| i.description.clone()).collect::<Vec<_>>().join("; "))]
    Checks {
        /// Every offending range.
        issues: Vec<IssueReport>,
        /// The report (with the checks) that was written.
        report: Box<PlanReport>,
    },
}

fn stage(stage: &'static str) -> impl Fn(&dyn std::fmt::Display) -> PlanFailure {
    move |e| PlanFailure::Stage { stage, message: e.to_string() }
}

/// One failed check, located on the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IssueReport {
    /// Spline segment (0: start → first control point, …).
    pub segment: usize,
    /// Last spline segment the range reaches.
    pub segment_end: usize,
    /// Path parameter range.
    pub s_start: f64,
    /// End of the range.
    pub s_end: f64,
    /// Why.
    pub reason: IssueReason,
    /// One line for people.
    pub description: String,
}

/// The checks part of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ChecksReport {
    /// No issue at all.
    pub passed: bool,
    /// Samples checked.
    pub samples: usize,
    /// Every offending range.
    pub issues: Vec<IssueReport>,
}

/// One rung of the κ ladder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KappaRow {
    /// κ_τ.
    pub kappa_tau: f64,
    /// κ_v.
    pub kappa_v: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Certified lower bound (s).
    pub lower_bound_s: Option<f64>,
    /// Energy E_opt (s).
    pub energy: f64,
}

/// The simulation part of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimSummary {
    /// Ran to the end without m_u > 1.
    pub completed: bool,
    /// max m_u.
    pub max_mu: f64,
    /// Joint (0-based) of max m_u.
    pub max_mu_joint: usize,
    /// The halt, if any.
    pub halt: Option<String>,
    /// Largest EE deviation (mm); `None` when only the halt is known.
    pub max_ee_deviation_mm: Option<f64>,
    /// Control steps simulated.
    pub steps: usize,
    /// κ_τ of the simulated plan.
    pub kappa_tau: f64,
}

/// A halt (m_u > 1) in plain numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HaltReport {
    /// Time (s).
    pub time_s: f64,
    /// Joint, 1-based as on the robot.
    pub joint: usize,
    /// `torque` or `velocity`.
    pub constraint: String,
    /// The simulated value (N·m or rad/s).
    pub value: f64,
    /// The bound it exceeded.
    pub bound: f64,
    /// m_u at the halt.
    pub mu: f64,
}

/// One attempt of the §4.5.3 loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttemptReport {
    /// κ_τ of the plan.
    pub kappa_tau: f64,
    /// Try at this κ (1-based).
    pub try_index: usize,
    /// Kp used.
    pub kp: Vec<f64>,
    /// Kd used.
    pub kd: Vec<f64>,
    /// Planned duration (s), when the plan succeeded.
    pub duration_s: Option<f64>,
    /// `completed`, `halted` or `plan-failed`.
    pub outcome: String,
    /// max m_u (completed) or m_u at the halt.
    pub max_mu: Option<f64>,
    /// Largest EE deviation (mm), completed runs.
    pub max_ee_deviation_mm: Option<f64>,
    /// The halt, if any.
    pub halt: Option<HaltReport>,
    /// One line for people.
    pub description: String,
}

/// The §4.5.3 loop in the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuningSummary {
    /// Some attempt completed with m_u ≤ 1.
    pub completed: bool,
    /// κ_τ of the completed attempt.
    pub kappa_tau: Option<f64>,
    /// Its duration (s).
    pub duration_s: Option<f64>,
    /// Its gains.
    pub kp: Option<Vec<f64>>,
    /// Its gains.
    pub kd: Option<Vec<f64>>,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptReport>,
    /// One line: the result, or that no κ of the ladder completed.
    pub result: String,
}

/// `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PlanReport {
    /// Task name.
    pub task: String,
    /// Providers used, by kind.
    pub providers: Vec<String>,
    /// Points of the path request (m), start … goal.
    pub points: Vec<[f64; 3]>,
    /// Cartesian path length (m).
    pub path_length_m: f64,
    /// Checks.
    pub checks: ChecksReport,
    /// N.
    pub segments: usize,
    /// κ_τ, κ_v of the reported trajectory.
    pub kappa: (f64, f64),
    /// Optimised duration t_opt (s).
    pub duration_s: Option<f64>,
    /// Certified lower bound (s).
    pub lower_bound_s: Option<f64>,
    /// E_opt.
    pub energy: Option<f64>,
    /// Largest EE speed on the grid (m/s).
    pub max_ee_speed_m_s: Option<f64>,
    /// Largest joint speed on the grid (rad/s).
    pub max_joint_speed: Option<f64>,
    /// Largest |τ| at the midpoints (N·m).
    pub max_abs_torque: Option<f64>,
    /// The final simulation: the completed run of the tuning loop, or the
    /// last halt (or the single run when the loop is off).
    pub simulation: Option<SimSummary>,
    /// The §4.5.3 tuning loop (attempts and result).
    pub tuning: Option<TuningSummary>,
    /// κ_τ of the trajectory written to the program files (the one the
    /// simulation validated when the loop completed).
    pub program_kappa_tau: Option<f64>,
    /// max m_u (simulation).
    pub max_mu: Option<f64>,
    /// The κ ladder.
    pub kappa_table: Vec<KappaRow>,
    /// Files written (relative to the output folder).
    pub files: Vec<String>,
    /// Figures the mode reports through
    /// [`InteractionMode::report_metrics`] (e.g. `tracking_mean_mm` of a
    /// traced curve against the task's ground truth).
    #[serde(default)]
    pub mode_metrics: std::collections::BTreeMap<String, f64>,
}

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
}

/// The settings a re-plan needs.
#[derive(Clone, Debug)]
pub struct TaskSettings {
    /// Name.
    pub name: String,
    /// Planning.
    pub plan: task::PlanSettings,
    /// Simulation.
    pub sim: task::SimSettings,
}

/// What one re-plan produced (no files).
pub struct Replan {
    /// The fitted path.
    pub path: Box<dyn GeometricPath>,
    /// The sampled path (poses, q, issues).
    pub samples: SampledPath,
    /// Knot stamps of the request points (chord length, eq. 4.5).
    pub stamps: Vec<f64>,
    /// The request points.
    pub points: Vec<nalgebra::Point3<f64>>,
    /// Joint path, trajectory and simulation, when the checks passed.
    pub plan: Option<(JointPath, Trajectory, Option<SimReport>)>,
}

/// The providers and settings of a re-plan without the mode (cheap to
/// clone, `Send`): a host plans a mode snapshot
/// ([`InteractionMode::snapshot`]) with it off its main thread.
#[derive(Clone)]
pub struct PlanContext {
    /// The robot.
    pub robot: Arc<dyn RobotModel>,
    /// The interpolator.
    pub interpolator: Arc<dyn Interpolator>,
    /// The optimiser.
    pub optimizer: Arc<dyn Optimizer>,
    /// Settings.
    pub task: TaskSettings,
}

impl PlanContext {
    /// The context a mode sees.
    pub fn mode_context(&self) -> ModeContext<'_> {
        ModeContext { robot: Some(&*self.robot), interpolator: Some(&*self.interpolator) }
    }

    /// Fit → samples → checks → joint path → optimise (κ of the task) →
    /// simulate (when `simulate`), for `mode`'s present path request.
    pub fn replan(&self, mode: &dyn InteractionMode, simulate: bool) -> Result<Replan, PlanFailure> {
        let req = mode.path_request().ok_or(PlanFailure::NoPath)?;
        let ctx = self.mode_context();
        // A mode that fits its own path (a traced curve, §5.3.2) supplies it
        // with its segment stamps; otherwise fit the request points.
        let (path, stamps) = match mode.own_path(&ctx) {
            Some(own) => (own.path, own.stamps),
            None => (self.interpolator.fit(&req.points, &req.fit).map_err(|e| stage("fit")(&e))?, chord_stamps(&req.points)),
        };
        let n = self.task.plan.segments;
        let s = path.arc_length_samples(2 * n);
        let samples = mode.sample_path(&*path, &s, &ctx).map_err(|e| stage("sample")(&e))?;
        let plan = match (&samples.q, samples.issues.is_empty()) {
            (Some(q), true) => {
                let jp = jointpath::from_samples(n, q).map_err(|e| stage("joint-path")(&e))?;
                let params = OptimizerParams { kappa_tau: self.task.plan.kappa_tau, kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() };
                let traj = self.optimizer.optimize(&*self.robot, &jp, self.robot.limits(), &params).map_err(|e| stage("optimise")(&e))?;
                let sim = if simulate { Some(self.simulate(&traj)?) } else { None };
                Some((jp, traj, sim))
            }
            _ => None,
        };
        Ok(Replan { path, samples, stamps, points: req.points, plan })
    }

    /// The trajectory of `jp` at `kappa_tau` (κ_v of the task).
    pub fn optimize(&self, jp: &JointPath, kappa_tau: f64) -> Result<Trajectory, PlanFailure> {
        let params = OptimizerParams { kappa_tau, kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() };
        self.optimizer.optimize(&*self.robot, jp, self.robot.limits(), &params).map_err(|e| stage("optimise")(&format!("κ_τ = {kappa_tau}: {e}")))
    }

    /// The simulation settings of the task (gains: the task's, else the
    /// robot's suggestion, else [`crate::simulate::FALLBACK_GAINS`]).
    pub fn sim_config(&self) -> SimConfig {
        let period = self.task.sim.control_period_s.unwrap_or(self.task.plan.period_s);
        let mut cfg = SimConfig { control_period: period, law: self.task.sim.law, ..SimConfig::for_robot(&*self.robot) };
        if let Some(kp) = &self.task.sim.kp {
            cfg.gains.kp = kp.clone();
        }
        if let Some(kd) = &self.task.sim.kd {
            cfg.gains.kd = kd.clone();
        }
        cfg
    }

    /// Simulates `traj` with the task's controller.
    pub fn simulate(&self, traj: &Trajectory) -> Result<SimReport, PlanFailure> {
        simulate_trajectory(&*self.robot, traj, self.robot.limits(), &self.sim_config()).map_err(|e| stage("simulate")(&e))
    }

    /// The §4.5.3 loop on `jp` (thesis ladder unless the task gives one):
    /// simulate, adjust the gains of the halting joint up to k times, then
    /// re-plan with the next larger κ_τ.
    pub fn tune(&self, jp: &JointPath) -> Result<TuningReport, PlanFailure> {
        let mut context = self.optimizer.prepare(&*self.robot, jp, self.robot.limits()).map_err(|e| stage("optimise")(&e))?;
        self.tune_prepared(&mut *context)
    }

    /// [`tune`](Self::tune) on a path the optimiser has prepared
    /// ([`Optimizer::prepare`] with the robot's limits).
    pub fn tune_prepared(&self, context: &mut dyn OptimizerContext) -> Result<TuningReport, PlanFailure> {
        let t = &self.task.sim.tuning;
        let mut config = TuningConfig {
            params: OptimizerParams { kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() },
            tries_per_kappa: t.tries_per_kappa,
            sim: self.sim_config(),
            ..TuningConfig::default()
        };
        if let Some(l) = &t.kappa_ladder {
            config.kappa_ladder = l.clone();
        }
        tune_prepared(&*self.robot, context, self.robot.limits(), &config).map_err(|e| stage("tune")(&e))
    }

    /// The trajectory of the prepared path at every κ_τ of `kappas` (κ_v of
    /// the task): one path-dynamics evaluation for the whole ladder.
    pub fn ladder(&self, context: &mut dyn OptimizerContext, kappas: &[f64]) -> Vec<Result<Trajectory, PlanFailure>> {
        kappas
            .iter()
            .map(|&kappa_tau| {
                let params = OptimizerParams { kappa_tau, kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() };
                context.solve(&params).map_err(|e| stage("optimise")(&format!("κ_τ = {kappa_tau}: {e}")))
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

fn chord_stamps(points: &[nalgebra::Point3<f64>]) -> Vec<f64> {
    let mut t = vec![0.0];
    for w in points.windows(2) {
        let last = t.last().copied().unwrap_or(0.0);
        t.push(last + (w[1] - w[0]).norm());
    }
    let total = t.last().copied().unwrap_or(1.0).max(1e-300);
    t.iter().map(|x| x / total).collect()
}

fn segment_of(stamps: &[f64], s: f64) -> usize {
    stamps.partition_point(|&t| t <= s).saturating_sub(1).min(stamps.len().saturating_sub(2))
}

impl Planner {
    /// Reads and validates a task file, creates its providers from
    /// `registry` by id, loads the mode section and replays the events.
    pub fn from_task(task_path: &Path, registry: &Registry) -> Result<Self, PlanFailure> {
        let file = task_path.display().to_string();
        let text = std::fs::read_to_string(task_path).map_err(|source| PlanFailure::Io { path: file.clone(), source })?;
        Self::from_task_str(&text, &file, registry)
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
        mode.load_task_section(section, &ctx).map_err(|e| {
            let (l0, c0) = section_origin(text, section);
            let (line, column) = match e.position {
                Some((1, c)) => (l0, c0 + c - 1),
                Some((l, c)) => (l0 + l - 1, c),
                None => (l0, c0),
            };
            PlanFailure::ModeSection { file: file.to_owned(), line, column, field: e.field, message: e.message }
        })?;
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
        if !(t.plan.period_s.is_finite() && t.plan.period_s > 0.0) {
            return Err(bad("period_s", format!("plan.period_s = {} must be > 0", t.plan.period_s)));
        }
        let tu = &t.simulation.tuning;
        if tu.tries_per_kappa == 0 {
            return Err(bad("tries_per_kappa", "simulation.tuning.tries_per_kappa must be ≥ 1".into()));
        }
        if let Some(l) = &tu.kappa_ladder
            && (l.is_empty() || l.iter().any(|k| !(k.is_finite() && *k > 0.0)))
        {
            return Err(bad("kappa_ladder", format!("simulation.tuning.kappa_ladder {l:?} must be non-empty with every κ > 0")));
        }
        Ok(Self {
            robot,
            interpolator,
            optimizer,
            mode,
            ids: vec![t.robot.clone(), t.mode.clone(), interp_id, opt_id],
            task: TaskSettings { name: t.name.clone(), plan: t.plan.clone(), sim: t.simulation.clone() },
            file: t,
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
    /// simulate. Nothing is written.
    pub fn replan(&self) -> Result<Replan, PlanFailure> {
        self.replan_with(!self.task.sim.skip)
    }

    fn replan_with(&self, simulate: bool) -> Result<Replan, PlanFailure> {
        self.plan_context().replan(&*self.mode, simulate)
    }

    /// The simulation settings of the task (see [`PlanContext::sim_config`]).
    pub fn sim_config(&self) -> SimConfig {
        self.plan_context().sim_config()
    }

    /// The §4.5.3 loop (see [`PlanContext::tune`]).
    pub fn tune(&self, jp: &JointPath) -> Result<TuningReport, PlanFailure> {
        self.plan_context().tune(jp)
    }

    fn issues(&self, r: &Replan) -> Vec<IssueReport> {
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

/// One line about an issue reason ([`IssueReason`]'s `Display`).
pub fn reason_text(r: &IssueReason) -> String {
    r.to_string()
}

fn write(out_dir: &Path, name: &str, bytes: &[u8], files: &mut Vec<String>) -> Result<(), PlanFailure> {
    let p = out_dir.join(name);
    std::fs::write(&p, bytes).map_err(|source| PlanFailure::Io { path: p.display().to_string(), source })?;
    files.push(name.to_owned());
    Ok(())
}

fn max_ee_speed(robot: &dyn RobotModel, traj: &Trajectory) -> f64 {
    let mut best: f64 = 0.0;
    for k in 0..traj.q.rows().min(traj.qd.rows()) {
        if let Ok(j) = robot.jacobian(traj.q.row(k)) {
            let qd = nalgebra::DVector::from_column_slice(traj.qd.row(k));
            let v = j.rows(0, 3) * qd;
            best = best.max(v.norm());
        }
    }
    best
}

fn table_max(t: &rpar_sdk::JointTable) -> f64 {
    t.iter_rows().flat_map(|r| r.iter()).fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// Runs a task file end to end and writes `report.json`, `joint_path.json`,
/// `trajectory.csv`, the robot's programs and SVG plots into `out_dir`.
/// The task's providers come from `registry` by id. When the path fails the
/// mode's checks, `report.json` (with the checks) is still written and
/// [`PlanFailure::Checks`] names every offending segment.
pub fn run_plan(task_path: &Path, out_dir: &Path, registry: &Registry) -> Result<PlanReport, PlanFailure> {
    run_plan_with(task_path, out_dir, registry, &Selection::default())
}

/// [`run_plan`] with providers chosen over the task's (see
/// [`Planner::from_task_str_with`]).
pub fn run_plan_with(task_path: &Path, out_dir: &Path, registry: &Registry, overrides: &Selection) -> Result<PlanReport, PlanFailure> {
    let file = task_path.display().to_string();
    let text = std::fs::read_to_string(task_path).map_err(|source| PlanFailure::Io { path: file.clone(), source })?;
    let planner = Planner::from_task_str_with(&text, &file, registry, overrides)?;
    run_planner(&planner, out_dir)
}

/// [`run_plan`] for a prepared planner.
pub fn run_planner(planner: &Planner, out_dir: &Path) -> Result<PlanReport, PlanFailure> {
    std::fs::create_dir_all(out_dir).map_err(|source| PlanFailure::Io { path: out_dir.display().to_string(), source })?;
    let tuning_on = planner.task.sim.tuning.enabled && !planner.task.sim.skip;
    // With the loop on, its attempts are the simulations.
    let r = planner.replan_with(!planner.task.sim.skip && !tuning_on)?;
    let robot = &*planner.robot;
    let mut files = Vec::new();
    let issues = planner.issues(&r);
    let mut report = PlanReport {
        task: planner.task.name.clone(),
        providers: planner.ids.clone(),
        points: r.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
        path_length_m: r.path.arc_length(),
        checks: ChecksReport { passed: issues.is_empty() && r.samples.q.is_some(), samples: r.samples.s.len(), issues: issues.clone() },
        segments: planner.task.plan.segments,
        kappa: (planner.task.plan.kappa_tau, planner.task.plan.kappa_v),
        ..PlanReport::default()
    };
    report.mode_metrics = planner.mode.report_metrics(&planner.context());
    // Path plots (top and side views) are written whatever the checks say.
    let xy: Vec<(f64, f64)> = r.samples.poses.iter().map(|p| (p.translation().x, p.translation().y)).collect();
    let xz: Vec<(f64, f64)> = r.samples.poses.iter().map(|p| (p.translation().x, p.translation().z)).collect();
    let cps_xy: Vec<(f64, f64)> = r.points.iter().map(|p| (p.x, p.y)).collect();
    plots::line_plot(&out_dir.join("path_xy.svg"), "path, top view (m)", "x (m)", "y (m)", &[("path".into(), xy), ("control polygon".into(), cps_xy)])
        .map_err(|e| stage("plot")(&e))?;
    files.push("path_xy.svg".into());
    plots::line_plot(&out_dir.join("path_xz.svg"), "path, side view (m)", "x (m)", "z (m)", &[("path".into(), xz)]).map_err(|e| stage("plot")(&e))?;
    files.push("path_xz.svg".into());
    let Some((jp, traj, sim)) = &r.plan else {
        report.files = files.clone();
        files.push("report.json".into());
        report.files = files;
        let json = serde_json::to_vec_pretty(&report).map_err(|e| stage("report")(&e))?;
        write(out_dir, "report.json", &json, &mut Vec::new())?;
        return Err(PlanFailure::Checks { issues, report: Box::new(report) });
    };
    report.duration_s = Some(traj.duration);
    report.lower_bound_s = traj.lower_bound;
    report.energy = Some(traj.energy);
    report.max_ee_speed_m_s = Some(max_ee_speed(robot, traj));
    report.max_joint_speed = Some(table_max(&traj.qd));
    report.max_abs_torque = Some(table_max(&traj.tau));
    if let Some(sim) = sim {
        report.simulation = Some(sim_summary(sim, planner.task.plan.kappa_tau));
    }
    // §4.5.3: the loop decides which trajectory goes to the program.
    let mut program = traj.clone();
    report.program_kappa_tau = Some(planner.task.plan.kappa_tau);
    // One prepared path for the tuning loop and the κ ladder.
    let context = planner.plan_context();
    let mut prepared = planner.optimizer.prepare(robot, jp, robot.limits()).map_err(|e| stage("optimise")(&e))?;
    if tuning_on {
        let t = context.tune_prepared(&mut *prepared)?;
        report.tuning = Some(tuning_summary(&t));
        match &t.tuned {
            Some(tuned) => {
                report.simulation = Some(sim_summary(&tuned.report, tuned.kappa_tau));
                program = tuned.trajectory.clone();
                report.program_kappa_tau = Some(tuned.kappa_tau);
            }
            None => {
                report.simulation = t.attempts.iter().rev().find_map(|a| match &a.outcome {
                    Outcome::Halted(h) => Some(halt_summary(h, a.kappa_tau)),
                    _ => None,
                });
            }
        }
    }
    report.max_mu = report.simulation.as_ref().map(|s| s.max_mu);
    if planner.task.plan.ladder {
        for (&kt, t) in KAPPA_TAU_LADDER.iter().zip(context.ladder(&mut *prepared, &KAPPA_TAU_LADDER)) {
            let t = t?;
            report.kappa_table.push(KappaRow { kappa_tau: kt, kappa_v: context.task.plan.kappa_v, duration_s: t.duration, lower_bound_s: t.lower_bound, energy: t.energy });
        }
    }
    // Files.
    write(out_dir, "joint_path.json", &serde_json::to_vec(jp).map_err(|e| stage("joint-path")(&e))?, &mut files)?;
    write(out_dir, "trajectory.json", &serde_json::to_vec(traj).map_err(|e| stage("export")(&e))?, &mut files)?;
    let samples = crate::resample::resample(&program, planner.task.plan.period_s).map_err(|e| stage("export")(&e))?;
    let meta = crate::command::ExportMeta { kappa_tau: report.program_kappa_tau, kappa_v: Some(report.kappa.1), date: None };
    for ex in crate::export::exporters_for(robot) {
        let mut buf = Vec::new();
        crate::command::export_samples(robot, &samples, ex.format(), &meta, &mut buf).map_err(|e| stage("export")(&e))?;
        let name = if ex.format() == "csv" { "trajectory.csv".to_owned() } else { format!("program.{}", ex.file_extension()) };
        let name = if ex.format() == "json" { "trajectory_sampled.json".to_owned() } else { name };
        write(out_dir, &name, &buf, &mut files)?;
    }
    // Plots (Fig. 4.6, 4.8).
    let nd = robot.dof();
    let s_grid = &traj.s;
    let s_mid: Vec<f64> = s_grid.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let b: Vec<(f64, f64)> = s_grid.iter().zip(&traj.b).map(|(&s, &b)| (s, b)).collect();
    plots::line_plot(&out_dir.join("b.svg"), "b(s) = ṡ²", "s", "b (1/s²)", &[("b".into(), b)]).map_err(|e| stage("plot")(&e))?;
    let joint_series = |t: &rpar_sdk::JointTable, s: &[f64]| -> Vec<plots::Series> {
        (0..nd).map(|j| (format!("joint {}", j + 1), s.iter().zip(t.iter_rows()).map(|(&s, r)| (s, r[j])).collect())).collect()
    };
    plots::line_plot(&out_dir.join("tau.svg"), "τ(s)", "s", "τ (N·m)", &joint_series(&traj.tau, &s_mid)).map_err(|e| stage("plot")(&e))?;
    plots::line_plot(&out_dir.join("qd.svg"), "q̇(s)", "s", "q̇ (rad/s)", &joint_series(&traj.qd, s_grid)).map_err(|e| stage("plot")(&e))?;
    files.extend(["b.svg", "tau.svg", "qd.svg"].map(String::from));
    files.push("report.json".into());
    report.files = files;
    let json = serde_json::to_vec_pretty(&report).map_err(|e| stage("report")(&e))?;
    write(out_dir, "report.json", &json, &mut Vec::new())?;
    Ok(report)
}

fn sim_summary(sim: &SimReport, kappa_tau: f64) -> SimSummary {
    let (k, _) = sim.mu.iter().enumerate().fold((0, 0.0), |b, (i, &m)| if m > b.1 { (i, m) } else { b });
    SimSummary {
        completed: sim.completed(),
        max_mu: sim.max_mu(),
        max_mu_joint: sim.mu_joint.get(k).copied().unwrap_or(0),
        halt: sim.halt.as_ref().map(|h| h.to_string()),
        max_ee_deviation_mm: Some(sim.max_ee_deviation_mm()),
        steps: sim.steps(),
        kappa_tau,
    }
}

fn halt_summary(h: &Halt, kappa_tau: f64) -> SimSummary {
    SimSummary {
        completed: false,
        max_mu: h.mu,
        max_mu_joint: h.joint,
        halt: Some(h.to_string()),
        max_ee_deviation_mm: None,
        steps: h.step + 1,
        kappa_tau,
    }
}

fn halt_report(h: &Halt) -> HaltReport {
    HaltReport { time_s: h.time, joint: h.joint + 1, constraint: h.constraint.to_string(), value: h.value, bound: h.bound, mu: h.mu }
}

fn tuning_summary(t: &TuningReport) -> TuningSummary {
    let attempts: Vec<AttemptReport> = t
        .attempts
        .iter()
        .map(|a| {
            let head = format!("κ_τ = {}, try {}", a.kappa_tau, a.try_index);
            let (outcome, max_mu, ee, halt, description) = match &a.outcome {
                Outcome::Completed { max_mu, max_ee_deviation_mm } => (
                    "completed",
                    Some(*max_mu),
                    Some(*max_ee_deviation_mm),
                    None,
                    format!("{head}: completed, max m_u {max_mu:.3}, max EE deviation {max_ee_deviation_mm:.2} mm"),
                ),
                Outcome::Halted(h) => ("halted", Some(h.mu), None, Some(halt_report(h)), format!("{head}: {h}")),
                Outcome::PlanFailed(e) => ("plan-failed", None, None, None, format!("{head}: no plan: {e}")),
            };
            AttemptReport {
                kappa_tau: a.kappa_tau,
                try_index: a.try_index,
                kp: a.gains.kp.clone(),
                kd: a.gains.kd.clone(),
                duration_s: a.duration,
                outcome: outcome.into(),
                max_mu,
                max_ee_deviation_mm: ee,
                halt,
                description,
            }
        })
        .collect();
    let result = match &t.tuned {
        Some(x) => format!(
            "completed at κ_τ = {} (T = {:.3} s) after {} attempts: max m_u {:.3} ≤ 1, max EE deviation {:.2} mm",
            x.kappa_tau,
            x.trajectory.duration,
            attempts.len(),
            x.report.max_mu(),
            x.report.max_ee_deviation_mm()
        ),
        None => format!(
            "no κ_τ of the ladder completed in {} attempts; last: {}",
            attempts.len(),
            attempts.last().map(|a| a.description.as_str()).unwrap_or("none")
        ),
    };
    TuningSummary {
        completed: t.tuned.is_some(),
        kappa_tau: t.tuned.as_ref().map(|x| x.kappa_tau),
        duration_s: t.tuned.as_ref().map(|x| x.trajectory.duration),
        kp: t.tuned.as_ref().map(|x| x.gains.kp.clone()),
        kd: t.tuned.as_ref().map(|x| x.gains.kd.clone()),
        attempts,
        result,
    }
}

/// Where the repository's `assets/` folder is, as seen from this crate.
pub fn repo_assets_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}
