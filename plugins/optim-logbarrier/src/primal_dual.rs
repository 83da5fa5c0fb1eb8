//! T* by a primal–dual interior-point method (Mehrotra's predictor–corrector)
//! started from a barrier solution.
//!
//! The problem is `min f0(b)` s.t. `s_k = c_k − a_kᵀ b ≥ 0` (the torque rows
//! `τ̄ − τ`, `τ − τ̲` and the velocity rows `q̇max² − kv (b_i + b_{i+1})` of
//! every (segment, joint), [`crate::gap`]). Its perturbed KKT conditions are
//! `∇f0 + Σ λ_k a_k = 0`, `λ_k s_k = μ`; Newton on them with the slacks and
//! duals eliminated is
//!
//! ```text
//! (∇²f0 + Σ (λ_k/s_k) a_k a_kᵀ) Δb = −∇f0 − Σ a_k t_k/s_k,
//! Δs_k = −a_kᵀ Δb,   Δλ_k = t_k/s_k − λ_k − (λ_k/s_k) Δs_k,
//! ```
//!
//! with the complementarity target `t_k`: 0 for the predictor (affine
//! step), `σμ − Δs_k^aff Δλ_k^aff` for the corrector, `σ = (μ_aff/μ)³`
//! (Mehrotra 1992; Nocedal & Wright, *Numerical Optimization*, §14.2). Each
//! a_k couples b_i and b_{i+1}, so the matrix is tridiagonal like the
//! barrier's Hessian (B.7) and is solved the same way.
//!
//! The barrier solution at κ is a point of the central path with the duals
//! `λ_k = w_k/s_k`, so the method starts well centred. Where the barrier
//! continuation ([`crate::exact`]) needs a Newton run per stage, the
//! corrector moves μ down by orders of magnitude per step. Every iterate is
//! primal strictly feasible with `λ > 0`, so it carries the certificate of
//! [`crate::gap`] with these duals: `T* ≥ T(b) − Σ λ_k s_k − ε`, ε from the
//! residual `∇f0 + Σ λ_k a_k` and the box `0 ≤ b ≤ B`. The steps are full
//! (to 0.995 of the boundary): the certificate is loose at the first
//! iterates, whose residual times the box is large, and demanding that it
//! shrink at every step would halve them to the continuation's pace (22
//! steps instead of 9 on the test arm). The run ends at the first iterate
//! whose certified gap is below the target, so the figure it returns is
//! certified whatever the steps did.

#![allow(clippy::needless_range_loop)] // segment index i ties b, the rows and the free variables together

use crate::barrier::{BarrierProblem, Weights};
use crate::tridiagonal;

/// Predictor–corrector steps at most.
pub const MAX_ITERATIONS: usize = 40;

/// Halvings of a step that round-off left infeasible.
const MAX_HALVINGS: usize = 10;

/// Fraction of the distance to the boundary a step may go.
const TO_BOUNDARY: f64 = 0.995;

/// Row kinds per (segment, joint), in this order in the row arrays.
const UPPER: usize = 0;
const LOWER: usize = 1;
const VELOCITY: usize = 2;

/// Working memory, reused between calls.
#[derive(Clone, Debug, Default)]
pub struct DualScratch {
    b: Vec<f64>,
    lam: Vec<f64>,
    slack: Vec<f64>,
    grad0: Vec<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    t_b: Vec<f64>,
    t_lam: Vec<f64>,
    t_slack: Vec<f64>,
    t_grad0: Vec<f64>,
    t_diag: Vec<f64>,
    t_off: Vec<f64>,
    resid: Vec<f64>,
    rhs: Vec<f64>,
    dir_aff: Vec<f64>,
    dir: Vec<f64>,
    solve_scratch: Vec<f64>,
}

impl DualScratch {
    fn resize(&mut self, n: usize, rows: usize) {
        let m = n.saturating_sub(1);
        for v in [&mut self.b, &mut self.t_b] {
            v.resize(n + 1, 0.0);
        }
        for v in [&mut self.lam, &mut self.slack, &mut self.t_lam, &mut self.t_slack] {
            v.resize(rows, 0.0);
        }
        for v in [&mut self.grad0, &mut self.diag, &mut self.t_grad0, &mut self.t_diag, &mut self.resid, &mut self.rhs, &mut self.dir_aff, &mut self.dir, &mut self.solve_scratch] {
            v.resize(m, 0.0);
        }
        for v in [&mut self.off, &mut self.t_off] {
            v.resize(m.saturating_sub(1), 0.0);
        }
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        [
            &self.b, &self.lam, &self.slack, &self.grad0, &self.diag, &self.off, &self.t_b, &self.t_lam, &self.t_slack, &self.t_grad0, &self.t_diag,
            &self.t_off, &self.resid, &self.rhs, &self.dir_aff, &self.dir, &self.solve_scratch,
        ]
        .iter()
        .map(|v| v.capacity())
        .sum::<usize>()
            * size_of::<f64>()
    }
}

/// The optimum reached: (T(b), certified lower bound, steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualOptimum {
    /// T(b) at the last iterate (feasible).
    pub duration: f64,
    /// Its certified lower bound on T*.
    pub lower_bound: f64,
    /// Predictor–corrector steps taken.
    pub iterations: usize,
}

/// The row's gradient a_k over (b_i, b_{i+1}): s_k = c_k − a_kᵀ (b_i, b_{i+1}).
#[inline]
fn row_gradient(p: &BarrierProblem, k: usize, kind: usize) -> (f64, f64) {
    match kind {
        UPPER => (p.alpha[k], p.beta[k]),
        LOWER => (-p.alpha[k], -p.beta[k]),
        _ => (p.kv[k], p.kv[k]),
    }
}

/// Whether row `kind` of (segment, joint) `k` constrains b at all.
#[inline]
fn row_active(p: &BarrierProblem, k: usize, kind: usize) -> bool {
    if kind == VELOCITY { p.kv[k] != 0.0 } else { p.alpha[k] != 0.0 || p.beta[k] != 0.0 }
}

/// Slacks of every row at `b` (1 for a velocity row that does not exist);
/// false if `b` is not strictly feasible.
fn slacks(p: &BarrierProblem, b: &[f64], slack: &mut [f64]) -> bool {
    let n = p.n;
    if b[1..n].iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return false;
    }
    let nd = p.ndof;
    let mut ok = true;
    for i in 0..n {
        let (x, y) = (b[i], b[i + 1]);
        for j in 0..nd {
            let k = i * nd + j;
            let tau = p.alpha[k] * x + p.beta[k] * y + p.g[k];
            let r = &mut slack[3 * k..3 * k + 3];
            r[UPPER] = p.tau_max[j] - tau;
            r[LOWER] = tau - p.tau_min[j];
            r[VELOCITY] = if p.kv[k] != 0.0 { p.vmax2[j] - p.kv[k] * (x + y) } else { 1.0 };
            ok &= r.iter().all(|s| *s > 0.0);
        }
    }
    ok
}

/// T(b) with its gradient and Hessian over the free variables.
fn time_derivatives(p: &BarrierProblem, b: &[f64], grad: &mut [f64], diag: &mut [f64], off: &mut [f64]) -> f64 {
    let n = p.n;
    let ds = p.ds;
    grad.fill(0.0);
    diag.fill(0.0);
    off.fill(0.0);
    let mut t = 0.0;
    for i in 0..n {
        let (x, y) = (b[i], b[i + 1]);
        let (rx, ry) = (x.max(0.0).sqrt(), y.max(0.0).sqrt());
        let s = rx + ry;
        t += 2.0 * ds / s;
        let (is2, is3) = (ds / (s * s), ds / (s * s * s));
        let (fx, fy) = (i >= 1, i + 1 < n);
        if fx {
            grad[i - 1] -= is2 / rx;
            diag[i - 1] += is3 / x + 0.5 * is2 / (x * rx);
        }
        if fy {
            grad[i] -= is2 / ry;
            diag[i] += is3 / y + 0.5 * is2 / (y * ry);
        }
        if fx && fy {
            off[i - 1] += is3 / (rx * ry);
        }
    }
    t
}

/// Adds the rows to `(diag, off)` (Σ (λ/s) a aᵀ) and writes the residual
/// ∇f0 + Σ λ a into `resid`.
fn assemble(p: &BarrierProblem, lam: &[f64], slack: &[f64], grad0: &[f64], resid: &mut [f64], diag: &mut [f64], off: &mut [f64]) {
    let n = p.n;
    let nd = p.ndof;
    resid.copy_from_slice(grad0);
    for i in 0..n {
        let (fx, fy) = (i >= 1, i + 1 < n);
        let (mut gx, mut gy, mut hxx, mut hxy, mut hyy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for j in 0..nd {
            let k = i * nd + j;
            for kind in [UPPER, LOWER, VELOCITY] {
                let l = lam[3 * k + kind];
                if l == 0.0 {
                    continue;
                }
                let (ax, ay) = row_gradient(p, k, kind);
                let h = l / slack[3 * k + kind];
                gx += l * ax;
                gy += l * ay;
                hxx += h * ax * ax;
                hxy += h * ax * ay;
                hyy += h * ay * ay;
            }
        }
        if fx {
            resid[i - 1] += gx;
            diag[i - 1] += hxx;
        }
        if fy {
            resid[i] += gy;
            diag[i] += hyy;
        }
        if fx && fy {
            off[i - 1] += hxy;
        }
    }
}

/// The certified gap Σ λ s + ε + round-off at an iterate with duration
/// `t` and residual `resid` (∞ if the box bounds give no certificate).
fn certified_gap(p: &BarrierProblem, b: &[f64], lam: &[f64], slack: &[f64], resid: &[f64], upper: &[f64], t: f64) -> f64 {
    let complementarity: f64 = lam.iter().zip(slack).map(|(l, s)| l * s).sum();
    let mut eps = 0.0;
    for (k, r) in resid.iter().enumerate() {
        let (bi, ub) = (b[k + 1], upper[k + 1]);
        eps += if *r >= 0.0 { r * bi } else { -r * (ub - bi).max(0.0) };
    }
    let gap = complementarity + eps + 4.0 * p.n as f64 * f64::EPSILON * t;
    if gap.is_finite() { gap } else { f64::INFINITY }
}

/// The free-variable change of segment i's (b_i, b_{i+1}).
#[inline]
fn pair(dir: &[f64], i: usize, n: usize) -> (f64, f64) {
    (if i >= 1 { dir[i - 1] } else { 0.0 }, if i + 1 < n { dir[i] } else { 0.0 })
}

/// Slack change Δs_k = −a_kᵀ Δb of row `kind` of (segment, joint) k.
#[inline]
fn slack_change(p: &BarrierProblem, k: usize, kind: usize, dx: f64, dy: f64) -> f64 {
    let (ax, ay) = row_gradient(p, k, kind);
    -(ax * dx + ay * dy)
}

/// The largest primal step ≤ 1 along `dir` keeping b_i > 0 and every slack
/// positive, and the largest dual step keeping λ > 0 for the duals changed by
/// `target` (see the module docs), each times [`TO_BOUNDARY`] when it binds.
fn step_lengths(p: &BarrierProblem, b: &[f64], lam: &[f64], slack: &[f64], dir: &[f64], target: impl Fn(usize, usize, f64, f64) -> f64) -> (f64, f64) {
    let n = p.n;
    let nd = p.ndof;
    let (mut ap, mut ad) = (f64::INFINITY, f64::INFINITY);
    for (bk, dk) in b[1..n].iter().zip(dir) {
        if *dk < 0.0 {
            ap = ap.min(bk / -dk);
        }
    }
    for i in 0..n {
        let (dx, dy) = pair(dir, i, n);
        for j in 0..nd {
            let k = i * nd + j;
            for kind in [UPPER, LOWER, VELOCITY] {
                let r = 3 * k + kind;
                if !row_active(p, k, kind) {
                    continue;
                }
                let dsk = slack_change(p, k, kind, dx, dy);
                if dsk < 0.0 {
                    ap = ap.min(slack[r] / -dsk);
                }
                let dl = target(k, kind, dsk, slack[r]) / slack[r] - lam[r] - lam[r] / slack[r] * dsk;
                if dl < 0.0 {
                    ad = ad.min(lam[r] / -dl);
                }
            }
        }
    }
    let cut = |a: f64| if a > 1.0 { 1.0 } else { TO_BOUNDARY * a };
    (cut(ap), cut(ad))
}

/// From the barrier solution `b0` at weights `w` toward the optimum, until the
/// certified gap is at most `relative_gap` of the duration. `upper`: the
/// feasible set's bounds on every b_i. `None` if there is no certificate
/// (viscous friction, unbounded b_i), a system is singular, or the steps stop
/// shrinking the gap before the target (the caller then falls back to the
/// barrier continuation).
pub fn to_optimum(p: &BarrierProblem, b0: &[f64], w: Weights, upper: &[f64], relative_gap: f64, s: &mut DualScratch) -> Option<DualOptimum> {
    let n = p.n;
    let nd = p.ndof;
    if p.viscous || n < 2 || b0.len() != n + 1 || upper.len() != n + 1 {
        return None;
    }
    let rows = 3 * n * nd;
    s.resize(n, rows);
    s.b.copy_from_slice(b0);
    if !slacks(p, &s.b, &mut s.slack) {
        return None;
    }
    // The barrier's duals: λ_k = w_k / s_k (0 for rows that constrain nothing).
    let mut active = 0usize;
    for k in 0..n * nd {
        for kind in [UPPER, LOWER, VELOCITY] {
            let r = 3 * k + kind;
            s.lam[r] = if row_active(p, k, kind) {
                active += 1;
                (if kind == VELOCITY { w.vel } else { w.tau }) / s.slack[r]
            } else {
                0.0
            };
        }
    }
    if active == 0 {
        return None;
    }
    let mut t = time_derivatives(p, &s.b, &mut s.grad0, &mut s.diag, &mut s.off);
    assemble(p, &s.lam, &s.slack, &s.grad0, &mut s.resid, &mut s.diag, &mut s.off);
    let mut gap = certified_gap(p, &s.b, &s.lam, &s.slack, &s.resid, upper, t);
    for iterations in 0..=MAX_ITERATIONS {
        if !gap.is_finite() {
            return None;
        }
        if gap <= relative_gap * t {
            return Some(DualOptimum { duration: t, lower_bound: (t - gap).max(0.0), iterations });
        }
        if iterations == MAX_ITERATIONS {
            return None;
        }
        let mu = s.lam.iter().zip(&s.slack).map(|(l, s)| l * s).sum::<f64>() / active as f64;
        // Predictor: the affine step (target 0).
        for (r, g) in s.rhs.iter_mut().zip(&s.grad0) {
            *r = -g;
        }
        if !tridiagonal::solve_spd(&s.diag, &s.off, &s.rhs, &mut s.dir_aff, &mut s.solve_scratch) {
            return None;
        }
        let (ap, ad) = step_lengths(p, &s.b, &s.lam, &s.slack, &s.dir_aff, |_, _, _, _| 0.0);
        let mut mu_aff = 0.0;
        for i in 0..n {
            let (dx, dy) = pair(&s.dir_aff, i, n);
            for j in 0..nd {
                let k = i * nd + j;
                for kind in [UPPER, LOWER, VELOCITY] {
                    let r = 3 * k + kind;
                    if s.lam[r] == 0.0 {
                        continue;
                    }
                    let dsk = slack_change(p, k, kind, dx, dy);
                    let dl = -s.lam[r] - s.lam[r] / s.slack[r] * dsk;
                    mu_aff += (s.slack[r] + ap * dsk) * (s.lam[r] + ad * dl);
                }
            }
        }
        let sigma = (mu_aff / active as f64 / mu).clamp(0.0, 1.0).powi(3);
        // Corrector: target σμ − Δs_aff Δλ_aff.
        let (lam, slack, dir_aff) = (&s.lam, &s.slack, &s.dir_aff);
        let target = |k: usize, kind: usize, _ds: f64, sk: f64| {
            let r = 3 * k + kind;
            let i = k / nd;
            let (dx, dy) = pair(dir_aff, i, n);
            let ds_aff = slack_change(p, k, kind, dx, dy);
            let dl_aff = -lam[r] - lam[r] / sk * ds_aff;
            sigma * mu - ds_aff * dl_aff
        };
        for (r, g) in s.rhs.iter_mut().zip(&s.grad0) {
            *r = -g;
        }
        for i in 0..n {
            let (fx, fy) = (i >= 1, i + 1 < n);
            let (mut rx, mut ry) = (0.0, 0.0);
            for j in 0..nd {
                let k = i * nd + j;
                for kind in [UPPER, LOWER, VELOCITY] {
                    let r = 3 * k + kind;
                    if lam[r] == 0.0 {
                        continue;
                    }
                    let (ax, ay) = row_gradient(p, k, kind);
                    let c = target(k, kind, 0.0, slack[r]) / slack[r];
                    rx += ax * c;
                    ry += ay * c;
                }
            }
            if fx {
                s.rhs[i - 1] -= rx;
            }
            if fy {
                s.rhs[i] -= ry;
            }
        }
        if !tridiagonal::solve_spd(&s.diag, &s.off, &s.rhs, &mut s.dir, &mut s.solve_scratch) {
            return None;
        }
        let (mut ap, mut ad) = step_lengths(p, &s.b, lam, slack, &s.dir, |k, kind, ds, sk| if lam[3 * k + kind] == 0.0 { 0.0 } else { target(k, kind, ds, sk) });
        // The full step (fraction to the boundary); halved only where round-off
        // leaves it infeasible or without a finite certificate.
        let mut accepted = false;
        for _ in 0..MAX_HALVINGS {
            for k in 0..=n {
                s.t_b[k] = s.b[k];
            }
            for (k, d) in s.dir.iter().enumerate() {
                s.t_b[k + 1] += ap * d;
            }
            if slacks(p, &s.t_b, &mut s.t_slack) {
                for i in 0..n {
                    let (dx, dy) = pair(&s.dir, i, n);
                    for j in 0..nd {
                        let k = i * nd + j;
                        for kind in [UPPER, LOWER, VELOCITY] {
                            let r = 3 * k + kind;
                            s.t_lam[r] = if s.lam[r] == 0.0 {
                                0.0
                            } else {
                                let dsk = slack_change(p, k, kind, dx, dy);
                                let dl = target(k, kind, dsk, slack[r]) / slack[r] - lam[r] - lam[r] / slack[r] * dsk;
                                (lam[r] + ad * dl).max(f64::MIN_POSITIVE)
                            };
                        }
                    }
                }
                let t_new = time_derivatives(p, &s.t_b, &mut s.t_grad0, &mut s.t_diag, &mut s.t_off);
                assemble(p, &s.t_lam, &s.t_slack, &s.t_grad0, &mut s.resid, &mut s.t_diag, &mut s.t_off);
                let gap_new = certified_gap(p, &s.t_b, &s.t_lam, &s.t_slack, &s.resid, upper, t_new);
                if gap_new.is_finite() && t_new.is_finite() {
                    std::mem::swap(&mut s.b, &mut s.t_b);
                    std::mem::swap(&mut s.lam, &mut s.t_lam);
                    std::mem::swap(&mut s.slack, &mut s.t_slack);
                    std::mem::swap(&mut s.grad0, &mut s.t_grad0);
                    std::mem::swap(&mut s.diag, &mut s.t_diag);
                    std::mem::swap(&mut s.off, &mut s.t_off);
                    (t, gap) = (t_new, gap_new);
                    accepted = true;
                    break;
                }
            }
            ap *= 0.5;
            ad *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}
