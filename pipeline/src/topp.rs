//! What `rpar topp` prints, for any [`Optimizer`] from the registry: one
//! report per κ pair (the thesis' ladders with `ladder`), the path prepared
//! once ([`Optimizer::prepare`]) for all of them.
//!
//! The JSON of one report: `{"optimizer", "kappa_tau", "kappa_v",
//! "duration", "lower_bound", "energy", "iterations", "solve_us", "b",
//! "tau", "qd", "qd_mid", "resampled"}`. `solve_us` of the first solve
//! includes the preparation (path dynamics, start); `qd` is at the grid
//! points, `qd_mid` and `tau` at the segment midpoints.

use std::time::Instant;

use rpar_sdk::optimizer::{KAPPA_TAU_LADDER, KAPPA_V_LADDER};
use rpar_sdk::{JointPath, JointTable, Limits, Optimizer, OptimizerParams, PlanError, RobotModel, Trajectory};
use serde::{Deserialize, Serialize};

use crate::resample::resample;

/// What to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToppRequest {
    /// Every (κ_τ, κ_v) of the thesis' ladders instead of `params`' pair.
    pub ladder: bool,
    /// κ and the rest of the optimiser's parameters.
    pub params: OptimizerParams,
    /// Also resample at this time step (s).
    pub dt: Option<f64>,
    /// Time this many further whole calls per κ pair (0: none).
    pub repeat: usize,
}

/// Wall times of repeated whole calls (prepare + solve) in one process.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepeatTimes {
    /// Calls timed.
    pub calls: usize,
    /// Median (µs).
    pub median_us: f64,
    /// Fastest (µs).
    pub min_us: f64,
}

/// The trajectory resampled at a uniform time step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResampledJson {
    /// Time step (s).
    pub dt: f64,
    /// Times (s).
    pub t: Vec<f64>,
    /// q(t).
    pub q: Vec<Vec<f64>>,
    /// q̇(t).
    pub qd: Vec<Vec<f64>>,
    /// q̈(t).
    pub qdd: Vec<Vec<f64>>,
    /// τ(t) by inverse dynamics.
    pub tau: Vec<Vec<f64>>,
}

/// One solve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToppReport {
    /// Provider id of the optimiser.
    pub optimizer: String,
    /// κ_τ.
    pub kappa_tau: f64,
    /// κ_v.
    pub kappa_v: f64,
    /// Duration (s).
    pub duration: f64,
    /// Certified lower bound (s), when the optimiser gives one.
    pub lower_bound: Option<f64>,
    /// T*, the time-optimal duration of the same discretised problem (s),
    /// when the optimiser computes it.
    #[serde(default)]
    pub t_star: Option<f64>,
    /// `(duration − T*)/T*`.
    #[serde(default)]
    pub gap_to_t_star: Option<f64>,
    /// E_opt.
    pub energy: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall time of the solve (µs).
    pub solve_us: f64,
    /// b at the grid points.
    pub b: Vec<f64>,
    /// τ at the midpoints.
    pub tau: Vec<Vec<f64>>,
    /// q̇ at the grid points.
    pub qd: Vec<Vec<f64>>,
    /// q̇ at the midpoints, `q'(s_mid) √((b_i + b_{i+1})/2)`.
    pub qd_mid: Vec<Vec<f64>>,
    /// The resampled trajectory, when a time step was asked for.
    pub resampled: Option<ResampledJson>,
    /// Repeated whole calls, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat: Option<RepeatTimes>,
}

/// Times `calls` whole calls of `optimizer` (preparation and solve), each
/// checked to give `duration` again.
fn repeat_times(robot: &dyn RobotModel, optimizer: &dyn Optimizer, path: &JointPath, limits: &Limits, params: &OptimizerParams, calls: usize, duration: f64) -> Result<RepeatTimes, PlanError> {
    let mut us = Vec::with_capacity(calls);
    for _ in 0..calls {
        let t = Instant::now();
        let traj = optimizer.prepare(robot, path, limits)?.solve(params)?;
        us.push(t.elapsed().as_secs_f64() * 1e6);
        if traj.duration != duration {
            return Err(PlanError::InvalidPath(format!("a repeated solve gave {} s, the first {duration} s", traj.duration)));
        }
    }
    us.sort_by(f64::total_cmp);
    let median_us = if calls % 2 == 1 { us[calls / 2] } else { 0.5 * (us[calls / 2 - 1] + us[calls / 2]) };
    Ok(RepeatTimes { calls, median_us, min_us: us[0] })
}

fn rows(t: &JointTable) -> Vec<Vec<f64>> {
    t.iter_rows().map(<[f64]>::to_vec).collect()
}

/// q̇ at the segment midpoints from the midpoint rows of q' and the mean b.
pub fn midpoint_velocities(path: &JointPath, b: &[f64]) -> JointTable {
    let n = path.n_segments();
    let mut out = JointTable::zeros(n, path.ndof());
    for i in 0..n.min(b.len().saturating_sub(1)) {
        let rb = (0.5 * (b[i] + b[i + 1])).max(0.0).sqrt();
        for (o, d) in out.row_mut(i).iter_mut().zip(path.dq().row(2 * i + 1)) {
            *o = d * rb;
        }
    }
    out
}

fn resampled(robot: &dyn RobotModel, traj: &Trajectory, dt: f64) -> Result<ResampledJson, PlanError> {
    let ts = resample(traj, dt).map_err(|e| PlanError::InvalidPath(format!("resampling at {dt} s: {e}")))?;
    let mut tau = Vec::with_capacity(ts.len());
    for k in 0..ts.len() {
        tau.push(robot.inverse_dynamics(ts.q().row(k), ts.qd().row(k), ts.qdd().row(k))?.iter().copied().collect());
    }
    Ok(ResampledJson { dt, t: (0..ts.len()).map(|k| ts.time(k)).collect(), q: rows(ts.q()), qd: rows(ts.qd()), qdd: rows(ts.qdd()), tau })
}

/// Solves `path` with `optimizer` (named `optimizer_id` in the reports) for
/// one κ pair, or every pair of the ladders.
pub fn topp_reports(
    robot: &dyn RobotModel,
    optimizer: &dyn Optimizer,
    optimizer_id: &str,
    path: &JointPath,
    limits: &Limits,
    req: &ToppRequest,
) -> Result<Vec<ToppReport>, PlanError> {
    let pairs: Vec<(f64, f64)> = if req.ladder {
        KAPPA_TAU_LADDER.iter().flat_map(|&kt| KAPPA_V_LADDER.iter().map(move |&kv| (kt, kv))).collect()
    } else {
        vec![(req.params.kappa_tau, req.params.kappa_v)]
    };
    let t0 = Instant::now();
    let mut context = optimizer.prepare(robot, path, limits)?;
    let mut out = Vec::with_capacity(pairs.len());
    let mut start = t0;
    for (kappa_tau, kappa_v) in pairs {
        let params = OptimizerParams { kappa_tau, kappa_v, ..req.params };
        let traj = context.solve(&params)?;
        let solve_us = start.elapsed().as_secs_f64() * 1e6;
        let resampled = req.dt.map(|dt| resampled(robot, &traj, dt)).transpose()?;
        let repeat = (req.repeat > 0).then(|| repeat_times(robot, optimizer, path, limits, &params, req.repeat, traj.duration)).transpose()?;
        out.push(ToppReport {
            optimizer: optimizer_id.to_owned(),
            kappa_tau,
            kappa_v,
            duration: traj.duration,
            lower_bound: traj.lower_bound,
            t_star: traj.t_star,
            gap_to_t_star: traj.gap_to_t_star(),
            energy: traj.energy,
            iterations: traj.iterations,
            solve_us,
            qd_mid: rows(&midpoint_velocities(path, &traj.b)),
            tau: rows(&traj.tau),
            qd: rows(&traj.qd),
            b: traj.b,
            resampled,
            repeat,
        });
        start = Instant::now();
    }
    Ok(out)
}
