//! The log-barrier objective (eq. 4.24 / B.1), its gradient (B.6) and its
//! tridiagonal Hessian (B.7), on the midpoint formulation.
//!
//! With x = b_i, y = b_{i+1}, segment i contributes
//!
//! * the time `2Δs/(√x + √y)` (eq. 4.19);
//! * `κ_τ/N · P_τ` with `P_τ = 1/(2·ndof) Σ_j log((τ̄_j − τ̲_j)² / (4 (τ̄_j − τ_j)(τ_j − τ̲_j)))`
//!   (eq. 4.20; equal to eq. 4.21/B.2 for symmetric bounds), i.e. two
//!   logarithmic barriers `−log(τ̄ − τ) − log(τ − τ̲)` of weight
//!   `w_τ = κ_τ/(2·ndof·N)` each, up to a constant;
//! * `κ_v/N · P_v` with `P_v = 1/(2·ndof) Σ_j log(q̇max² / (q̇max² − q'_j² b̄))`
//!   (eq. 4.23/B.3): one barrier of weight `w_v = κ_v/(2·ndof·N)` per joint
//!   that moves (q'_j ≠ 0);
//!
//! where `τ_j = α_j x + β_j y + g_j + v_j √b̄`, `α = c/2 − m/(2Δs)`,
//! `β = c/2 + m/(2Δs)`, `b̄ = (x + y)/2` (eq. 4.15 at the midpoint with
//! `a = (y − x)/(2Δs)`).
//!
//! The variables are the interior b_1 … b_{N−1}; b_0 and b_N are fixed.

use crate::coefficients::PathCoefficients;

/// The discretised problem on the midpoint formulation, in the form the
/// Newton solver needs it.
#[derive(Clone, Debug)]
pub struct BarrierProblem {
    /// Segments N.
    pub n: usize,
    /// Joints.
    pub ndof: usize,
    /// Δs = 1/N.
    pub ds: f64,
    /// Fixed b_0.
    pub b_start: f64,
    /// Fixed b_N.
    pub b_end: f64,
    /// α_{i,j} (coefficient of b_i in τ_j on segment i).
    pub alpha: Vec<f64>,
    /// β_{i,j} (coefficient of b_{i+1}).
    pub beta: Vec<f64>,
    /// g_{i,j}.
    pub g: Vec<f64>,
    /// v_{i,j} (viscous: coefficient of √b̄).
    pub v: Vec<f64>,
    /// q'_j(s_{i+½})²/2: the velocity constraint is `kv·(b_i + b_{i+1}) ≤ q̇max²`.
    pub kv: Vec<f64>,
    /// τ̲_j.
    pub tau_min: Vec<f64>,
    /// τ̄_j.
    pub tau_max: Vec<f64>,
    /// q̇max_j².
    pub vmax2: Vec<f64>,
    /// Whether any v ≠ 0 (then the problem is not convex: see the crate README).
    pub viscous: bool,
    /// Σ over all (segment, joint) of 2·log((τ̄ − τ̲)/2): the constant of eq. 4.20.
    const_tau: f64,
    /// Σ over the velocity terms of log q̇max²: the constant of eq. 4.23.
    const_vel: f64,
}

/// Barrier weights per term: `w_τ = κ_τ/(2·ndof·N)`, `w_v = κ_v/(2·ndof·N)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// Weight of each torque barrier term.
    pub tau: f64,
    /// Weight of each velocity barrier term.
    pub vel: f64,
}

/// The gradient and Hessian of one segment's time `2Δs/(√x + √y)` in
/// (x, y) (eq. B.6–B.7), as `[gx, gy, hxx, hxy, hyy]`, with `(rx, ry)` =
/// (√x, √y); the entries of a fixed end (`free` false) are 0.
#[inline]
pub(crate) fn segment_time_derivatives(ds: f64, (x, y): (f64, f64), (rx, ry): (f64, f64), (free_x, free_y): (bool, bool)) -> [f64; 5] {
    let s = rx + ry;
    let s2 = s * s;
    let s3 = s2 * s;
    let [mut gx, mut gy, mut hxx, mut hxy, mut hyy] = [0.0; 5];
    if free_x {
        gx -= ds / (s2 * rx);
        hxx += ds * (1.0 / (s3 * x) + 0.5 / (s2 * x * rx));
    }
    if free_y {
        gy -= ds / (s2 * ry);
        hyy += ds * (1.0 / (s3 * y) + 0.5 / (s2 * y * ry));
    }
    if free_x && free_y {
        hxy += ds / (s3 * rx * ry);
    }
    [gx, gy, hxx, hxy, hyy]
}

impl BarrierProblem {
    /// Builds the problem from midpoint coefficients.
    pub fn new(coef: &PathCoefficients, b_start: f64, b_end: f64) -> Self {
        let mut p = Self::empty();
        p.rebuild(coef, b_start, b_end);
        p
    }

    /// The problem with N = 0 (a buffer for [`Self::rebuild`]).
    pub(crate) fn empty() -> Self {
        Self {
            n: 0,
            ndof: 0,
            ds: 0.0,
            b_start: 0.0,
            b_end: 0.0,
            alpha: Vec::new(),
            beta: Vec::new(),
            g: Vec::new(),
            v: Vec::new(),
            kv: Vec::new(),
            tau_min: Vec::new(),
            tau_max: Vec::new(),
            vmax2: Vec::new(),
            viscous: false,
            const_tau: 0.0,
            const_vel: 0.0,
        }
    }

    /// [`Self::new`] into `self`, reusing its buffers (same values).
    pub(crate) fn rebuild(&mut self, coef: &PathCoefficients, b_start: f64, b_end: f64) {
        let n = coef.n_segments;
        let ds = 1.0 / n as f64;
        let len = coef.m.len();
        let (alpha, beta) = (&mut self.alpha, &mut self.beta);
        alpha.clear();
        beta.clear();
        alpha.reserve(len);
        beta.reserve(len);
        for k in 0..len {
            alpha.push(0.5 * coef.c[k] - coef.m[k] / (2.0 * ds));
            beta.push(0.5 * coef.c[k] + coef.m[k] / (2.0 * ds));
        }
        self.kv.clear();
        self.kv.extend(coef.dq.iter().map(|d| 0.5 * d * d));
        let mut const_tau = 0.0;
        let mut const_vel = 0.0;
        // log((τ̄ − τ̲)/2) and log q̇max² per joint (ndof ≤ 8 on the stack).
        let per_joint = |j: usize| ((0.5 * (coef.tau_max[j] - coef.tau_min[j])).ln(), (coef.vel_max[j] * coef.vel_max[j]).ln());
        let mut small = [(0.0, 0.0); 8];
        let heap: Vec<(f64, f64)>;
        let lns: &[(f64, f64)] = if coef.ndof <= small.len() {
            for (j, s) in small.iter_mut().enumerate().take(coef.ndof) {
                *s = per_joint(j);
            }
            &small[..coef.ndof]
        } else {
            heap = (0..coef.ndof).map(per_joint).collect();
            &heap
        };
        for (k, kvk) in self.kv.iter().enumerate() {
            let j = k % coef.ndof;
            const_tau += 2.0 * lns[j].0;
            if *kvk != 0.0 {
                const_vel += lns[j].1;
            }
        }
        let copy = |dst: &mut Vec<f64>, src: &[f64]| {
            dst.clear();
            dst.extend_from_slice(src);
        };
        copy(&mut self.g, &coef.g);
        copy(&mut self.v, &coef.v);
        copy(&mut self.tau_min, &coef.tau_min);
        copy(&mut self.tau_max, &coef.tau_max);
        self.vmax2.clear();
        self.vmax2.extend(coef.vel_max.iter().map(|v| v * v));
        self.n = n;
        self.ndof = coef.ndof;
        self.ds = ds;
        self.b_start = b_start;
        self.b_end = b_end;
        self.viscous = coef.has_viscous();
        self.const_tau = const_tau;
        self.const_vel = const_vel;
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        [&self.alpha, &self.beta, &self.g, &self.v, &self.kv, &self.tau_min, &self.tau_max, &self.vmax2]
            .iter()
            .map(|v| v.capacity())
            .sum::<usize>()
            * size_of::<f64>()
    }

    /// The weights for (κ_τ, κ_v).
    pub fn weights(&self, kappa_tau: f64, kappa_v: f64) -> Weights {
        let d = 2.0 * self.ndof as f64 * self.n as f64;
        Weights { tau: kappa_tau / d, vel: kappa_v / d }
    }

    /// Number of free variables (N − 1).
    pub fn n_free(&self) -> usize {
        self.n.saturating_sub(1)
    }

    /// Sum of the weights of the barrier terms that are not constant:
    /// the duality gap of an exact barrier minimiser (see [`crate::gap`]).
    pub fn barrier_weight_sum(&self, w: Weights) -> f64 {
        let mut tau_terms = 0usize;
        let mut vel_terms = 0usize;
        for k in 0..self.alpha.len() {
            if self.alpha[k] != 0.0 || self.beta[k] != 0.0 || self.v[k] != 0.0 {
                tau_terms += 2;
            }
            if self.kv[k] != 0.0 {
                vel_terms += 1;
            }
        }
        w.tau * tau_terms as f64 + w.vel * vel_terms as f64
    }

    /// Duration `Σ 2Δs/(√b_i + √b_{i+1})` (eq. 4.19).
    pub fn duration(&self, b: &[f64]) -> f64 {
        b.windows(2).map(|p| 2.0 * self.ds / (p[0].max(0.0).sqrt() + p[1].max(0.0).sqrt())).sum()
    }

    /// Torque τ_j on segment i for the pair (x, y).
    pub fn torque(&self, i: usize, j: usize, x: f64, y: f64) -> f64 {
        let k = i * self.ndof + j;
        self.alpha[k] * x + self.beta[k] * y + self.g[k] + self.v[k] * (0.5 * (x + y)).max(0.0).sqrt()
    }

    /// Whether b is strictly feasible: every interior b_i > 0 and finite,
    /// every torque and velocity row strictly satisfied — exactly when
    /// [`Self::evaluate`] returns a value (short of overflow in Ω itself).
    pub fn is_strictly_feasible(&self, b: &[f64]) -> bool {
        let n = self.n;
        if b.len() != n + 1 || b[1..n].iter().any(|x| !(*x > 0.0 && x.is_finite())) {
            return false;
        }
        let nd = self.ndof;
        for i in 0..n {
            let (x, y) = (b[i], b[i + 1]);
            let s = x.max(0.0).sqrt() + y.max(0.0).sqrt();
            if s.is_nan() || s <= 0.0 {
                return false;
            }
            let rb = (0.5 * (x + y)).max(0.0).sqrt();
            let mut ok = true;
            for j in 0..nd {
                let k = i * nd + j;
                let mut tau = self.alpha[k] * x + self.beta[k] * y + self.g[k];
                if self.viscous {
                    tau += self.v[k] * rb;
                }
                ok &= (self.tau_max[j] - tau > 0.0) & (tau - self.tau_min[j] > 0.0);
                if self.kv[k] != 0.0 {
                    ok &= self.vmax2[j] - self.kv[k] * (x + y) > 0.0;
                }
            }
            if !ok {
                return false;
            }
        }
        true
    }

    /// The objective Ω(b) of eq. B.1, or `None` if b is not strictly
    /// feasible (a bound reached, an interior b_i ≤ 0). With `derivs`
    /// = (gradient, Hessian diagonal, Hessian off-diagonal) over the free
    /// variables b_1 … b_{N−1}, fills them in (eq. B.6–B.7).
    pub fn evaluate(&self, b: &[f64], w: Weights, mut derivs: Option<(&mut [f64], &mut [f64], &mut [f64])>) -> Option<f64> {
        let n = self.n;
        if b.len() != n + 1 || b[1..n].iter().any(|x| !(*x > 0.0 && x.is_finite())) {
            return None;
        }
        if let Some((g, d, o)) = derivs.as_mut() {
            g.fill(0.0);
            d.fill(0.0);
            o.fill(0.0);
        }
        let ds = self.ds;
        // Logarithms are the cost: multiply the slacks and take a log only
        // when the product nears under/overflow, and once at the end.
        let mut f = w.tau * self.const_tau + w.vel * self.const_vel;
        let (mut log_t, mut log_v) = (0.0, 0.0);
        let (mut prod_t, mut prod_v) = (1.0f64, 1.0f64);
        for i in 0..n {
            let (x, y) = (b[i], b[i + 1]);
            let fx = i >= 1;
            let fy = i + 1 < n;
            let (rx, ry) = (x.max(0.0).sqrt(), y.max(0.0).sqrt());
            let s = rx + ry;
            if s.is_nan() || s <= 0.0 {
                return None;
            }
            f += 2.0 * ds / s;
            // Local gradient (gx, gy) and Hessian (hxx, hxy, hyy) of this segment.
            let want = derivs.is_some();
            let [mut gx, mut gy, mut hxx, mut hxy, mut hyy] = if want { segment_time_derivatives(ds, (x, y), (rx, ry), (fx, fy)) } else { [0.0; 5] };
            let bbar = 0.5 * (x + y);
            let rb = bbar.sqrt();
            for j in 0..self.ndof {
                let k = i * self.ndof + j;
                let (al, be, vk) = (self.alpha[k], self.beta[k], self.v[k]);
                let tau = al * x + be * y + self.g[k] + vk * rb;
                let (hi, lo) = (self.tau_max[j], self.tau_min[j]);
                let sh = hi - tau;
                let sl = tau - lo;
                if sh.is_nan() || sl.is_nan() || sh <= 0.0 || sl <= 0.0 {
                    return None;
                }
                prod_t *= sh * sl;
                if !(1e-150..1e150).contains(&prod_t) {
                    log_t += prod_t.ln();
                    prod_t = 1.0;
                }
                if want && (al != 0.0 || be != 0.0 || vk != 0.0) {
                    let (mut tx, mut ty) = (al, be);
                    let mut curv = 0.0; // ∂²τ/∂x² = ∂²τ/∂x∂y = ∂²τ/∂y² for the √b̄ term
                    if vk != 0.0 && rb > 0.0 {
                        tx += vk / (4.0 * rb);
                        ty += vk / (4.0 * rb);
                        curv = -vk / (16.0 * bbar * rb);
                    }
                    let (ih, il) = (1.0 / sh, 1.0 / sl);
                    let d1 = w.tau * (ih - il);
                    let d2 = w.tau * (ih * ih + il * il);
                    // Keep the curvature term only where it is positive
                    // semidefinite (a Gauss–Newton safeguard; exact when v = 0).
                    let c = (d1 * curv).max(0.0);
                    gx += d1 * tx;
                    gy += d1 * ty;
                    hxx += d2 * tx * tx + c;
                    hxy += d2 * tx * ty + c;
                    hyy += d2 * ty * ty + c;
                }
                let kv = self.kv[k];
                if kv != 0.0 {
                    let sv = self.vmax2[j] - kv * (x + y);
                    if sv.is_nan() || sv <= 0.0 {
                        return None;
                    }
                    prod_v *= sv;
                    if !(1e-150..1e150).contains(&prod_v) {
                        log_v += prod_v.ln();
                        prod_v = 1.0;
                    }
                    if want {
                        let r = kv / sv;
                        let d1 = w.vel * r;
                        let d2 = d1 * r;
                        gx += d1;
                        gy += d1;
                        hxx += d2;
                        hxy += d2;
                        hyy += d2;
                    }
                }
            }
            if let Some((g, d, o)) = derivs.as_mut() {
                // Free variable b_k sits at index k − 1.
                if fx {
                    g[i - 1] += gx;
                    d[i - 1] += hxx;
                }
                if fy {
                    g[i] += gy;
                    d[i] += hyy;
                }
                if fx && fy {
                    o[i - 1] += hxy;
                }
            }
        }
        log_t += prod_t.ln();
        log_v += prod_v.ln();
        f -= w.tau * log_t + w.vel * log_v;
        f.is_finite().then_some(f)
    }

    /// [`Self::evaluate`] with derivatives for problems without viscous
    /// friction, fused into one pass with bounds-check-free row access; also
    /// stores the inverse slacks `1/(τ̄ − τ)`, `1/(τ − τ̲)`, `1/(q̇max² − kv(x+y))`
    /// (0 where there is no velocity row) of every (segment, joint) in `inv`
    /// (length 3·N·ndof) for [`Self::max_step_cached`]. Same value and
    /// derivatives as `evaluate` up to round-off. Viscous problems, more
    /// than 8 joints or N < 2 fall back to `evaluate` (then `inv` is unused:
    /// `max_step_cached` falls back to `max_step` under the same condition).
    pub(crate) fn evaluate_fused(&self, b: &[f64], w: Weights, g: &mut [f64], d: &mut [f64], o: &mut [f64], inv: &mut [f64]) -> Option<f64> {
        if !self.fused_ok() {
            return self.evaluate(b, w, Some((g, d, o)));
        }
        match self.ndof {
            1 => self.fused_kernel::<1>(b, w, g, d, o, inv),
            2 => self.fused_kernel::<2>(b, w, g, d, o, inv),
            3 => self.fused_kernel::<3>(b, w, g, d, o, inv),
            4 => self.fused_kernel::<4>(b, w, g, d, o, inv),
            5 => self.fused_kernel::<5>(b, w, g, d, o, inv),
            6 => self.fused_kernel::<6>(b, w, g, d, o, inv),
            7 => self.fused_kernel::<7>(b, w, g, d, o, inv),
            _ => self.fused_kernel::<8>(b, w, g, d, o, inv),
        }
    }

    /// Whether the fused kernels apply: no viscous friction, 1 ≤ ndof ≤ 8,
    /// N ≥ 2 (otherwise `evaluate` / `max_step` are used).
    fn fused_ok(&self) -> bool {
        !self.viscous && (1..=8).contains(&self.ndof) && self.n >= 2
    }

    /// The kernel of [`Self::evaluate_fused`] for `D` = ndof joints (the
    /// joint loop unrolled, rows without bounds checks).
    fn fused_kernel<const D: usize>(&self, b: &[f64], w: Weights, g: &mut [f64], d: &mut [f64], o: &mut [f64], inv: &mut [f64]) -> Option<f64> {
        let n = self.n;
        let nd = D;
        if b.len() != n + 1 || b[1..n].iter().any(|x| !(*x > 0.0 && x.is_finite())) {
            return None;
        }
        let m = n - 1;
        let (g, d, o) = (&mut g[..m], &mut d[..m], &mut o[..m.saturating_sub(1)]);
        let inv = &mut inv[..3 * n * nd];
        let ds = self.ds;
        let (hi_b, lo_b, vm_b) = (&self.tau_max[..nd], &self.tau_min[..nd], &self.vmax2[..nd]);
        let mut f = w.tau * self.const_tau + w.vel * self.const_vel;
        let (mut log_t, mut log_v) = (0.0, 0.0);
        let (mut prod_t, mut prod_v) = (1.0f64, 1.0f64);
        // Carry of the previous segment's contribution to the current b_i,
        // and √b_i, 1/√b_i of the shared grid point.
        let (mut carry_g, mut carry_d) = (0.0, 0.0);
        let mut rx = b[0].max(0.0).sqrt();
        let mut irx = 1.0 / rx;
        let rows = self
            .alpha
            .chunks_exact(nd)
            .zip(self.beta.chunks_exact(nd))
            .zip(self.g.chunks_exact(nd))
            .zip(self.kv.chunks_exact(nd))
            .zip(inv.chunks_exact_mut(3 * nd));
        for (i, ((((al_r, be_r), g_r), kv_r), inv_r)) in rows.enumerate() {
            let (x, y) = (b[i], b[i + 1]);
            let fx = i >= 1;
            let fy = i + 1 < n;
            let ry = y.max(0.0).sqrt();
            let iry = 1.0 / ry;
            let s = rx + ry;
            if s.is_nan() || s <= 0.0 {
                return None;
            }
            let is = 1.0 / s;
            f += 2.0 * ds * is;
            let (mut gx, mut gy, mut hxx, mut hxy, mut hyy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            let is2 = ds * is * is;
            let is3 = is2 * is;
            // Free ends (b_0, b_N) may be 0: their terms are not used.
            if fx {
                let ix = irx * irx;
                gx -= is2 * irx;
                hxx += is3 * ix + 0.5 * is2 * ix * irx;
            }
            if fy {
                let iy = iry * iry;
                gy -= is2 * iry;
                hyy += is3 * iy + 0.5 * is2 * iy * iry;
            }
            if fx && fy {
                hxy += is3 * irx * iry;
            }
            rx = ry;
            irx = iry;
            let xy = x + y;
            // Per segment: the slack products (range-checked once), the
            // velocity terms' Σ r and Σ r² (r = kv/sv; their gradient and
            // Hessian entries are the same for x and y), and one feasibility
            // flag instead of a branch per row.
            let (mut seg_t, mut seg_v) = (1.0f64, 1.0f64);
            let (mut vr, mut vr2) = (0.0, 0.0);
            let mut ok = true;
            for j in 0..nd {
                let (al, be) = (al_r[j], be_r[j]);
                let tau = al * x + be * y + g_r[j];
                let sh = hi_b[j] - tau;
                let sl = tau - lo_b[j];
                let pt = sh * sl;
                let kv = kv_r[j];
                // One division for the three inverse slacks (sv = 1 without a velocity row).
                let sv = if kv != 0.0 { vm_b[j] - kv * xy } else { 1.0 };
                ok &= (sh > 0.0) & (sl > 0.0) & (sv > 0.0);
                seg_t *= pt;
                seg_v *= sv;
                let q = 1.0 / (pt * sv);
                let ipt = sv * q;
                let (ih, il) = (sl * ipt, sh * ipt);
                let isv = if kv != 0.0 { pt * q } else { 0.0 };
                inv_r[3 * j] = ih;
                inv_r[3 * j + 1] = il;
                inv_r[3 * j + 2] = isv;
                let d1 = w.tau * (ih - il);
                let d2 = w.tau * (ih * ih + il * il);
                let d2a = d2 * al;
                gx += d1 * al;
                gy += d1 * be;
                hxx += d2a * al;
                hxy += d2a * be;
                hyy += d2 * be * be;
                let r = kv * isv;
                vr += r;
                vr2 += r * r;
            }
            if !ok {
                return None;
            }
            // Slack products: fold into the logarithm only near under/overflow
            // (a product of ≤ 8 factors that underflowed to 0 or subnormal is
            // re-summed as logarithms, giving −∞ exactly when a factor is 0).
            if (1e-150..1e150).contains(&seg_t) {
                prod_t *= seg_t;
                if !(1e-150..1e150).contains(&prod_t) {
                    log_t += prod_t.ln();
                    prod_t = 1.0;
                }
            } else {
                for j in 0..nd {
                    let tau = al_r[j] * x + be_r[j] * y + g_r[j];
                    log_t += ((hi_b[j] - tau) * (tau - lo_b[j])).ln();
                }
            }
            if (1e-150..1e150).contains(&seg_v) {
                prod_v *= seg_v;
                if !(1e-150..1e150).contains(&prod_v) {
                    log_v += prod_v.ln();
                    prod_v = 1.0;
                }
            } else {
                for j in 0..nd {
                    if kv_r[j] != 0.0 {
                        log_v += (vm_b[j] - kv_r[j] * xy).ln();
                    }
                }
            }
            let (d1, d2) = (w.vel * vr, w.vel * vr2);
            gx += d1;
            gy += d1;
            hxx += d2;
            hxy += d2;
            hyy += d2;
            // Free variable b_k sits at index k − 1.
            if fx {
                g[i - 1] = carry_g + gx;
                d[i - 1] = carry_d + hxx;
            }
            if fy {
                carry_g = gy;
                carry_d = hyy;
            }
            if fx && fy {
                o[i - 1] = hxy;
            }
        }
        log_t += prod_t.ln();
        log_v += prod_v.ln();
        f -= w.tau * log_t + w.vel * log_v;
        f.is_finite().then_some(f)
    }

    /// [`Self::max_step`] from the inverse slacks stored by
    /// [`Self::evaluate_fused`] at `b` (problems without viscous friction).
    pub(crate) fn max_step_cached(&self, b: &[f64], dir: &[f64], cap: f64, inv: &[f64]) -> f64 {
        if !self.fused_ok() {
            return self.max_step(b, dir, cap);
        }
        match self.ndof {
            1 => self.max_step_kernel::<1>(b, dir, cap, inv),
            2 => self.max_step_kernel::<2>(b, dir, cap, inv),
            3 => self.max_step_kernel::<3>(b, dir, cap, inv),
            4 => self.max_step_kernel::<4>(b, dir, cap, inv),
            5 => self.max_step_kernel::<5>(b, dir, cap, inv),
            6 => self.max_step_kernel::<6>(b, dir, cap, inv),
            7 => self.max_step_kernel::<7>(b, dir, cap, inv),
            _ => self.max_step_kernel::<8>(b, dir, cap, inv),
        }
    }

    fn max_step_kernel<const D: usize>(&self, b: &[f64], dir: &[f64], cap: f64, inv: &[f64]) -> f64 {
        let n = self.n;
        let nd = D;
        let mut t = f64::INFINITY;
        for (bk, dk) in b[1..n].iter().zip(dir) {
            if *dk < 0.0 {
                t = t.min(bk / -dk);
            }
        }
        // Largest rate/slack over all rows: the step bound is its inverse.
        let (mut r1, mut r2, mut r3) = (0.0f64, 0.0f64, 0.0f64);
        let rows = self.alpha.chunks_exact(nd).zip(self.beta.chunks_exact(nd)).zip(self.kv.chunks_exact(nd)).zip(inv.chunks_exact(3 * nd));
        for (i, (((al_r, be_r), kv_r), inv_r)) in rows.enumerate() {
            let dx = if i >= 1 { dir[i - 1] } else { 0.0 };
            let dy = if i + 1 < n { dir[i] } else { 0.0 };
            let dxy = dx + dy;
            for j in 0..nd {
                let dt = al_r[j] * dx + be_r[j] * dy;
                let (a, c, e) = (dt * inv_r[3 * j], -dt * inv_r[3 * j + 1], -kv_r[j] * dxy * inv_r[3 * j + 2]);
                if a > r1 {
                    r1 = a;
                }
                if c > r2 {
                    r2 = c;
                }
                if e > r3 {
                    r3 = e;
                }
            }
        }
        let r = if r1 > r2 { r1 } else { r2 };
        let r = if r3 > r { r3 } else { r };
        if r > 0.0 {
            t = t.min(1.0 / r);
        }
        if t > cap { cap } else { 0.99 * t }
    }

    /// The largest step δ ≤ `cap` such that `b + δ·dir` (dir over the free
    /// variables) keeps every linear constraint and every b_i strictly
    /// satisfied, times 0.99 when it binds. Viscous terms are left to the
    /// line search's feasibility check.
    #[allow(clippy::needless_range_loop)] // indices tie b, dir and the coefficients together
    pub fn max_step(&self, b: &[f64], dir: &[f64], cap: f64) -> f64 {
        let n = self.n;
        let d = |k: usize| if k >= 1 && k < n { dir[k - 1] } else { 0.0 };
        let mut t = f64::INFINITY;
        let mut limit = |slack: f64, rate: f64| {
            if rate < 0.0 {
                t = t.min(slack / -rate);
            }
        };
        for k in 1..n {
            limit(b[k], d(k));
        }
        for i in 0..n {
            let (x, y, dx, dy) = (b[i], b[i + 1], d(i), d(i + 1));
            for j in 0..self.ndof {
                let k = i * self.ndof + j;
                let (al, be) = (self.alpha[k], self.beta[k]);
                let mut tau = al * x + be * y + self.g[k];
                if self.viscous {
                    tau += self.v[k] * (0.5 * (x + y)).max(0.0).sqrt();
                }
                let dt = al * dx + be * dy;
                limit(self.tau_max[j] - tau, -dt);
                limit(tau - self.tau_min[j], dt);
                if self.kv[k] != 0.0 {
                    limit(self.vmax2[j] - self.kv[k] * (x + y), -self.kv[k] * (dx + dy));
                }
            }
        }
        if t > cap { cap } else { 0.99 * t }
    }
}
