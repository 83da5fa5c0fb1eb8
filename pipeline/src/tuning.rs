//! The thesis' tuning loop (§4.5.3, §6.3.3): simulate with the current
//! gains; on a halt, adjust the gains of the offending joint and try again;
//! after `tries_per_kappa` failed tries re-plan with the next larger κ_τ of
//! the ladder (a more conservative barrier: lower torques, longer duration)
//! and start again from the initial gains.
//!
//! **How the gains are varied** (the thesis adjusts "the derivative gains of
//! the joint that violated its limit", §6.3.3; we make that rule explicit):
//!
//! * torque halt at joint j (m_u from |τ/τ̄|): the joint is driven too hard, so
//!   Kd_j ← `torque_kd_scale`·Kd_j (default 0.7) and Kp_j ←
//!   `torque_kp_scale`·Kp_j (default 0.85): a softer joint demands less torque
//!   for the same error;
//! * velocity halt at joint j (m_u from |q̇/q̇̄|): the joint overshoots, so
//!   Kd_j ← `velocity_kd_scale`·Kd_j (default 1.3), more damping.
//!
//! * execution violation (the simulated motion leaves the CFV, hits an
//!   obstacle or itself — issue 18; the host's check, usually the mode's
//!   [`check_motion`](rpar_sdk::InteractionMode::check_motion)): the joint
//!   with the largest tracking error at the deepest point lags its
//!   reference, so Kp_j ← `deviation_kp_scale`·Kp_j (default 1.5) and
//!   Kd_j ← √`deviation_kp_scale`·Kd_j (the same damping ratio).
//!
//! A run is accepted only when it completes with m_u ≤ 1 *and* executes
//! without violation. The other joints keep their gains. Every attempt (κ,
//! try, gains, duration, outcome) is reported.

use rpar_sdk::mode::{MotionCheck, MotionIssue};
use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
use rpar_sdk::{JointPath, Limits, Optimizer, OptimizerContext, OptimizerParams, PlanError, RobotModel, Trajectory};
use rpar_sdk::error::Constraint;

use crate::error::TuningError;
use crate::progress::Progress;
use crate::simulate::{Gains, Halt, SimConfig, SimReport, simulate_trajectory};

/// Settings of the tuning loop.
#[derive(Clone, Debug, PartialEq)]
pub struct TuningConfig {
    /// The κ_τ values to try, in order (default: the thesis' ladder, §4.4.4.1).
    pub kappa_ladder: Vec<f64>,
    /// Optimiser parameters; `kappa_tau` is overwritten by the ladder.
    pub params: OptimizerParams,
    /// Simulations with adjusted gains per κ before re-planning (k, default 5).
    pub tries_per_kappa: usize,
    /// Simulation settings, with the initial gains.
    pub sim: SimConfig,
    /// Kd factor after a torque halt.
    pub torque_kd_scale: f64,
    /// Kp factor after a torque halt.
    pub torque_kp_scale: f64,
    /// Kd factor after a velocity halt.
    pub velocity_kd_scale: f64,
    /// Kp factor after an execution violation (Kd: its square root).
    pub deviation_kp_scale: f64,
}

/// Checks a simulated run of a trajectory (see the module doc); an error
/// stops the loop.
pub type ExecutionCheck<'a> = &'a dyn Fn(&Trajectory, &SimReport) -> Result<MotionCheck, String>;

impl Default for TuningConfig {
    fn default() -> Self {
        Self {
            kappa_ladder: KAPPA_TAU_LADDER.to_vec(),
            params: OptimizerParams::default(),
            tries_per_kappa: 5,
            sim: SimConfig::default(),
            torque_kd_scale: 0.7,
            torque_kp_scale: 0.85,
            velocity_kd_scale: 1.3,
            deviation_kp_scale: 1.5,
        }
    }
}

/// How one attempt ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The simulation ran to the end with m_u ≤ 1.
    Completed {
        /// The largest m_u.
        max_mu: f64,
        /// The largest end-effector deviation (mm).
        max_ee_deviation_mm: f64,
    },
    /// m_u > 1 stopped the simulation.
    Halted(Halt),
    /// The run completed with m_u ≤ 1 but its motion violates a check: the
    /// deepest violation, and how many there are.
    Collides {
        /// The deepest violation.
        issue: MotionIssue,
        /// Violations in all.
        count: usize,
        /// The largest m_u.
        max_mu: f64,
        /// The largest end-effector deviation (mm).
        max_ee_deviation_mm: f64,
    },
    /// The optimiser could not plan at this κ (the κ is skipped).
    PlanFailed(PlanError),
}

/// One attempt of the loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// κ_τ of the plan.
    pub kappa_tau: f64,
    /// κ_v of the plan.
    pub kappa_v: f64,
    /// Try index at this κ (1-based).
    pub try_index: usize,
    /// The gains used.
    pub gains: Gains,
    /// Planned duration (s), if the plan succeeded.
    pub duration: Option<f64>,
    /// What happened.
    pub outcome: Outcome,
}

/// The successful end of the loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    /// κ_τ of the plan that worked.
    pub kappa_tau: f64,
    /// The gains that worked.
    pub gains: Gains,
    /// The plan.
    pub trajectory: Trajectory,
    /// Its simulation.
    pub report: SimReport,
    /// The check of its executed motion, when the loop had one.
    pub execution: Option<MotionCheck>,
}

/// Every attempt, and the result if one completed.
#[derive(Clone, Debug, PartialEq)]
pub struct TuningReport {
    /// All attempts, in order.
    pub attempts: Vec<Attempt>,
    /// The first attempt that completed with m_u ≤ 1 (and executed
    /// without violation, when checked), if any.
    pub tuned: Option<Tuned>,
    /// The check of the last run that completed but violated a check.
    pub last_violation: Option<MotionCheck>,
    /// The host cancelled the loop before it ended: `attempts` are the
    /// runs made until then.
    pub cancelled: bool,
}

/// Adjusts the gains after a halt (see the module doc).
pub fn adjust_gains(gains: &Gains, halt: &Halt, config: &TuningConfig) -> Gains {
    let mut g = gains.clone();
    let j = halt.joint;
    match halt.constraint {
        Constraint::Velocity => g.kd[j] *= config.velocity_kd_scale,
        _ => {
            g.kd[j] *= config.torque_kd_scale;
            g.kp[j] *= config.torque_kp_scale;
        }
    }
    g
}

/// Stiffens the joint that lags most at the deepest violation of a run
/// (see the module doc).
pub fn adjust_gains_for_deviation(gains: &Gains, issue: &MotionIssue, report: &SimReport, config: &TuningConfig) -> Gains {
    let mut g = gains.clone();
    let k = ((issue.t_deepest / report.period).round().max(0.0) as usize).min(report.steps().saturating_sub(1));
    let row = report.joint_error.row(k);
    let j = (0..row.len()).max_by(|&a, &b| row[a].abs().total_cmp(&row[b].abs())).unwrap_or(0);
    if j < g.kp.len() && j < g.kd.len() {
        g.kp[j] *= config.deviation_kp_scale;
        g.kd[j] *= config.deviation_kp_scale.sqrt();
    }
    g
}

/// Runs the loop on `path` with `optimizer` (see the module doc). The path
/// is prepared once ([`Optimizer::prepare`]) for every κ of the ladder.
/// `execution` checks each completed run's motion (`None`: m_u only).
pub fn tune(
    robot: &dyn RobotModel,
    optimizer: &dyn Optimizer,
    path: &JointPath,
    limits: &Limits,
    config: &TuningConfig,
    execution: Option<ExecutionCheck<'_>>,
) -> Result<TuningReport, TuningError> {
    let mut context = optimizer.prepare(robot, path, limits)?;
    tune_prepared(robot, &mut *context, limits, config, execution, None)
}

/// [`tune`] on a path already prepared by the optimiser (`limits` must be
/// the ones it was prepared with), so a host can share one context between
/// the loop and a κ ladder. With `progress`, each attempt is counted
/// (out of κ's × tries) and a cancel ends the loop after the attempt
/// running then (`cancelled` in the report).
pub fn tune_prepared(
    robot: &dyn RobotModel,
    context: &mut dyn OptimizerContext,
    limits: &Limits,
    config: &TuningConfig,
    execution: Option<ExecutionCheck<'_>>,
    progress: Option<&Progress>,
) -> Result<TuningReport, TuningError> {
    if config.kappa_ladder.is_empty() || config.tries_per_kappa == 0 {
        return Err(TuningError::InvalidConfig("need at least one κ and one try per κ".into()));
    }
    if let Some(p) = progress {
        p.stage("tuning loop (§4.5.3)", config.kappa_ladder.len() * config.tries_per_kappa);
    }
    let cancelled = || progress.is_some_and(Progress::is_cancelled);
    let mut attempts = Vec::new();
    let mut last_violation = None;
    for &kappa_tau in &config.kappa_ladder {
        if cancelled() {
            return Ok(TuningReport { attempts, tuned: None, last_violation, cancelled: true });
        }
        let params = OptimizerParams { kappa_tau, ..config.params };
        let plan = match context.solve(&params) {
            Ok(t) => t,
            Err(e @ (PlanError::Infeasible { .. } | PlanError::NotConverged { .. })) => {
                if let Some(p) = progress {
                    // The κ's tries are skipped with it.
                    p.advance_by(config.tries_per_kappa);
                }
                attempts.push(Attempt {
                    kappa_tau,
                    kappa_v: params.kappa_v,
                    try_index: 1,
                    gains: config.sim.gains.clone(),
                    duration: None,
                    outcome: Outcome::PlanFailed(e),
                });
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let mut sim = config.sim.clone();
        // The loop decides on the halt: m_u > 1 always stops a run here.
        sim.halt_on_violation = true;
        for try_index in 1..=config.tries_per_kappa {
            if cancelled() {
                return Ok(TuningReport { attempts, tuned: None, last_violation, cancelled: true });
            }
            if let Some(p) = progress {
                p.advance();
            }
            let report = simulate_trajectory(robot, &plan, limits, &sim)
                .map_err(|source| TuningError::Sim { kappa_tau, attempt: try_index, source })?;
            let mut attempt = Attempt {
                kappa_tau,
                kappa_v: params.kappa_v,
                try_index,
                gains: sim.gains.clone(),
                duration: Some(plan.duration),
                outcome: Outcome::Completed { max_mu: report.max_mu(), max_ee_deviation_mm: report.max_ee_deviation_mm() },
            };
            match &report.halt {
                None => {
                    let checked = match execution {
                        Some(check) => Some(check(&plan, &report).map_err(|message| TuningError::Execution { kappa_tau, attempt: try_index, message })?),
                        None => None,
                    };
                    let deepest = checked.as_ref().and_then(|c| c.issues.iter().max_by(|a, b| a.depth.total_cmp(&b.depth)).cloned());
                    if let (Some(issue), Some(c)) = (deepest, checked.clone()) {
                        let next = adjust_gains_for_deviation(&sim.gains, &issue, &report, config);
                        attempt.outcome = Outcome::Collides { issue, count: c.issues.len(), max_mu: report.max_mu(), max_ee_deviation_mm: report.max_ee_deviation_mm() };
                        attempts.push(attempt);
                        last_violation = Some(c);
                        sim.gains = next;
                        continue;
                    }
                    attempts.push(attempt);
                    let tuned = Tuned { kappa_tau, gains: sim.gains.clone(), trajectory: plan, report, execution: checked };
                    return Ok(TuningReport { attempts, tuned: Some(tuned), last_violation, cancelled: false });
                }
                Some(halt) => {
                    sim.gains = adjust_gains(&sim.gains, halt, config);
                    attempt.outcome = Outcome::Halted(halt.clone());
                    attempts.push(attempt);
                }
            }
        }
    }
    Ok(TuningReport { attempts, tuned: None, last_violation, cancelled: false })
}
