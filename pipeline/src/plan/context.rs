//! The re-plan context: the providers and settings of one planning
//! session without the mode, and what one re-plan produces.

use std::sync::Arc;

use rpar_sdk::mode::{ModeContext, MotionCheck, SampledPath};
use rpar_sdk::{GeometricPath, InteractionMode, Interpolator, JointPath, Optimizer, OptimizerContext, OptimizerParams, RobotModel, Trajectory};

use crate::simulate::{SimConfig, SimReport, check_execution, simulate_trajectory};
use crate::progress::Progress;
use crate::tuning::{TuningConfig, TuningReport, tune_prepared};
use super::*;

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
    /// The mode's check of the simulated motion, when simulated.
    pub execution: Option<MotionCheck>,
    /// Where no trajectory exists (the optimiser proved the path
    /// infeasible), located on the path.
    pub infeasible: Option<InfeasibleStretch>,
}

/// A stretch of the path on which no timing meets a bound (e.g. the static
/// gravity torque exceeds τ̄): what, where and by how much.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InfeasibleStretch {
    /// First path parameter of the stretch.
    pub s_start: f64,
    /// Last path parameter of the stretch.
    pub s_end: f64,
    /// The joint, 0-based.
    pub joint: usize,
    /// `torque` or `velocity`.
    pub constraint: String,
    /// By how much the bound is exceeded whatever the timing (N·m or rad/s).
    pub excess: f64,
    /// The optimiser's segments (first, last).
    pub segments: (usize, usize),
}

impl std::fmt::Display for InfeasibleStretch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "no trajectory exists for s = {:.3} … {:.3}: joint {} {} bound exceeded by {:.4} whatever the timing (optimiser segments {}–{})",
            self.s_start,
            self.s_end,
            self.joint + 1,
            self.constraint,
            self.excess,
            self.segments.0,
            self.segments.1
        )
    }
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
        self.replan_warm(mode, simulate, None)
    }

    /// [`replan`](Self::replan) with the optimiser warm-started from the b
    /// profile of the previous plan ([`Optimizer::optimize_warm`]): what an
    /// editor does after each edit. The result is the cold one to the
    /// optimiser's tolerance.
    pub fn replan_warm(&self, mode: &dyn InteractionMode, simulate: bool, previous_b: Option<&[f64]>) -> Result<Replan, PlanFailure> {
        let req = mode.path_request().ok_or(PlanFailure::NoPath)?;
        // The sampling and the optimiser split their work with the helper
        // thread (`rpar_sdk::fork`): wake it while the path is fitted.
        rpar_sdk::fork::warm_up();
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
        let mut infeasible = None;
        let plan = match (&samples.q, samples.issues.is_empty()) {
            (Some(q), true) => {
                // (Again, while the joint path and its coefficients are formed,
                // when the simulation will run next to T*.)
                if simulate {
                    rpar_sdk::fork::warm_up();
                }
                let jp = jointpath::from_samples(n, q).map_err(|e| stage("joint-path")(&e))?;
                let params = OptimizerParams { kappa_tau: self.task.plan.kappa_tau, kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() };
                let limits = self.robot.limits();
                // The simulation runs while the optimiser finishes (T*).
                let simulated = std::sync::OnceLock::new();
                let solved = match (previous_b, simulate) {
                    (_, true) => self.optimizer.optimize_alongside(&*self.robot, &jp, limits, &params, previous_b, &|traj| {
                        let _ = simulated.set(self.simulate(traj));
                    }),
                    (Some(b), false) => self.optimizer.optimize_warm(&*self.robot, &jp, limits, &params, b),
                    (None, false) => self.optimizer.optimize(&*self.robot, &jp, limits, &params),
                };
                match solved {
                    Ok(traj) => {
                        // (An optimiser that never called `alongside`: simulate now.)
                        let sim = if simulate { Some(simulated.into_inner().unwrap_or_else(|| self.simulate(&traj))?) } else { None };
                        Some((jp, traj, sim))
                    }
                    Err(rpar_sdk::PlanError::Infeasible { first_segment, last_segment, joint, constraint, excess }) => {
                        // Segment i of the N-segment grid spans samples 2i … 2i + 2.
                        let at = |k: usize| samples.s.get(k.min(samples.s.len().saturating_sub(1))).copied().unwrap_or(0.0);
                        infeasible = Some(InfeasibleStretch {
                            s_start: at(2 * first_segment),
                            s_end: at(2 * last_segment + 2),
                            joint,
                            constraint: constraint.to_string(),
                            excess,
                            segments: (first_segment, last_segment),
                        });
                        None
                    }
                    Err(e) => return Err(stage("optimise")(&e)),
                }
            }
            _ => None,
        };
        let execution = match &plan {
            Some((_, traj, Some(sim))) => Some(check_execution(mode, &ctx, traj, sim).map_err(|e| stage("check-execution")(&e))?),
            _ => None,
        };
        Ok(Replan { path, samples, stamps, points: req.points, plan, execution, infeasible })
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
    /// simulate, adjust the gains of the halting (or lagging) joint up to k
    /// times, then re-plan with the next larger κ_τ; a run counts only when
    /// `mode`'s check of its motion passes too.
    pub fn tune(&self, jp: &JointPath, mode: &dyn InteractionMode) -> Result<TuningReport, PlanFailure> {
        let mut context = self.optimizer.prepare(&*self.robot, jp, self.robot.limits()).map_err(|e| stage("optimise")(&e))?;
        self.tune_prepared(&mut *context, mode)
    }

    /// [`tune`](Self::tune) on a path the optimiser has prepared
    /// ([`Optimizer::prepare`] with the robot's limits).
    pub fn tune_prepared(&self, context: &mut dyn OptimizerContext, mode: &dyn InteractionMode) -> Result<TuningReport, PlanFailure> {
        self.tune_observed(context, mode, None)
    }

    /// [`tune_prepared`](Self::tune_prepared), counting its attempts in
    /// `progress` and ending early when that is cancelled.
    pub fn tune_observed(&self, context: &mut dyn OptimizerContext, mode: &dyn InteractionMode, progress: Option<&Progress>) -> Result<TuningReport, PlanFailure> {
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
        let ctx = self.mode_context();
        let check = |traj: &Trajectory, sim: &SimReport| check_execution(mode, &ctx, traj, sim).map_err(|e| e.to_string());
        tune_prepared(&*self.robot, context, self.robot.limits(), &config, Some(&check), progress).map_err(|e| stage("tune")(&e))
    }

    /// The trajectory of the prepared path at every κ_τ of `kappas` (κ_v of
    /// the task): one path-dynamics evaluation for the whole ladder.
    pub fn ladder(&self, context: &mut dyn OptimizerContext, kappas: &[f64]) -> Vec<Result<Trajectory, PlanFailure>> {
        self.ladder_observed(context, kappas, None)
    }

    /// [`ladder`](Self::ladder), counting its rungs in `progress`; when
    /// that is cancelled the rungs solved until then are returned (the
    /// result is then shorter than `kappas`).
    pub fn ladder_observed(&self, context: &mut dyn OptimizerContext, kappas: &[f64], progress: Option<&Progress>) -> Vec<Result<Trajectory, PlanFailure>> {
        if let Some(p) = progress {
            p.stage("κ_τ ladder", kappas.len());
        }
        let mut rungs = Vec::with_capacity(kappas.len());
        for &kappa_tau in kappas {
            if progress.is_some_and(Progress::is_cancelled) {
                break;
            }
            let params = OptimizerParams { kappa_tau, kappa_v: self.task.plan.kappa_v, ..OptimizerParams::default() };
            rungs.push(context.solve(&params).map_err(|e| stage("optimise")(&format!("κ_τ = {kappa_tau}: {e}"))));
            if let Some(p) = progress {
                p.advance();
            }
        }
        rungs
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

pub(crate) fn segment_of(stamps: &[f64], s: f64) -> usize {
    stamps.partition_point(|&t| t <= s).saturating_sub(1).min(stamps.len().saturating_sub(2))
}
