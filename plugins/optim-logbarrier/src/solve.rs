//! The log-barrier solve: coefficients → problem → strictly feasible start →
//! Newton (with a κ continuation on cold starts) → certified trajectory.

use std::cell::{OnceCell, RefCell};

use rpar_sdk::{JointPath, Limits, OptimizerParams, PathDynamics, PlanError, RobotModel, Trajectory};

use crate::barrier::BarrierProblem;
use crate::coefficients::{self, PathCoefficients, Sampling};
use crate::exact::{self, ExactOptimum, ExactScratch};
use crate::gap::{self, GapCertificate};
use crate::newton::{self, NewtonSettings, Workspace};
use crate::output;
use crate::start::{self, Start, StartScratch};

/// Everything about one path that does not depend on κ: evaluate once, solve
/// for many κ.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Midpoint coefficients.
    pub coef: PathCoefficients,
    /// The problem in solver form.
    pub problem: BarrierProblem,
    /// Feasibility data and the strictly feasible start.
    pub start: Start,
    /// T* of the problem, once a solve asked for it (κ-independent).
    exact: OnceCell<Option<ExactOptimum>>,
}

impl Prepared {
    /// Validates the inputs, evaluates the coefficients (eq. 4.15–4.18) at the
    /// midpoints and builds a strictly feasible start, or says why there is none.
    pub fn new(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, b_start: f64, b_end: f64) -> Result<Self, PlanError> {
        with_scratch(|s| {
            let mut prep = Self::empty();
            prep.prepare_into(robot, path, limits, b_start, b_end, &mut s.pd, &mut s.start_scratch)?;
            Ok(prep)
        })
    }

    fn empty() -> Self {
        Self { coef: PathCoefficients::empty(Sampling::Midpoints), problem: BarrierProblem::empty(), start: Start::empty(), exact: OnceCell::new() }
    }

    /// T* of this problem ([`exact::continue_to_optimum`] from the solution
    /// `b` at (κ_τ, κ_v)), computed on the first call and kept: every later
    /// solve of the prepared path gets the same value. `work` is scratch.
    pub fn exact_optimum(&self, b: &[f64], kappa_tau: f64, kappa_v: f64, ws: &mut Workspace, work: &mut ExactScratch) -> Option<ExactOptimum> {
        *self.exact.get_or_init(|| exact::continue_to_optimum(&self.problem, b, &self.start.upper, kappa_tau, kappa_v, ws, work))
    }

    /// [`Self::new`] into `self`, reusing its buffers. On error `self` is unspecified.
    #[allow(clippy::too_many_arguments)]
    fn prepare_into(
        &mut self,
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        b_start: f64,
        b_end: f64,
        pd: &mut PathDynamics,
        start_scratch: &mut StartScratch,
    ) -> Result<(), PlanError> {
        self.prepare_problem_into(robot, path, limits, b_start, b_end, pd)?;
        start::feasible_start_into(&self.problem, start_scratch, &mut self.start)
    }

    /// The coefficients and the problem of [`Self::prepare_into`], without
    /// the start (`self.start` is stale until one is set).
    fn prepare_problem_into(&mut self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, b_start: f64, b_end: f64, pd: &mut PathDynamics) -> Result<(), PlanError> {
        if path.n_segments() < 2 && b_start == 0.0 && b_end == 0.0 {
            return Err(PlanError::InvalidPath("rest-to-rest needs N ≥ 2 segments".into()));
        }
        self.exact = OnceCell::new();
        self.coef.evaluate_into(robot, path, limits, Sampling::Midpoints, pd)?;
        self.problem.rebuild(&self.coef, b_start, b_end);
        Ok(())
    }

    /// Takes `hint` as the start when it is strictly feasible for this
    /// problem with its end values (a warm start after a small edit usually
    /// is): no feasibility pass is needed then, only the bounds B.
    fn adopt_start(&mut self, hint: &[f64]) -> bool {
        let (p, n) = (&self.problem, self.problem.n);
        if hint.len() != n + 1 || hint[0] != p.b_start || hint[n] != p.b_end || !p.is_strictly_feasible(hint) {
            return false;
        }
        start::velocity_upper_bounds_into(p, &mut self.start.upper);
        // Unbounded b_i (the path stands still there): the feasibility pass
        // reports it, as for a cold solve.
        if self.start.upper[1..n].iter().any(|u| !u.is_finite()) {
            return false;
        }
        self.start.b.clear();
        self.start.b.extend_from_slice(hint);
        self.start.margin = 0.0;
        true
    }

    fn capacity_bytes(&self) -> usize {
        self.coef.capacity_bytes() + self.problem.capacity_bytes() + self.start.capacity_bytes()
    }
}

/// The per-call working memory of [`optimize`] (and of [`solve`],
/// [`Prepared::new`], [`start::feasible_start`]): coefficient tables, the
/// problem, the start's polygons and controllable sets, the Newton
/// workspace. One per thread, reused from call to call, so a call at a
/// size seen before allocates only its returned values: without it one
/// N = 200 call allocated and freed ≈ 170 KB of large buffers, which the
/// allocator gave back to the OS and the next call page-faulted in again.
#[derive(Debug)]
pub(crate) struct Scratch {
    prep: Prepared,
    pub(crate) pd: PathDynamics,
    pub(crate) start_scratch: StartScratch,
    newton: Workspace,
    b: Vec<f64>,
    /// The T* computation's buffers.
    exact_b: ExactScratch,
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            prep: Prepared::empty(),
            pd: PathDynamics::default(),
            start_scratch: StartScratch::default(),
            newton: Workspace::default(),
            b: Vec::new(),
            exact_b: ExactScratch::default(),
        }
    }
}

impl Scratch {
    fn capacity_bytes(&self) -> usize {
        self.prep.capacity_bytes() + self.start_scratch.capacity_bytes() + self.newton.capacity_bytes() + self.b.capacity() * size_of::<f64>() + self.exact_b.capacity_bytes()
    }
}

/// A thread's [`Scratch`] is dropped after a call that left it holding more
/// than this (N of several thousand): a large problem does not pin its memory.
const SCRATCH_KEEP_BYTES: usize = 8 << 20;

thread_local! {
    static SCRATCH: RefCell<Option<Box<Scratch>>> = const { RefCell::new(None) };
}

/// Runs `f` with this thread's scratch, or with a fresh one if it is in use
/// (a re-entrant call, e.g. from a robot model) or gone (thread exit).
pub(crate) fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut f = Some(f);
    let pooled = SCRATCH.try_with(|cell| {
        let Ok(mut slot) = cell.try_borrow_mut() else { return None };
        let s = slot.get_or_insert_with(Box::default);
        let r = f.take().map(|f| f(s));
        if s.capacity_bytes() > SCRATCH_KEEP_BYTES {
            *slot = None;
        }
        r
    });
    match (pooled, f) {
        (Ok(Some(r)), _) => r,
        (_, Some(f)) => f(&mut Scratch::default()),
        // `f` ran inside the pool and returned: the first arm matched.
        (_, None) => unreachable!("with_scratch: closure consumed without a result"),
    }
}

/// One barrier solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// b_0 … b_N.
    pub b: Vec<f64>,
    /// Newton iterations (all continuation stages).
    pub iterations: usize,
    /// ‖J(b)‖₂ at b.
    pub grad_norm: f64,
    /// The certified bound (None with viscous friction).
    pub certificate: Option<GapCertificate>,
}

/// Solves for (κ_τ, κ_v) from `b` (strictly feasible; overwritten with the
/// solution). `warm`: `b` is the solution of a nearby κ (one Newton stage);
/// otherwise, for κ below 0.01, κ is approached from the first 100^K·κ ≥ 0.01
/// by factors of 100 so the iterates follow the central path.
pub fn solve_from(prep: &Prepared, b: &mut [f64], kappa_tau: f64, kappa_v: f64, params: &OptimizerParams, warm: bool, ws: &mut Workspace) -> Result<Solution, PlanError> {
    let (iterations, grad_norm, certificate) = solve_in_place(prep, b, kappa_tau, kappa_v, params, warm, ws)?;
    Ok(Solution { b: b.to_vec(), iterations, grad_norm, certificate })
}

/// [`solve_from`] without copying b into a [`Solution`]: (iterations, ‖J‖, certificate).
fn solve_in_place(
    prep: &Prepared,
    b: &mut [f64],
    kappa_tau: f64,
    kappa_v: f64,
    params: &OptimizerParams,
    warm: bool,
    ws: &mut Workspace,
) -> Result<(usize, f64, Option<GapCertificate>), PlanError> {
    let p = &prep.problem;
    let mut iterations = 0usize;
    let final_settings = NewtonSettings { tolerance: params.tolerance, max_iterations: params.max_iterations as usize, ..Default::default() };
    if !warm {
        // Measured on the Scorbot paths: a direct solve is fastest down to
        // κ ≈ 0.01; below, stages of ×100 from the first κ ≥ 0.01.
        let kmin = kappa_tau.min(kappa_v);
        let stages = if kmin >= 0.01 { 0 } else { ((0.01 / kmin).ln() / 100f64.ln()).ceil().clamp(0.0, 6.0) as i32 };
        for e in (1..=stages).rev() {
            let f = 100f64.powi(e);
            let w = p.weights(kappa_tau * f, kappa_v * f);
            let s = NewtonSettings { tolerance: 1e-5, max_iterations: 50, ..final_settings };
            let r = newton::minimize(p, w, b, &s, ws).ok_or(PlanError::NotConverged { iterations, residual: f64::NAN })?;
            iterations += r.iterations;
        }
    }
    let w = p.weights(kappa_tau, kappa_v);
    let r = newton::minimize(p, w, b, &final_settings, ws).ok_or(PlanError::NotConverged { iterations, residual: f64::NAN })?;
    iterations += r.iterations;
    if !r.converged {
        return Err(PlanError::NotConverged { iterations, residual: r.grad_norm });
    }
    let certificate = gap::certify(p, w, b, ws.gradient(), &prep.start.upper);
    Ok((iterations, r.grad_norm, certificate))
}

/// Solves one κ pair from the prepared start and returns the trajectory.
pub fn solve(prep: &Prepared, path: &JointPath, params: &OptimizerParams) -> Result<(Trajectory, Solution), PlanError> {
    coefficients::validate_params(params)?;
    with_scratch(|s| {
        let (traj, iterations, grad_norm, certificate) = solve_from_start(prep, path, params, &mut s.newton, &mut s.b, &mut s.exact_b, Begin::Cold, None)?;
        Ok((traj, Solution { b: s.b.clone(), iterations, grad_norm, certificate }))
    })
}

/// Where a solve starts.
#[derive(Clone, Copy, Debug)]
enum Begin<'a> {
    /// `prep.start`, far from the optimum: κ continuation stages first.
    Cold,
    /// `prep.start` is a warm hint taken as it is: one Newton stage at the final κ.
    Adopted,
    /// The blend of `prep.start` toward this hint ([`warm_start`]), one stage.
    Blend(&'a [f64]),
}

/// Solves in the buffers `ws`, `b` (b holds the solution after; `work` is
/// the T* computation's scratch) from `begin`, and builds the trajectory with
/// its T*. A warm solve that fails is repeated cold, so a hint never turns a
/// solvable path into an error. (The converse: a strictly feasible hint
/// proves an interior that the cold start's search may miss on a very thin
/// feasible set.)
#[allow(clippy::too_many_arguments)] // the prepared path, the request (params, start, the caller's work) and three scratch buffers
fn solve_from_start(
    prep: &Prepared,
    path: &JointPath,
    params: &OptimizerParams,
    ws: &mut Workspace,
    b: &mut Vec<f64>,
    work: &mut ExactScratch,
    begin: Begin<'_>,
    alongside: Option<Alongside<'_>>,
) -> Result<(Trajectory, usize, f64, Option<GapCertificate>), PlanError> {
    let mut solved = None;
    if let Begin::Blend(previous) = begin
        && warm_start(&prep.problem, &prep.start.b, previous, b)
    {
        solved = solve_in_place(prep, b, params.kappa_tau, params.kappa_v, params, true, ws).ok();
    }
    let (iterations, grad_norm, certificate) = match solved {
        Some(s) => s,
        None => {
            b.clear();
            b.extend_from_slice(&prep.start.b);
            solve_in_place(prep, b, params.kappa_tau, params.kappa_v, params, matches!(begin, Begin::Adopted), ws)?
        }
    };
    let mut traj = output::build_trajectory(path, &prep.coef, b, iterations, certificate.map(|c| c.lower_bound));
    let duration = traj.duration;
    let mut t_star = || t_star_for(prep, duration, b, params.kappa_tau, params.kappa_v, ws, work);
    traj.t_star = match alongside {
        // T* needs only b; the caller's work on the trajectory (a
        // simulation) runs next to it.
        Some(work_on) => rpar_sdk::fork::join(t_star, || work_on(&traj)).0,
        None => t_star(),
    };
    Ok((traj, iterations, grad_norm, certificate))
}

/// The warm start from a previous solution `previous` (of a nearby path on
/// the same grid, e.g. before one control-point edit) into `b`: the point
/// `start + θ (previous − start)` with the largest θ ≤ 1 the barrier allows
/// (0.99 of the way to the first bound it meets), so it is strictly feasible
/// for the new problem even where the edit made `previous` infeasible.
/// `false` (and `b` unspecified) when `previous` does not fit: another grid,
/// other end velocities, a non-finite value, or no progress possible.
pub(crate) fn warm_start(p: &BarrierProblem, start: &[f64], previous: &[f64], b: &mut Vec<f64>) -> bool {
    let n = p.n;
    if previous.len() != n + 1 || start.len() != n + 1 || previous[0] != start[0] || previous[n] != start[n] || previous.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let dir: Vec<f64> = (1..n).map(|k| previous[k] - start[k]).collect();
    let theta = p.max_step(start, &dir, 1.0);
    if !(theta > 0.0 && theta.is_finite()) {
        return false;
    }
    b.clear();
    b.extend_from_slice(start);
    for (k, d) in dir.iter().enumerate() {
        b[k + 1] += theta * d;
    }
    true
}

/// T* for a trajectory of `prep` at (κ_τ, κ_v) whose solution is `b`: the
/// cached optimum, capped at the trajectory's own `duration` (both are
/// feasible; the cap only removes round-off at tiny κ).
pub(crate) fn t_star_for(prep: &Prepared, duration: f64, b: &[f64], kappa_tau: f64, kappa_v: f64, ws: &mut Workspace, work: &mut ExactScratch) -> Option<f64> {
    prep.exact_optimum(b, kappa_tau, kappa_v, ws, work).map(|e| e.t_star.min(duration))
}

/// The caller's work on a solved trajectory, run while T* is computed
/// ([`Optimizer::optimize_alongside`](rpar_sdk::Optimizer::optimize_alongside)).
pub type Alongside<'a> = &'a (dyn Fn(&Trajectory) + Sync);

/// [`optimize`] warm-started from `previous` (the `b` of an earlier
/// trajectory on the same grid, see [`warm_start`]): the same optimum to the
/// Newton tolerance, in fewer steps after a small edit.
pub fn optimize_warm(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams, previous: &[f64]) -> Result<Trajectory, PlanError> {
    optimize_from(robot, path, limits, params, Some(previous), None)
}

/// [`optimize`] (warm from `previous` when given, as [`optimize_warm`])
/// running `alongside` on the trajectory on another thread while T* is
/// computed: once on success, never on failure.
pub fn optimize_alongside(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams, previous: Option<&[f64]>, alongside: Alongside<'_>) -> Result<Trajectory, PlanError> {
    optimize_from(robot, path, limits, params, previous, Some(alongside))
}

/// The whole pipeline for one κ pair: validate, evaluate, start, solve. The
/// working memory comes from a reusable per-thread scratch (no large
/// allocation besides the returned trajectory once a size has been seen).
pub fn optimize(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
    optimize_from(robot, path, limits, params, None, None)
}

/// [`optimize`], warm-started from `previous` when given, with the caller's
/// work `alongside` T*.
fn optimize_from(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams, previous: Option<&[f64]>, alongside: Option<Alongside<'_>>) -> Result<Trajectory, PlanError> {
    coefficients::validate_params(params)?;
    with_scratch(|s| {
        let Scratch { prep, pd, start_scratch, newton, b, exact_b } = s;
        prep.prepare_problem_into(robot, path, limits, params.b_start, params.b_end, pd)?;
        // A strictly feasible hint is the start itself; otherwise the
        // feasible start, then the blend. If Newton fails from an adopted
        // hint, cold: the blend would start from the same point.
        let mut begin = previous.map_or(Begin::Cold, Begin::Blend);
        if let Some(hint) = previous
            && prep.adopt_start(hint)
        {
            if let Ok(r) = solve_from_start(prep, path, params, newton, b, exact_b, Begin::Adopted, alongside) {
                return Ok(r.0);
            }
            begin = Begin::Cold;
        }
        start::feasible_start_into(&prep.problem, start_scratch, &mut prep.start)?;
        solve_from_start(prep, path, params, newton, b, exact_b, begin, alongside).map(|(t, ..)| t)
    })
}
