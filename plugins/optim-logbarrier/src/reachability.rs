//! `optimizer/reachability`: time-optimal path parameterisation by
//! reachability analysis (TOPP-RA, Pham & Pham 2018).
//!
//! **Formulation (grid points, not midpoints).** The state is x_i = ṡ²(s_i),
//! the control u_i = s̈ on segment i, `x_{i+1} = x_i + 2Δs·u_i`. Torque
//! `τ = m(s_i) u_i + c(s_i) x_i + g(s_i)` is bounded at the grid points
//! s_0 … s_{N−1} and the velocity `q'(s_i)² x_i ≤ q̇max²` at s_0 … s_N. Every
//! constraint of stage i involves (u_i, x_i) only. The backward pass gives
//! the controllable sets K_i, the greedy forward pass the largest
//! x_{i+1} ∈ K_{i+1} at every step (Pham & Pham 2018), and the forward
//! reachable sets the exact range of every x_i over the feasible set.
//!
//! **Optimality.** The greedy profile is optimal when it reaches the top of
//! every range (it is then the componentwise maximum of the feasible set,
//! and the duration decreases in every x_i). That holds when every stage's
//! upper boundary in x_{i+1} is non-decreasing in x_i, but not where a torque
//! row has positive coefficients on both (near q' = 0: the ends of a
//! rest-to-rest joint-space path, a joint reversing): there the largest x_i
//! forces a stop at s_{i+1}. So the provider reports the certified bound
//! T* ≥ T(max of every range) as `lower_bound`: equal to the duration when
//! the greedy profile is optimal, a few 0.01 % below it otherwise. (When no
//! row has positive coefficients on both, the pass is optimal by
//! construction and the ranges are not computed.)
//!
//! **Do not mix it with the midpoint formulation** of the barrier method
//! (`optimizer/log-barrier`, eq. 4.15–4.24): there the velocity bound of
//! segment i reads `q'(s_{i+½})² (x_i + x_{i+1})/2 ≤ q̇max²`, so a larger x_i
//! *shrinks* the reachable x_{i+1}; the greedy pass is then no longer optimal
//! (it zig-zags between the two bounds) and durations of the two
//! formulations differ by O(1/N). Compare each with an exact solver of its
//! own formulation.
//!
//! The two-variable LPs are solved exactly by [`crate::lp2`]. Viscous
//! friction v√x is bounded conservatively by |v|(x + 1)/2 (the result is then
//! feasible but not exactly optimal). Torques in the returned trajectory are
//! at the grid points s_0 … s_{N−1} (`tau[i]` at s_i with u_i), not midpoints.

use rpar_sdk::error::Constraint;
use rpar_sdk::{JointPath, Limits, Optimizer, OptimizerParams, PlanError, RobotModel, Trajectory};

use crate::chain::{self, ChainFailure};
use crate::coefficients::{self, PathCoefficients, Sampling};
use crate::lp2::HalfPlane;
use crate::output;

/// Joint j's two torque half-planes at stage i, in (x_i, x_{i+1}).
pub fn grid_torque_planes(coef: &PathCoefficients, i: usize, j: usize) -> [HalfPlane; 2] {
    let inv = coef.n_segments as f64 / 2.0; // 1/(2Δs)
    let k = i * coef.ndof + j;
    let (m, c, g, va) = (coef.m[k], coef.c[k], coef.g[k], coef.v[k].abs());
    // τ = m (y − x)/(2Δs) + c x + g (+ v√x ≤ |v|(x + 1)/2)
    let (a, b) = (c - m * inv, m * inv);
    [
        HalfPlane::new(a + 0.5 * va, b, coef.tau_max[j] - g - 0.5 * va),
        HalfPlane::new(-(a - 0.5 * va), -b, g - coef.tau_min[j] - 0.5 * va),
    ]
}

/// Stage i's polygon in (x_i, x_{i+1}) for the grid-point formulation.
pub fn grid_stage_planes(coef: &PathCoefficients, i: usize, out: &mut Vec<HalfPlane>) {
    let n = coef.n_segments;
    let nd = coef.ndof;
    for j in 0..nd {
        out.extend(grid_torque_planes(coef, i, j));
        let vm2 = coef.vel_max[j] * coef.vel_max[j];
        let d = coef.dq[i * nd + j];
        if d != 0.0 {
            out.push(HalfPlane::new(d * d, 0.0, vm2));
        }
        if i + 1 == n {
            let d = coef.dq[(i + 1) * nd + j];
            if d != 0.0 {
                out.push(HalfPlane::new(0.0, d * d, vm2));
            }
        }
    }
}

fn diagnose(coef: &PathCoefficients, f: ChainFailure, b_start: f64) -> PlanError {
    if let Some((j, k, e)) = coef.worst_gravity_excess() {
        return coef.gravity_error(j, k.min(coef.n_segments - 1), e);
    }
    let nd = coef.ndof;
    if f == ChainFailure::Start {
        for j in 0..nd {
            let e = coef.dq[j].abs() * b_start.sqrt() - coef.vel_max[j];
            if e > 0.0 {
                return PlanError::Infeasible { first_segment: 0, last_segment: 0, joint: j, constraint: Constraint::Velocity, excess: e };
            }
        }
    }
    let i = match f {
        ChainFailure::Stage(i) => i,
        ChainFailure::Start => 0,
    };
    // The torque bound most violated over the box the velocity bounds allow.
    let cap = (0..nd)
        .filter_map(|j| {
            let d = coef.dq[i * nd + j];
            (d != 0.0).then(|| coef.vel_max[j] * coef.vel_max[j] / (d * d))
        })
        .fold(1e6f64, f64::min);
    let xs = if i == 0 { [b_start, b_start] } else { [0.0, cap] };
    let ys = [0.0, cap];
    let mut worst = (0usize, f64::NEG_INFINITY);
    for j in 0..nd {
        for pl in grid_torque_planes(coef, i, j) {
            let min = xs.iter().flat_map(|x| ys.iter().map(move |y| pl.value(*x, *y))).fold(f64::INFINITY, f64::min);
            if min > worst.1 {
                worst = (j, min);
            }
        }
    }
    PlanError::Infeasible { first_segment: i, last_segment: i, joint: worst.0, constraint: Constraint::Torque, excess: worst.1.max(0.0) }
}

/// The grid-point problem solved by TOPP-RA, with what is known about its optimum.
#[derive(Clone, Debug)]
pub struct GridSolution {
    /// b_0 … b_N of the greedy pass.
    pub b: Vec<f64>,
    /// The largest value of every b_i over the feasible set (the upper ends
    /// of the forward reachable sets intersected with the controllable ones;
    /// `b` itself when every stage is max-closed, see [`solve_grid`]).
    pub upper: Vec<f64>,
    /// The coefficients at the grid points.
    pub coef: PathCoefficients,
}

impl GridSolution {
    /// The duration of [`Self::b`].
    pub fn duration(&self) -> f64 {
        duration(&self.b)
    }

    /// A certified lower bound on the grid-point optimum T*: the duration is
    /// decreasing in every b_i and no feasible b_i exceeds `upper[i]`, so
    /// T* ≥ T(upper). Equal to the duration when the greedy profile reaches every
    /// upper end (then it is the optimum).
    pub fn lower_bound(&self) -> f64 {
        duration(&self.upper).min(self.duration())
    }

    /// Whether the greedy profile is the componentwise maximum of the
    /// feasible set, hence time-optimal (relative tolerance 1e-9).
    pub fn is_optimal(&self) -> bool {
        self.b.iter().zip(&self.upper).all(|(b, hi)| *b >= hi - 1e-9 * (1.0 + hi.abs()))
    }
}

fn duration(b: &[f64]) -> f64 {
    rpar_sdk::Trajectory::time_stamps(b).last().copied().unwrap_or(0.0)
}

/// Solves the grid-point problem by TOPP-RA: backward controllable sets,
/// greedy forward pass, and the forward reachable sets for the bound.
///
/// The greedy pass is optimal when every stage polygon's upper boundary in
/// x_{i+1} is non-decreasing in x_i. Near a point where the path stands
/// still in joint space (q' = 0, e.g. both ends of a rest-to-rest
/// joint-space path) a torque row can have positive coefficients on both
/// x_i and x_{i+1}: taking the largest x_i then forces a full stop at
/// s_{i+1}. The profile is still feasible (an interior b_i = 0 is a stop,
/// not a failure); it is then slower than the optimum by at most
/// T(b) − [`GridSolution::lower_bound`] (0.09 % on a UR5 rest-to-rest line,
/// README).
pub fn solve_grid(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, b_start: f64, b_end: f64) -> Result<GridSolution, PlanError> {
    let coef = PathCoefficients::evaluate(robot, path, limits, Sampling::GridPoints)?;
    let n = coef.n_segments;
    let stage = |i: usize, out: &mut Vec<HalfPlane>| grid_stage_planes(&coef, i, out);
    let k = chain::backward(n, b_end, stage).map_err(|f| diagnose(&coef, f, b_start))?;
    let b = chain::greedy(&k, b_start, stage).map_err(|f| diagnose(&coef, f, b_start))?;
    if let Some(i) = (0..n).find(|&i| !b[i].is_finite()) {
        return Err(PlanError::InvalidPath(format!("the time-optimal problem is unbounded at grid point {i} (the path does not move there?)")));
    }
    // An interior b_i = 0 is a stop: feasible. Two in a row are a segment
    // that takes forever: no timing traverses it.
    if let Some(i) = (0..n).find(|&i| b[i] <= 0.0 && b[i + 1] <= 0.0) {
        return Err(diagnose(&coef, ChainFailure::Stage(i), b_start));
    }
    // Where every stage is max-closed the greedy profile is the greatest
    // feasible point: no forward pass is needed to know it is optimal.
    let upper = if stages_are_max_closed(&coef) {
        b.clone()
    } else {
        let ranges = chain::forward_reachable(&k, b_start, stage).map_err(|f| diagnose(&coef, f, b_start))?;
        ranges.iter().map(|r| r.hi).collect()
    };
    Ok(GridSolution { b, upper, coef })
}

/// Whether every stage polygon is closed under the componentwise maximum:
/// no half-plane `a x + b y ≤ h` has `a·b > 0`. Then the feasible set is a
/// lattice, its greatest element exists, and the greedy pass finds it (by
/// induction: from the greatest x_i the greatest x_{i+1} is reachable, and
/// the greedy pass takes nothing smaller). The controllable-set bounds are
/// axis-aligned and do not matter.
fn stages_are_max_closed(coef: &PathCoefficients) -> bool {
    let mut planes = Vec::with_capacity(4 * coef.ndof);
    (0..coef.n_segments).all(|i| {
        planes.clear();
        grid_stage_planes(coef, i, &mut planes);
        planes.iter().all(|p| p.a * p.b <= 0.0)
    })
}

/// The reachability provider.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReachabilityOptimizer;

impl Optimizer for ReachabilityOptimizer {
    /// Bang-bang parameterisation with its certified bound; κ in `params` is ignored.
    fn optimize(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        coefficients::validate_params(params)?;
        let sol = solve_grid(robot, path, limits, params.b_start, params.b_end)?;
        // With viscous friction the rows are conservative: no bound holds.
        let certified = !sol.coef.has_viscous();
        let mut traj = output::build_trajectory(path, &sol.coef, &sol.b, 0, certified.then(|| sol.lower_bound()));
        // T* is known exactly when the greedy profile is the componentwise maximum.
        traj.t_star = (certified && sol.is_optimal()).then_some(traj.duration);
        Ok(traj)
    }
}
