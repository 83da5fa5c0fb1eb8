//! T*: the time-optimal duration of the same discretised problem.
//!
//! The barrier solution for κ is deliberately slower than the optimum (the
//! barrier keeps it off the bounds, §4.4.4), and its certified bound
//! T − Σw − ε ([`crate::gap`]) is loose for the κ a user picks (Σw ≈ κ_τ + κ_v/2
//! is seconds at the thesis' κ). The optimum itself costs a few Newton
//! stages more: continue the central path from the solution with κ divided by
//! [`STAGE_FACTOR`] per stage, certifying each iterate, until the certified gap
//! is below [`RELATIVE_GAP`] of the duration. The problem does not depend on
//! κ, so one T* serves every solve of a prepared path
//! ([`crate::Prepared::exact_optimum`]).

use crate::barrier::{BarrierProblem, Weights};
use crate::gap;
use crate::newton::{self, NewtonSettings, Workspace};
use crate::primal_dual::{self, DualScratch};
use crate::tridiagonal;

/// Working memory of [`continue_to_optimum`], reused between calls.
#[derive(Clone, Debug, Default)]
pub struct ExactScratch {
    /// The continuation's iterate.
    b: Vec<f64>,
    /// The primal–dual method's buffers.
    dual: DualScratch,
}

impl ExactScratch {
    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        self.b.capacity() * size_of::<f64>() + self.dual.capacity_bytes()
    }
}

/// Stop when the certified gap is below this fraction of the duration: a
/// "x.xx % slower than T*" is then exact in its last digit. (Much below,
/// ≈ 1e-6, the barrier's Hessian at κ ≈ 1e-9 is too ill-conditioned for
/// Newton to converge, and the certificate's residual term grows.)
pub const RELATIVE_GAP: f64 = 1e-4;

/// κ is divided by this per continuation stage.
pub const STAGE_FACTOR: f64 = 1000.0;

/// Newton steps between two certificates, and chunks per stage.
const CHUNK: usize = 4;
const MAX_CHUNKS: usize = 15;

/// At most this many stages after the solution's own (κ shrinks by 1e24 at most).
const MAX_STAGES: usize = 8;

/// The optimum of the discretised problem, to within its certificate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactOptimum {
    /// T(b̂) at the last stage: a feasible duration within `RELATIVE_GAP` of
    /// the optimum (s).
    pub t_star: f64,
    /// Its certified lower bound: the optimum lies in `[lower_bound, t_star]`.
    pub lower_bound: f64,
    /// Newton steps over all stages.
    pub iterations: usize,
}

/// Whether a barrier solution at (κ_τ, κ_v) can start a certified run to
/// T*: no viscous friction (no certificate) and positive weights (the duals
/// λ = w/s).
fn certifiable(p: &BarrierProblem, kappa_tau: f64, kappa_v: f64) -> bool {
    !p.viscous && kappa_tau > 0.0 && kappa_v > 0.0
}

/// T* from the strictly feasible barrier solution `b` at (κ_τ, κ_v): the
/// primal–dual method ([`primal_dual::to_optimum`], a handful of steps),
/// else the barrier continuation ([`barrier_continuation`]). `upper` are the
/// feasible set's upper bounds on every b_i (for the certificate). `None`
/// when no certificate exists (viscous friction) or both stall before the
/// target.
pub fn continue_to_optimum(
    p: &BarrierProblem,
    b: &[f64],
    upper: &[f64],
    kappa_tau: f64,
    kappa_v: f64,
    ws: &mut Workspace,
    work: &mut ExactScratch,
) -> Option<ExactOptimum> {
    if !certifiable(p, kappa_tau, kappa_v) {
        return None;
    }
    let w = p.weights(kappa_tau, kappa_v);
    if let Some(d) = primal_dual::to_optimum(p, b, w, upper, RELATIVE_GAP, &mut work.dual) {
        return Some(ExactOptimum { t_star: d.duration, lower_bound: d.lower_bound, iterations: d.iterations });
    }
    barrier_continuation(p, b, upper, kappa_tau, kappa_v, ws, &mut work.b)
}

/// Continues the barrier's central path from the solution `b` at
/// (κ_τ, κ_v) toward κ → 0 in `work` (overwritten), certifying as it goes.
pub fn barrier_continuation(
    p: &BarrierProblem,
    b: &[f64],
    upper: &[f64],
    kappa_tau: f64,
    kappa_v: f64,
    ws: &mut Workspace,
    work: &mut Vec<f64>,
) -> Option<ExactOptimum> {
    if !certifiable(p, kappa_tau, kappa_v) {
        return None;
    }
    work.clear();
    work.extend_from_slice(b);
    // The barrier weights at the end: half the target gap (the other half
    // is for the residual term ε of an iterate that is not exactly optimal).
    let weights_now = p.barrier_weight_sum(p.weights(kappa_tau, kappa_v));
    let target = 0.5 * RELATIVE_GAP * p.duration(b);
    let last = (target / weights_now).min(1.0);
    // Intermediate stages to 1e-7; the last one toward 1e-11 (the residual
    // term ε is ‖r‖ times the b ranges, up to 1e3: a tight gradient keeps it
    // below the barrier weights). Newton runs in chunks of CHUNK steps with a
    // certificate after each, so no step is taken once the target is met.
    let mut iterations = 0;
    let mut scale = 1.0;
    let mut predictor = Predictor::default();
    // Stage 0 re-certifies the solution itself (no Newton step when it has
    // converged): a κ already below the target costs nothing more.
    for _ in 0..=MAX_STAGES {
        let w = p.weights(kappa_tau * scale, kappa_v * scale);
        let final_stage = scale <= last;
        let settings = NewtonSettings { tolerance: if final_stage { 1e-11 } else { 1e-7 }, max_iterations: CHUNK, ..NewtonSettings::default() };
        let mut previous = f64::INFINITY;
        for _ in 0..MAX_CHUNKS {
            let report = newton::minimize(p, w, work, &settings, ws)?;
            iterations += report.iterations;
            let cert = gap::certify(p, w, work, ws.gradient(), upper)?;
            if cert.gap() <= RELATIVE_GAP * cert.duration {
                return Some(ExactOptimum { t_star: cert.duration, lower_bound: cert.lower_bound, iterations });
            }
            // Done with this stage when converged, or when the gradient is
            // small and a chunk no longer halves it (its round-off floor,
            // often ≈ 1e-9; early damped steps may raise it).
            if report.converged || (report.grad_norm < 1e-6 && report.grad_norm > 0.5 * previous) {
                break;
            }
            previous = report.grad_norm;
        }
        if final_stage {
            return None;
        }
        let next = (scale / STAGE_FACTOR).max(last);
        predictor.step(p, ws, 1.0 - next / scale, work);
        scale = next;
    }
    None
}

/// The predictor along the central path b(μ) (μ: the barrier scale). At a
/// minimiser, ∇f0 + μ∇Φ = 0; differentiating, H b' + ∇Φ = 0, so
/// `b' = H⁻¹∇f0/μ` and the linear prediction for μ → μ(1 − ρ) is
/// `Δb = −ρ H⁻¹∇f0`, cut to stay strictly feasible. Newton then corrects
/// from much closer to the new minimiser than from the old one.
#[derive(Default)]
struct Predictor {
    grad0: Vec<f64>,
    diag0: Vec<f64>,
    off0: Vec<f64>,
    inv: Vec<f64>,
    dir: Vec<f64>,
    scratch: Vec<f64>,
}

impl Predictor {
    /// Moves `b` (a minimiser, whose Hessian the Newton workspace `ws` holds
    /// from its last evaluation) by the prediction for the scale reduced by
    /// the fraction `rho`; leaves it unchanged if anything is not as expected
    /// (Newton then starts from the old minimiser).
    fn step(&mut self, p: &BarrierProblem, ws: &Workspace, rho: f64, b: &mut [f64]) {
        let m = p.n_free();
        for v in [&mut self.grad0, &mut self.diag0, &mut self.dir, &mut self.scratch] {
            v.resize(m, 0.0);
        }
        self.off0.resize(m.saturating_sub(1), 0.0);
        self.inv.resize(3 * p.n * p.ndof, 0.0);
        let zero = Weights { tau: 0.0, vel: 0.0 };
        let (diag, off) = ws.hessian();
        if diag.len() != m
            || p.evaluate_fused(b, zero, &mut self.grad0, &mut self.diag0, &mut self.off0, &mut self.inv).is_none()
            || !tridiagonal::solve_spd(diag, off, &self.grad0, &mut self.dir, &mut self.scratch)
        {
            return;
        }
        for d in &mut self.dir {
            *d *= -rho;
        }
        let step = p.max_step(b, &self.dir, 1.0);
        if !(step > 0.0 && step.is_finite()) {
            return;
        }
        for (k, d) in self.dir.iter().enumerate() {
            b[k + 1] += step * d;
        }
    }
}
