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

#![allow(clippy::needless_range_loop)] // index k ties b, the residual and the bounds together

use crate::barrier::{BarrierProblem, Weights, segment_time_derivatives};
use crate::start;
use crate::gap;
use crate::tridiagonal;

/// Predictor–corrector steps at most.
pub const MAX_ITERATIONS: usize = 40;

/// Halvings of a step that round-off left infeasible.
const MAX_HALVINGS: usize = 10;

/// Fraction of the distance to the boundary a step may go.
const TO_BOUNDARY: f64 = 0.995;

/// The rows that constrain b, as structure of arrays grouped by segment:
/// the rows `start[i] .. start[i + 1]` are `s_r = c_r − ax_r b_i − ay_r b_{i+1}`
/// (a torque row with α = β = 0 or a velocity row with kv = 0 is constant
/// and left out, and so is a row slack over the whole box of the velocity
/// bounds, see [`Rows::build`]). Each pass sums a segment's rows in registers before it
/// touches b's arrays: a scatter per row would chain every row of a segment
/// through one memory cell.
#[derive(Clone, Debug, Default)]
struct Rows {
    /// The velocity bounds B of the row dropping (scratch).
    bounds: Vec<f64>,
    start: Vec<usize>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    c: Vec<f64>,
    /// The barrier weight of the row (its dual at the start is w/s).
    w: Vec<f64>,
}

impl Rows {
    /// The rows of `p`, less those that hold over the whole box `0 ≤ b ≤ B`
    /// of the velocity bounds ([`start::velocity_upper_bounds`], formed
    /// here: the argument needs exactly these bounds). Typically two thirds
    /// drop: the light wrist's torques, joints far from their speed limit.
    /// Dropping them keeps the feasible set: it lies in the box (B bounds
    /// every feasible b_i), so a dropped row holds at every feasible point;
    /// and the kept rows with b ≥ 0 still imply the box, since the velocity
    /// row that sets each B_i is tight at the box's corner and so is never
    /// dropped. The optimum, the iterates' feasibility and the certificate
    /// are those of the full problem; each step touches a third of the rows.
    fn build(&mut self, p: &BarrierProblem, w: Weights) {
        start::velocity_upper_bounds_into(p, &mut self.bounds);
        let upper = std::mem::take(&mut self.bounds);
        for v in [&mut self.ax, &mut self.ay, &mut self.c, &mut self.w] {
            v.clear();
        }
        self.start.clear();
        let nd = p.ndof;
        for i in 0..p.n {
            self.start.push(self.ax.len());
            for j in 0..nd {
                let k = i * nd + j;
                let (al, be, g) = (p.alpha[k], p.beta[k], p.g[k]);
                let box_ = (upper[i], upper[i + 1]);
                if al != 0.0 || be != 0.0 {
                    self.push_unless_slack(box_, al, be, p.tau_max[j] - g, w.tau);
                    self.push_unless_slack(box_, -al, -be, g - p.tau_min[j], w.tau);
                }
                if p.kv[k] != 0.0 {
                    self.push_unless_slack(box_, p.kv[k], p.kv[k], p.vmax2[j], w.vel);
                }
            }
        }
        self.start.push(self.ax.len());
        self.bounds = upper;
    }

    /// Adds the row `c − ax b_i − ay b_{i+1} ≥ 0` unless its least slack
    /// over the box `[0, bx] × [0, by]` is positive beyond round-off.
    fn push_unless_slack(&mut self, (bx, by): (f64, f64), ax: f64, ay: f64, c: f64, w: f64) {
        let ux = if ax > 0.0 { ax * bx } else { 0.0 };
        let uy = if ay > 0.0 { ay * by } else { 0.0 };
        let least = c - ux - uy;
        // (An infinite bound gives −inf or NaN: the row is kept.)
        if least > 1e-12 * (c.abs() + ux + uy) {
            return;
        }
        self.push(ax, ay, c, w);
    }

    fn push(&mut self, ax: f64, ay: f64, c: f64, w: f64) {
        self.ax.push(ax);
        self.ay.push(ay);
        self.c.push(c);
        self.w.push(w);
    }

    fn len(&self) -> usize {
        self.ax.len()
    }

    /// The rows of segment i.
    #[inline]
    fn of(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i]..self.start[i + 1]
    }

    fn capacity_bytes(&self) -> usize {
        self.start.capacity() * size_of::<usize>() + (self.bounds.capacity() + self.ax.capacity() + self.ay.capacity() + self.c.capacity() + self.w.capacity()) * size_of::<f64>()
    }
}

/// One iterate: b with its slacks, duals and the quantities at it. The
/// derivative arrays are indexed by b's index 0 … N (only 1 … N − 1 are
/// free; `off[i]` couples b_i and b_{i+1}).
#[derive(Clone, Debug, Default)]
struct Iterate {
    b: Vec<f64>,
    slack: Vec<f64>,
    inv_slack: Vec<f64>,
    lam: Vec<f64>,
    grad0: Vec<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    resid: Vec<f64>,
    duration: f64,
    /// Σ λ s.
    complementarity: f64,
    gap: f64,
}

impl Iterate {
    fn resize(&mut self, n: usize, rows: usize) {
        for v in [&mut self.b, &mut self.grad0, &mut self.diag, &mut self.off, &mut self.resid] {
            v.clear();
            v.resize(n + 1, 0.0);
        }
        for v in [&mut self.slack, &mut self.inv_slack, &mut self.lam] {
            v.clear();
            v.resize(rows, 0.0);
        }
    }

    fn capacity_bytes(&self) -> usize {
        [&self.b, &self.slack, &self.inv_slack, &self.lam, &self.grad0, &self.diag, &self.off, &self.resid].iter().map(|v| v.capacity()).sum::<usize>() * size_of::<f64>()
    }

    /// Slacks, duals and their inverses at `b` with λ = `lam_of(r, s_r)`,
    /// then T(b), ∇T, ∇²T with the rows' Σ (λ/s) a aᵀ, the residual
    /// ∇T + Σ λ a and the certified gap, in one pass over the rows. False
    /// (and the rest unset) if `b` is not strictly feasible.
    fn evaluate(&mut self, p: &BarrierProblem, rows: &Rows, upper: &[f64], lam_of: impl Fn(usize, f64) -> f64) -> bool {
        let n = p.n;
        if self.b[1..n].iter().any(|x| !(*x > 0.0 && x.is_finite())) {
            return false;
        }
        self.duration = time_derivatives(p, &self.b, &mut self.grad0, &mut self.diag, &mut self.off);
        self.resid.copy_from_slice(&self.grad0);
        let (b, resid, diag, off) = (&self.b, &mut self.resid, &mut self.diag, &mut self.off);
        let mut complementarity = 0.0;
        let mut feasible = true;
        for i in 0..n {
            let (x, y) = (b[i], b[i + 1]);
            let (mut gx, mut gy, mut hxx, mut hxy, mut hyy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            let rg = rows.of(i);
            let (r0, m) = (rg.start, rg.len());
            // Every slice cut to the segment's m rows: no bounds check per row.
            let (rax, ray, rc) = (&rows.ax[rg.clone()], &rows.ay[rg.clone()][..m], &rows.c[rg.clone()][..m]);
            let (sl, isl, lm) = (&mut self.slack[rg.clone()][..m], &mut self.inv_slack[rg.clone()][..m], &mut self.lam[rg][..m]);
            for k in 0..m {
                let (ax, ay) = (rax[k], ray[k]);
                let s = rc[k] - ax * x - ay * y;
                feasible &= s > 0.0;
                let l = lam_of(r0 + k, s);
                let is = 1.0 / s;
                sl[k] = s;
                isl[k] = is;
                lm[k] = l;
                let h = l * is;
                complementarity += l * s;
                gx += l * ax;
                gy += l * ay;
                hxx += h * ax * ax;
                hxy += h * ax * ay;
                hyy += h * ay * ay;
            }
            resid[i] += gx;
            resid[i + 1] += gy;
            diag[i] += hxx;
            diag[i + 1] += hyy;
            off[i] += hxy;
        }
        if !feasible {
            return false;
        }
        self.complementarity = complementarity;
        // T* ≥ T(b) − Σ λ s − ε: the Lagrangian's linear lower bound over the
        // box 0 ≤ b ≤ B ([`crate::gap`]).
        let eps = gap::residual_term(&self.b, &self.resid[1..n], upper);
        let certified = complementarity + eps + gap::roundoff(p, self.duration);
        self.gap = if certified.is_finite() && self.duration.is_finite() { certified } else { f64::INFINITY };
        true
    }
}

/// Working memory, reused between calls.
#[derive(Clone, Debug, Default)]
pub struct DualScratch {
    rows: Rows,
    at: Iterate,
    trial: Iterate,
    /// Per row: the predictor's Δs Δλ, then the corrector's
    /// complementarity target σμ − Δs Δλ.
    target: Vec<f64>,
    /// Per row: the corrector's Δλ.
    dl: Vec<f64>,
    /// The step over b 0 … N (0 at the fixed ends).
    db: Vec<f64>,
    rhs: Vec<f64>,
    solve_scratch: Vec<f64>,
}

impl DualScratch {
    fn resize(&mut self, n: usize) {
        let rows = self.rows.len();
        self.at.resize(n, rows);
        self.trial.resize(n, rows);
        for v in [&mut self.target, &mut self.dl] {
            v.clear();
            v.resize(rows, 0.0);
        }
        self.db.clear();
        self.db.resize(n + 1, 0.0);
        for v in [&mut self.rhs, &mut self.solve_scratch] {
            v.clear();
            v.resize(n.saturating_sub(1), 0.0);
        }
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        self.rows.capacity_bytes()
            + self.at.capacity_bytes()
            + self.trial.capacity_bytes()
            + [&self.target, &self.dl, &self.db, &self.rhs, &self.solve_scratch].iter().map(|v| v.capacity()).sum::<usize>() * size_of::<f64>()
    }

    /// Solves `(∇²T + Σ (λ/s) a aᵀ) Δb = rhs` into `db` (0 at the fixed
    /// ends); false if the system is singular.
    fn solve_into_db(&mut self, n: usize) -> bool {
        let at = &self.at;
        self.db[0] = 0.0;
        self.db[n] = 0.0;
        tridiagonal::solve_spd(&at.diag[1..n], &at.off[1..n - 1], &self.rhs, &mut self.db[1..n], &mut self.solve_scratch)
    }

    /// The affine step (complementarity target 0) into `db`, and the
    /// complementarity Σ (s + α_p Δs)(λ + α_d Δλ) it reaches at its step
    /// lengths; each row's Δs Δλ goes to `target`.
    fn predict(&mut self, n: usize) -> Option<f64> {
        for k in 1..n {
            self.rhs[k - 1] = -self.at.grad0[k];
        }
        if !self.solve_into_db(n) {
            return None;
        }
        let (at, rows, db) = (&self.at, &self.rows, &self.db);
        let mut worst_p = worst_ratio(at, db, n);
        let mut worst_d = 0.0f64;
        // Σ s Δλ, Σ λ Δs, Σ Δs Δλ for the complementarity of the step.
        let (mut s_dl, mut l_ds, mut ds_dl) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (dx, dy) = (db[i], db[i + 1]);
            let rg = rows.of(i);
            let m = rg.len();
            let (rax, ray) = (&rows.ax[rg.clone()], &rows.ay[rg.clone()][..m]);
            let (lam, isl, sl) = (&at.lam[rg.clone()][..m], &at.inv_slack[rg.clone()][..m], &at.slack[rg.clone()][..m]);
            let target = &mut self.target[rg][..m];
            for k in 0..m {
                let ds = -(rax[k] * dx + ray[k] * dy);
                let (l, is) = (lam[k], isl[k]);
                // Δλ = −λ − (λ/s) Δs, so −Δλ/λ = 1 + Δs/s.
                let ratio_d = 1.0 + is * ds;
                let dl = -l * ratio_d;
                worst_p = worst_p.max(-ds * is);
                worst_d = worst_d.max(ratio_d);
                s_dl += sl[k] * dl;
                l_ds += l * ds;
                ds_dl += ds * dl;
                target[k] = ds * dl;
            }
        }
        let (ap, ad) = (cut(worst_p), cut(worst_d));
        Some(at.complementarity + ad * s_dl + ap * l_ds + ap * ad * ds_dl)
    }

    /// The corrector with targets `σμ − Δs_aff Δλ_aff` (`target` holds the
    /// products on entry, the targets after): `db`, each row's Δλ in `dl`,
    /// and the step lengths.
    fn correct(&mut self, n: usize, sigma_mu: f64) -> Option<(f64, f64)> {
        for k in 1..n {
            self.rhs[k - 1] = -self.at.grad0[k];
        }
        // −Σ a t/s, gathered over b's full index in db's storage.
        self.db.fill(0.0);
        for i in 0..n {
            let (mut cx, mut cy) = (0.0, 0.0);
            let rg = self.rows.of(i);
            let m = rg.len();
            let (rax, ray) = (&self.rows.ax[rg.clone()], &self.rows.ay[rg.clone()][..m]);
            let isl = &self.at.inv_slack[rg.clone()][..m];
            let target = &mut self.target[rg][..m];
            for k in 0..m {
                let t = sigma_mu - target[k];
                target[k] = t;
                let c = t * isl[k];
                cx += rax[k] * c;
                cy += ray[k] * c;
            }
            self.db[i] += cx;
            self.db[i + 1] += cy;
        }
        for k in 1..n {
            self.rhs[k - 1] -= self.db[k];
        }
        if !self.solve_into_db(n) {
            return None;
        }
        let (at, rows, db) = (&self.at, &self.rows, &self.db);
        let mut worst_p = worst_ratio(at, db, n);
        let (mut worst_num, mut worst_den) = (0.0f64, 1.0f64);
        for i in 0..n {
            let (dx, dy) = (db[i], db[i + 1]);
            let rg = rows.of(i);
            let m = rg.len();
            let (rax, ray) = (&rows.ax[rg.clone()], &rows.ay[rg.clone()][..m]);
            let (lam, isl, target) = (&at.lam[rg.clone()][..m], &at.inv_slack[rg.clone()][..m], &self.target[rg.clone()][..m]);
            let dls = &mut self.dl[rg][..m];
            for k in 0..m {
                let ds = -(rax[k] * dx + ray[k] * dy);
                let (l, is) = (lam[k], isl[k]);
                // Δλ = t/s − λ − (λ/s) Δs.
                let dl = target[k] * is - l - l * is * ds;
                dls[k] = dl;
                worst_p = worst_p.max(-ds * is);
                // The largest −Δλ/λ as a fraction (num/den), without a division per row.
                if -dl * worst_den > worst_num * l {
                    (worst_num, worst_den) = (-dl, l);
                }
            }
        }
        Some((cut(worst_p), cut(worst_num / worst_den)))
    }
}

/// The largest −Δb_k/b_k over the free b (their positivity).
fn worst_ratio(at: &Iterate, db: &[f64], n: usize) -> f64 {
    (1..n).map(|k| -db[k] / at.b[k]).fold(0.0, f64::max)
}

/// The step length for the largest relative decrease `worst`: 1 if the full
/// step keeps positivity, else [`TO_BOUNDARY`] of the distance to it.
fn cut(worst: f64) -> f64 {
    if worst < 1.0 { 1.0 } else { TO_BOUNDARY / worst }
}

/// T(b) = Σ 2Δs/(√b_i + √b_{i+1}) with its gradient and Hessian, indexed by
/// b's index (the entries of the fixed ends are left 0).
fn time_derivatives(p: &BarrierProblem, b: &[f64], grad: &mut [f64], diag: &mut [f64], off: &mut [f64]) -> f64 {
    let n = p.n;
    grad.fill(0.0);
    diag.fill(0.0);
    off.fill(0.0);
    let mut t = 0.0;
    for i in 0..n {
        let (x, y) = (b[i], b[i + 1]);
        let (rx, ry) = (x.max(0.0).sqrt(), y.max(0.0).sqrt());
        // As `BarrierProblem::duration`, term by term.
        t += 2.0 * p.ds / (rx + ry);
        let [gx, gy, hxx, hxy, hyy] = segment_time_derivatives(p.ds, (x, y), (rx, ry), (i >= 1, i + 1 < n));
        grad[i] += gx;
        grad[i + 1] += gy;
        diag[i] += hxx;
        diag[i + 1] += hyy;
        off[i] += hxy;
    }
    t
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
    /// The rows it stepped with: those not slack over the whole box (see
    /// `Rows::build`).
    pub rows: usize,
}

/// From the barrier solution `b0` at weights `w` toward the optimum, until the
/// certified gap is at most `relative_gap` of the duration. `upper`: bounds
/// on every feasible b_i (the box of the certificate's residual term).
/// `None` if there is no certificate
/// (viscous friction, unbounded b_i), a system is singular, or the target is
/// not met in [`MAX_ITERATIONS`] steps (the caller then falls back to the
/// barrier continuation).
pub fn to_optimum(p: &BarrierProblem, b0: &[f64], w: Weights, upper: &[f64], relative_gap: f64, s: &mut DualScratch) -> Option<DualOptimum> {
    let n = p.n;
    if p.viscous || n < 2 || b0.len() != n + 1 || upper.len() != n + 1 {
        return None;
    }
    s.rows.build(p, w);
    let rows = s.rows.len();
    if rows == 0 {
        return None;
    }
    s.resize(n);
    s.at.b.copy_from_slice(b0);
    // The barrier's duals: λ = w/s, a point near the central path.
    let weight = &s.rows.w;
    if !s.at.evaluate(p, &s.rows, upper, |r, sr| weight[r] / sr) {
        return None;
    }
    for iterations in 0..=MAX_ITERATIONS {
        let (t, gap) = (s.at.duration, s.at.gap);
        if !gap.is_finite() {
            return None;
        }
        if gap <= relative_gap * t {
            return Some(DualOptimum { duration: t, lower_bound: (t - gap).max(0.0), iterations, rows });
        }
        if iterations == MAX_ITERATIONS {
            return None;
        }
        let mu = s.at.complementarity / rows as f64;
        let predicted = s.predict(n)?;
        let sigma = (predicted / rows as f64 / mu).clamp(0.0, 1.0).powi(3);
        let (mut ap, mut ad) = s.correct(n, sigma * mu)?;
        // The full step; halved only where round-off leaves it infeasible
        // or without a finite certificate.
        let mut accepted = false;
        for _ in 0..MAX_HALVINGS {
            for k in 0..=n {
                s.trial.b[k] = s.at.b[k] + ap * s.db[k];
            }
            let (lam, dl) = (&s.at.lam, &s.dl);
            if s.trial.evaluate(p, &s.rows, upper, |r, _| (lam[r] + ad * dl[r]).max(f64::MIN_POSITIVE)) && s.trial.gap.is_finite() {
                std::mem::swap(&mut s.at, &mut s.trial);
                accepted = true;
                break;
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
