//! The κ ladder (§4.4.4.1): every (κ_τ, κ_v) pair in one call, warm-started,
//! and "the smallest κ whose duration is at least T_required".

use std::time::Instant;

use rpar_sdk::{JointPath, Limits, OptimizerParams, PlanError, RobotModel, Trajectory};

use crate::coefficients;
use crate::newton::Workspace;
use crate::output;
use crate::solve::{self, Prepared};

/// One rung of the ladder.
#[derive(Clone, Debug, PartialEq)]
pub struct LadderEntry {
    /// κ_τ.
    pub kappa_tau: f64,
    /// κ_v.
    pub kappa_v: f64,
    /// The trajectory (with its certified lower bound).
    pub trajectory: Trajectory,
    /// Wall time of this rung's solve (µs); the first rung also carries the
    /// coefficient evaluation and the feasible start.
    pub solve_us: f64,
}

fn sorted_desc(v: &[f64]) -> Vec<f64> {
    let mut v = v.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

/// Solves every pair of `kappa_taus × kappa_vs`. Pairs are solved from the
/// largest κ down (each warm-started from the previous solution, snaking
/// through κ_τ so consecutive pairs are neighbours) and returned in the
/// order κ_τ-major, κ_v-minor, as given.
pub fn solve_ladder(
    robot: &dyn RobotModel,
    path: &JointPath,
    limits: &Limits,
    kappa_taus: &[f64],
    kappa_vs: &[f64],
    params: &OptimizerParams,
) -> Result<Vec<LadderEntry>, PlanError> {
    let t0 = Instant::now();
    for &k in kappa_taus.iter().chain(kappa_vs) {
        coefficients::validate_params(&OptimizerParams { kappa_tau: k, kappa_v: k, ..*params })?;
    }
    coefficients::validate_params(params)?;
    let prep = Prepared::new(robot, path, limits, params.b_start, params.b_end)?;
    let mut setup_us = t0.elapsed().as_secs_f64() * 1e6;
    let kts = sorted_desc(kappa_taus);
    let kvs = sorted_desc(kappa_vs);
    let mut b = prep.start.b.clone();
    let mut ws = Workspace::default();
    let mut work = crate::exact::ExactScratch::default();
    let mut warm = false;
    let mut solved: Vec<LadderEntry> = Vec::with_capacity(kts.len() * kvs.len());
    for (vi, &kv) in kvs.iter().enumerate() {
        let order: Vec<f64> = if vi % 2 == 0 { kts.clone() } else { kts.iter().rev().copied().collect() };
        for kt in order {
            let t = Instant::now();
            let sol = solve::solve_from(&prep, &mut b, kt, kv, params, warm, &mut ws)?;
            warm = true;
            let mut trajectory = output::build_trajectory(path, &prep.coef, &sol.b, sol.iterations, sol.certificate.map(|c| c.lower_bound));
            trajectory.t_star = solve::t_star_for(&prep, trajectory.duration, &sol.b, kt, kv, &mut ws, &mut work);
            solved.push(LadderEntry { kappa_tau: kt, kappa_v: kv, trajectory, solve_us: t.elapsed().as_secs_f64() * 1e6 + setup_us });
            setup_us = 0.0;
        }
    }
    let mut out = Vec::with_capacity(solved.len());
    for &kt in kappa_taus {
        for &kv in kappa_vs {
            if let Some(pos) = solved.iter().position(|e| e.kappa_tau == kt && e.kappa_v == kv) {
                out.push(solved.swap_remove(pos));
            }
        }
    }
    Ok(out)
}

/// The smallest κ_τ of `kappa_taus` (κ_v fixed) whose trajectory lasts at
/// least `t_required` (§4.4.4.1, end): solved from the largest κ_τ down,
/// stopping at the first one that is too fast. `Ok(None)` if even the largest
/// κ_τ gives a shorter trajectory.
pub fn smallest_kappa_for_duration(
    robot: &dyn RobotModel,
    path: &JointPath,
    limits: &Limits,
    kappa_taus: &[f64],
    kappa_v: f64,
    t_required: f64,
    params: &OptimizerParams,
) -> Result<Option<LadderEntry>, PlanError> {
    if !t_required.is_finite() {
        return Err(PlanError::InvalidParameter { name: "t_required", value: t_required, reason: "must be finite" });
    }
    coefficients::validate_params(&OptimizerParams { kappa_v, ..*params })?;
    let t0 = Instant::now();
    let prep = Prepared::new(robot, path, limits, params.b_start, params.b_end)?;
    let mut b = prep.start.b.clone();
    let mut ws = Workspace::default();
    let mut work = crate::exact::ExactScratch::default();
    let mut best = None;
    let mut warm = false;
    for kt in sorted_desc(kappa_taus) {
        coefficients::validate_params(&OptimizerParams { kappa_tau: kt, kappa_v, ..*params })?;
        let sol = solve::solve_from(&prep, &mut b, kt, kappa_v, params, warm, &mut ws)?;
        warm = true;
        let mut trajectory = output::build_trajectory(path, &prep.coef, &sol.b, sol.iterations, sol.certificate.map(|c| c.lower_bound));
        if trajectory.duration < t_required {
            break;
        }
        trajectory.t_star = solve::t_star_for(&prep, trajectory.duration, &sol.b, kt, kappa_v, &mut ws, &mut work);
        best = Some(LadderEntry { kappa_tau: kt, kappa_v, trajectory, solve_us: t0.elapsed().as_secs_f64() * 1e6 });
    }
    Ok(best)
}
