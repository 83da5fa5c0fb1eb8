//! Trajectory simulation (§4.5, §5.3.6): a discrete controller
//! ([`controller`]) runs every control period on the measured state; its
//! command, saturated at the torque limits, is held while the robot's forward
//! dynamics is integrated ([`integrator`]) over sub-steps; every control step
//! records q, q̇, τ, the joint and Cartesian tracking error and m_u
//! (eq. 4.26, 5.8; [`report`]), and the run halts when m_u > 1.
//!
//! ```
//! use rpar_pipeline::simulate::{SimConfig, simulate};
//! use rpar_pipeline::resample::TimeSampled;
//! use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
//! use rpar_sdk::{JointTable, RobotModel};
//!
//! let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
//! // Hold the arm upright for 0.1 s with gravity feed-forward.
//! let q0 = [0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
//! let rows = vec![q0; 11];
//! let q = JointTable::from_rows(&rows).unwrap();
//! let zero = JointTable::zeros(11, 5);
//! let reference = TimeSampled::new(0.01, q, zero.clone(), zero).unwrap();
//! let mut config = SimConfig::for_robot(&robot);
//! config.law = rpar_pipeline::simulate::ControlLaw::PdGravity;
//! let report = simulate(&robot, &reference, robot.limits(), &config).unwrap();
//! assert!(report.completed() && report.max_ee_deviation() < 1e-6);
//! ```

pub mod controller;
pub mod execution;
pub mod integrator;
pub mod report;

pub use controller::{ControlInput, ControlLaw, Controller, Gains};
pub use execution::{check_execution, executed_motion};
pub use integrator::{Integrator, State};
pub use report::{Halt, SimReport, normalised_measure};

use rpar_sdk::error::Constraint;
use rpar_sdk::{JointTable, Limits, RobotModel, Trajectory};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::resample::{TimeSampled, resample};

/// Default control period: the ACL controller tick, 10 ms.
pub const DEFAULT_CONTROL_PERIOD: f64 = 0.01;

/// Simulation settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Control period T (s) used by [`simulate_trajectory`] to resample the
    /// plan ([`simulate`] takes the reference's own period).
    pub control_period: f64,
    /// Longest integration sub-step (s): each control period is split into
    /// ⌈T / max_substep⌉ equal sub-steps.
    pub max_substep: f64,
    /// Integration scheme.
    pub integrator: Integrator,
    /// Control law.
    pub law: ControlLaw,
    /// Gains.
    pub gains: Gains,
    /// Halt when m_u > 1 (the thesis' behaviour). When false the run goes to
    /// the end with saturated torques and the report still records m_u.
    pub halt_on_violation: bool,
    /// Compute the end-effector deviation (two FK evaluations per step).
    pub cartesian_error: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            control_period: DEFAULT_CONTROL_PERIOD,
            max_substep: 1e-3,
            integrator: Integrator::Rk4,
            law: ControlLaw::Pd,
            gains: Gains { kp: Vec::new(), kd: Vec::new() },
            halt_on_violation: true,
            cartesian_error: true,
        }
    }
}

/// Gains of a robot that suggests none: Kp 50 N·m/rad, Kd 10 N·m·s/rad per joint.
pub const FALLBACK_GAINS: (f64, f64) = (50.0, 10.0);

impl SimConfig {
    /// The default settings with `robot`'s suggested gains
    /// ([`RobotModel::default_gains`]), else [`FALLBACK_GAINS`] on every
    /// joint. ([`Default`] has no gains: a run with them fails with a
    /// joint-count mismatch.)
    pub fn for_robot(robot: &dyn RobotModel) -> Self {
        let n = robot.dof();
        let gains = robot.default_gains().filter(|g| g.fits(n)).unwrap_or_else(|| Gains::uniform(n, FALLBACK_GAINS.0, FALLBACK_GAINS.1));
        Self { gains, ..Self::default() }
    }
}

/// Resamples `traj` at `config.control_period` and simulates it.
pub fn simulate_trajectory(robot: &dyn RobotModel, traj: &Trajectory, limits: &Limits, config: &SimConfig) -> Result<SimReport, SimError> {
    let reference = resample(traj, config.control_period)?;
    simulate(robot, &reference, limits, config)
}

fn check(robot: &dyn RobotModel, reference: &TimeSampled, limits: &Limits, config: &SimConfig) -> Result<usize, SimError> {
    let n = robot.dof();
    for (what, got) in [("reference", reference.ndof()), ("limits", limits.dof()), ("kp", config.gains.kp.len()), ("kd", config.gains.kd.len())] {
        if got != n {
            return Err(SimError::DofMismatch { what, expected: n, got });
        }
    }
    let h = config.max_substep;
    if !(h.is_finite() && h > 0.0) {
        return Err(SimError::InvalidConfig { name: "max_substep", value: h, reason: "must be finite and > 0" });
    }
    let steps = (reference.period() / h - 1e-9).ceil().max(1.0);
    if steps > 1e6 {
        return Err(SimError::InvalidConfig { name: "max_substep", value: h, reason: "gives more than 10^6 sub-steps per control period" });
    }
    if let Some(g) = config.gains.kp.iter().chain(&config.gains.kd).find(|g| !g.is_finite()) {
        return Err(SimError::InvalidConfig { name: "gains", value: *g, reason: "must be finite" });
    }
    Ok(steps as usize)
}

/// Simulates tracking `reference` (one control step per sample) from
/// q(0) = q_ref(0), q̇(0) = q̇_ref(0).
pub fn simulate(robot: &dyn RobotModel, reference: &TimeSampled, limits: &Limits, config: &SimConfig) -> Result<SimReport, SimError> {
    let substeps = check(robot, reference, limits, config)?;
    let n = robot.dof();
    let period = reference.period();
    let h = period / substeps as f64;
    let count = reference.len();
    let mut report = SimReport {
        period,
        q: JointTable::zeros(count, n),
        qd: JointTable::zeros(count, n),
        tau: JointTable::zeros(count, n),
        joint_error: JointTable::zeros(count, n),
        ee_deviation: Vec::with_capacity(if config.cartesian_error { count } else { 0 }),
        mu: Vec::with_capacity(count),
        mu_joint: Vec::with_capacity(count),
        mu_constraint: Vec::with_capacity(count),
        halt: None,
    };
    let mut state = State::new(reference.q().row(0), reference.qd().row(0));
    let mut controller = Controller::new(config.law, config.gains.clone());
    let (mut tau, mut applied) = (vec![0.0; n], vec![0.0; n]);
    let lim = limits.joints();
    let robot_err = |step: usize, source| SimError::Robot { step, time: step as f64 * period, source };
    for k in 0..count {
        let time = k as f64 * period;
        if let Some(joint) = state.q.iter().chain(&state.qd).position(|v| !v.is_finite()) {
            return Err(SimError::Diverged { step: k, time, joint: joint % n });
        }
        let x = ControlInput {
            q_ref: reference.q().row(k),
            qd_ref: reference.qd().row(k),
            qdd_ref: reference.qdd().row(k),
            q: &state.q,
            qd: &state.qd,
        };
        controller.command(robot, &x, &mut tau).map_err(|e| robot_err(k, e))?;
        // m_u (eq. 5.8) per joint; the largest one names the link to highlight.
        let (mut mu, mut joint, mut constraint) = (f64::NEG_INFINITY, 0, Constraint::Torque);
        for j in 0..n {
            let bound = if tau[j] >= 0.0 { lim[j].torque_max } else { -lim[j].torque_min };
            let (m, c) = normalised_measure(tau[j], bound, state.qd[j], lim[j].velocity_max);
            if m > mu {
                (mu, joint, constraint) = (m, j, c);
            }
            applied[j] = tau[j].clamp(lim[j].torque_min, lim[j].torque_max);
            report.joint_error.row_mut(k)[j] = x.q_ref[j] - state.q[j];
        }
        report.q.row_mut(k).copy_from_slice(&state.q);
        report.qd.row_mut(k).copy_from_slice(&state.qd);
        report.tau.row_mut(k).copy_from_slice(&tau);
        if config.cartesian_error {
            let p_ref = robot.fk(x.q_ref).map_err(|e| robot_err(k, e))?.end_effector.translation.vector;
            let p = robot.fk(&state.q).map_err(|e| robot_err(k, e))?.end_effector.translation.vector;
            report.ee_deviation.push((p_ref - p).norm());
        }
        report.mu.push(mu);
        report.mu_joint.push(joint);
        report.mu_constraint.push(constraint);
        if mu > 1.0 && config.halt_on_violation {
            let (value, bound) = match constraint {
                Constraint::Velocity => (state.qd[joint], lim[joint].velocity_max.copysign(state.qd[joint])),
                _ => (tau[joint], if tau[joint] >= 0.0 { lim[joint].torque_max } else { lim[joint].torque_min }),
            };
            report.halt = Some(Halt { step: k, time, joint, constraint, value, bound, mu, q: state.q.clone() });
            truncate(&mut report, k + 1);
            return Ok(report);
        }
        if k + 1 < count {
            for _ in 0..substeps {
                state.step(robot, config.integrator, &applied, h).map_err(|e| robot_err(k, e))?;
            }
        }
    }
    Ok(report)
}

fn truncate(report: &mut SimReport, rows: usize) {
    for t in [&mut report.q, &mut report.qd, &mut report.tau, &mut report.joint_error] {
        let keep = JointTable::from_row_major(t.ndof(), t.as_slice()[..rows * t.ndof()].to_vec());
        if let Some(keep) = keep {
            *t = keep;
        }
    }
}
