//! Path-following task files (`assets/tasks/case*.ron`) in the pipeline's
//! `Task(...)` format (`rpar_pipeline::plan::task`, read by `rpar plan`):
//! providers, `mode_section: PathFollowSection(...)` ([`crate::section`]:
//! settings, ground truth, obstacles, the recorded session) and the planning
//! and simulation settings. This crate writes the files (the generator) and
//! reads them back through the mirror struct [`PathFollowTask`] (it cannot
//! depend on the pipeline, which depends on it). [`run_task`] replays and
//! plans a task with this crate's own IK joint path (used by its tests); the
//! full pipeline (simulation, export) is `rpar_pipeline::plan::run_plan`.

use std::collections::BTreeMap;
use std::path::Path;

use rpar_sdk::mode::ModeContext;
use rpar_sdk::{JointPath, Optimizer, OptimizerParams, Trajectory};
use serde::{Deserialize, Serialize};

use crate::check::SweepIssue;
use crate::error::PathFollowError;
use crate::indicatrix::{Indicatrix, indicatrix};
use crate::joint_path::{JointPathOptions, SingularityReport, joint_path};
use crate::section::{PathFollowSection, replay_section};
use crate::synth::GroundTruth;
use crate::workflow::PathFollowMode;

pub use crate::section::{ScriptStep, axis_rotation};

/// `plan: (...)` of a task file (the pipeline's `PlanSettings`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "PlanSettings")]
pub struct TaskPlan {
    /// Joint-path segments N (2N + 1 IK rows).
    pub segments: usize,
    /// κ_τ of the reported trajectory (§6.4.2).
    pub kappa_tau: f64,
    /// κ_v.
    pub kappa_v: f64,
    /// Also solve the whole κ_τ ladder.
    pub ladder: bool,
    /// Export / control period (s).
    pub period_s: f64,
}

/// `simulation.tuning: (...)` (the pipeline's `TuningSettings`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "TuningSettings")]
pub struct TaskTuning {
    /// Run the §4.5.3 loop.
    pub enabled: bool,
    /// Gain adjustments per κ before re-planning.
    pub tries_per_kappa: usize,
    /// κ_τ values to try, in order.
    pub kappa_ladder: Option<Vec<f64>>,
}

/// `simulation.law` (the pipeline's `ControlLaw`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TaskLaw {
    /// τ = Kp e + Kd ė (the thesis' PD).
    Pd,
    /// PD + G(q) (gravity feed-forward).
    PdGravity,
    /// PD + G(q) + friction feed-forward.
    PdGravityFriction,
    /// Computed torque.
    ComputedTorque,
}

/// `simulation: (...)` (the pipeline's `SimSettings`, the fields we set).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "SimSettings")]
pub struct TaskSimulation {
    /// Control period of the simulated controller (s).
    pub control_period_s: Option<f64>,
    /// Control law.
    pub law: TaskLaw,
    /// The tuning loop.
    pub tuning: TaskTuning,
}

/// A path-following task file (`Task(...)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Task")]
pub struct PathFollowTask {
    /// Task name.
    pub name: String,
    /// Robot provider id, e.g. `robot/scorbot-er7`.
    pub robot: String,
    /// The cell the task runs in (relative to the task file): `rpar edit`
    /// tracks with its tracker (the case studies: a replay of the tracing hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<String>,
    /// Mode provider id (`mode/path-following`).
    pub mode: String,
    /// Mode options (none; the mode takes the session's robot and interpolator).
    pub mode_options: BTreeMap<String, String>,
    /// Interpolator provider id (default: the registry's): it fits the
    /// curve model and the orientation profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interpolator: Option<String>,
    /// Optimiser provider id.
    pub optimizer: Option<String>,
    /// The mode's section.
    pub mode_section: PathFollowSection,
    /// Planning settings.
    pub plan: TaskPlan,
    /// Simulation settings.
    pub simulation: TaskSimulation,
}

impl PathFollowTask {
    /// Parses RON text; errors carry the location.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, PathFollowError> {
        ron::from_str(text).map_err(|e| PathFollowError::Task { file: file.into(), message: e.to_string() })
    }

    /// Reads a task file.
    pub fn load(path: &Path) -> Result<Self, PathFollowError> {
        let text = std::fs::read_to_string(path).map_err(|e| PathFollowError::Task { file: path.display().to_string(), message: e.to_string() })?;
        Self::from_ron(&text, &path.display().to_string())
    }

    /// The file text: a header comment, then pretty RON.
    pub fn to_ron(&self) -> Result<String, PathFollowError> {
        let cfg = ron::ser::PrettyConfig::new().compact_arrays(true).struct_names(true);
        let body = ron::ser::to_string_pretty(self, cfg).map_err(|e| PathFollowError::Task { file: self.name.clone(), message: e.to_string() })?;
        Ok(format!(
            "// {}\n// GENERATED by `cargo run -p rpar-mode-path-follow --example generate_tasks` (plugins/mode-path-follow/src/generate.rs);\n// edit the generator, not this file. Lengths mm, angles deg, obstacles SI, in the base frame B.\n{body}\n",
            self.mode_section.description
        ))
    }
}

/// Tracking accuracy of the fitted curve against the ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingAccuracy {
    /// Mean distance (m) of the curve model's samples to the true curve.
    pub mean: f64,
    /// Largest distance (m).
    pub max: f64,
    /// Mean distance (m) of the raw trace (for comparison).
    pub trace_mean: f64,
}

/// What replaying and planning a task gives.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskOutcome {
    /// The mode after the session.
    pub tracking: TrackingAccuracy,
    /// Issues of the swept check after each script step (count).
    pub issue_log: Vec<usize>,
    /// Final issues (empty when collision-free).
    pub issues: Vec<SweepIssue>,
    /// Inclination of every control point (rad) and its α.
    pub inclinations: Vec<(f64, f64)>,
    /// The indicatrix.
    pub indicatrix: Indicatrix,
    /// The joint path.
    pub joint_path: JointPath,
    /// Singularity proximity.
    pub singularity: SingularityReport,
    /// The optimised trajectory.
    pub trajectory: Trajectory,
    /// Largest |τ|/τ_max over the trajectory.
    pub torque_ratio: f64,
    /// Largest |q̇|/q̇_max over the trajectory.
    pub velocity_ratio: f64,
    /// Number of control points.
    pub control_points: usize,
}

/// Replays the task's session through a fresh [`PathFollowMode`] with the
/// session's providers in `ctx`; errors of individual events are returned
/// with the script step that caused them.
pub fn replay(task: &PathFollowTask, ctx: &ModeContext<'_>) -> Result<(PathFollowMode, Vec<usize>), PathFollowError> {
    replay_section(&task.mode_section, ctx).map_err(|e| PathFollowError::Task {
        file: task.name.clone(),
        message: format!("script step {} ({:?}): {}", e.group, e.group.checked_sub(1).and_then(|i| task.mode_section.script.get(i)), e.error),
    })
}

/// Tracking accuracy of the mode's curve model against `gt`.
pub fn tracking_accuracy(mode: &PathFollowMode, gt: &GroundTruth) -> Result<TrackingAccuracy, PathFollowError> {
    let d = mode.directrix().ok_or(PathFollowError::NoCurve)?;
    let dist: Vec<f64> = d.samples().iter().map(|s| gt.distance(&s.p)).collect();
    let trace: Vec<f64> = mode.trace().iter().map(|p| gt.distance(p)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(TrackingAccuracy { mean: mean(&dist), max: dist.iter().copied().fold(0.0, f64::max), trace_mean: mean(&trace) })
}

/// Replays and plans a task end to end with the session's providers:
/// session → ruled surface (must be collision-free) → IK joint path →
/// `optimizer` with the task's κ.
pub fn run_task(task: &PathFollowTask, ctx: &ModeContext<'_>, optimizer: &dyn Optimizer) -> Result<TaskOutcome, PathFollowError> {
    let robot = ctx.robot.ok_or_else(|| PathFollowError::Task { file: task.name.clone(), message: "no robot model".into() })?;
    let (mode, issue_log) = replay(task, ctx)?;
    let gt = task.mode_section.ground_truth.as_ref().ok_or_else(|| PathFollowError::Task { file: task.name.clone(), message: "no ground truth".into() })?;
    let tracking = tracking_accuracy(&mode, gt)?;
    let surface = mode.surface().ok_or(PathFollowError::NoOrientation { k: 0 })?;
    if let Some(i) = mode.issues().first() {
        return Err(PathFollowError::Collides { k: i.control_points.first().copied().unwrap_or(0), reason: i.message() });
    }
    let inclinations = mode.control_points().iter().map(|c| (c.inclination().unwrap_or(f64::NAN), c.alpha)).collect();
    let (directrix, profile) = (mode.directrix().ok_or(PathFollowError::NoCurve)?, mode.profile().ok_or(PathFollowError::NoOrientation { k: 0 })?);
    let pose = |a: f64| {
        let p = directrix.point_at(a);
        Ok(nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(p.coords), profile.rotation(a, &p)?))
    };
    let seed: Vec<f64> = task.mode_section.ik_seed_deg.iter().map(|d| d.to_radians()).collect();
    let opts = JointPathOptions { n_segments: task.plan.segments, ..JointPathOptions::default() };
    let jp = joint_path(robot, &pose, &seed, &opts)?;
    let params = OptimizerParams { kappa_tau: task.plan.kappa_tau, kappa_v: task.plan.kappa_v, ..OptimizerParams::default() };
    let trajectory = optimizer.optimize(robot, &jp.path, robot.limits(), &params)?;
    let lim = robot.limits().joints();
    let ratio = |t: &rpar_sdk::JointTable, f: &dyn Fn(usize) -> f64| t.iter_rows().flat_map(|r| r.iter().enumerate().map(|(j, v)| v.abs() / f(j)).collect::<Vec<_>>()).fold(0.0, f64::max);
    let torque_ratio = ratio(&trajectory.tau, &|j| lim[j].torque_max.abs().max(lim[j].torque_min.abs()));
    let velocity_ratio = ratio(&trajectory.qd, &|j| lim[j].velocity_max);
    Ok(TaskOutcome {
        tracking,
        issue_log,
        issues: mode.issues().to_vec(),
        inclinations,
        indicatrix: indicatrix(surface),
        joint_path: jp.path,
        singularity: jp.singularity,
        trajectory,
        torque_ratio,
        velocity_ratio,
        control_points: mode.control_points().len(),
    })
}
