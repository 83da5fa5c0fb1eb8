//! The curve model of a traced demonstration (§5.3.2): noisy, unevenly
//! sampled probe positions → a smooth parametric curve, its auxiliary index
//! (eq. 5.3) and its even re-parameterisation (eq. 5.4).
//!
//! The thesis trained a neural network; this module fits a robust
//! least-squares cubic B-spline instead, in four steps:
//!
//! 1. **Pauses.** Consecutive samples closer than
//!    [`CurveModelOptions::min_separation`] (a hand at rest, a tracker
//!    repeating its last pose) are merged into the first of the run.
//! 2. **Initial parameter.** A running coordinate-wise median (robust to
//!    outliers) smooths the trace; the normalised cumulative chord length of
//!    the smoothed trace (eq. 5.3) is the initial parameter `u_i ∈ [0, 1]`,
//!    and samples farther than five median residuals from it start with weight 0.
//! 3. **Fit, correct, reweight** (iterated). Weighted least squares on a
//!    clamped uniform cubic B-spline ([`crate::bspline`]); *parameter
//!    correction*: each sample's `u_i` is replaced by its foot point on the
//!    current curve (Newton on `(c(u) − x)·c'(u) = 0`, the end polynomials
//!    extended past `[0, 1]`), then the `u_i` of the inliers are
//!    re-normalised to span `[0, 1]`, so the parameter becomes geometric
//!    (pauses and uneven hand speed stop mattering); *robust weights*:
//!    from the orthogonal residuals `r_i`, scale `σ̂ = median(r)/1.1774` (the
//!    median of a 2-D isotropic normal residual is 1.1774σ), Huber weights
//!    (`k = 1.345 σ̂`) during the coarse stage, then Tukey's bisquare
//!    (`c = 4.685 σ̂`), which gives gross outliers weight zero.
//! 4. **Knot count.** The number of interior knots `K` is chosen by
//!    generalised cross-validation, `GCV(K) = n_w·RSS_w / (n_w − df)²`
//!    (`n_w = Σ w_i`, `RSS_w = Σ w_i r_i²`, `df` the trace of the hat matrix),
//!    over a ladder of candidates from coarse to fine, each continuing from
//!    the previous one's parameters and weights; the search stops after
//!    three candidates without improvement. The best `K` is then iterated to
//!    convergence. [`KnotChoice::Fixed`] skips the search.
//!
//! 5. **End points.** The curve is trimmed to the start and end of the
//!    demonstration, estimated by a local quadratic fit of along-track
//!    position against time index over the first and last eighth of the
//!    inlier samples (at least 12, at most 120).
//!
//! The result is a [`SplinePath`] in the B-spline parameter `s = u ∈ [0, 1]`
//! (approximately, not exactly, proportional to arc length); eq. 5.4's even
//! re-parameterisation is [`CurveModel::reparameterised`].

use nalgebra::{Matrix3, Point3, Vector3};
use rpar_sdk::{GeometricPath, InterpError};

use crate::arc_length::ArcTable;
use crate::bspline::{fit_lsq, UniformBasis};
use crate::piecewise::PiecewiseCubic;
use crate::spline_path::{Scheme, SplinePath};
use crate::stamps;

/// Scheme name in errors.
const SCHEME: &str = "curve-model";
/// Fewest samples (after removing duplicates) a curve model needs.
pub const MIN_SAMPLES: usize = 8;

/// Candidate interior-knot counts, coarse to fine.
const KNOT_LADDER: [usize; 18] = [2, 3, 4, 5, 6, 8, 10, 12, 15, 18, 22, 27, 33, 40, 48, 58, 70, 85];

/// How the number of interior knots is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnotChoice {
    /// Generalised cross-validation over the candidates in `[min, max]`.
    Gcv {
        /// Fewest interior knots tried.
        min: usize,
        /// Most interior knots tried (also limited to `n/6 − 4` for `n` samples).
        max: usize,
    },
    /// Exactly this many interior knots.
    Fixed(usize),
}

/// Robust loss for the reweighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobustLoss {
    /// Plain least squares (initial outlier rejection still applies).
    None,
    /// Huber (`k = 1.345 σ̂`) throughout.
    Huber,
    /// Huber in the coarse stage, then Tukey's bisquare (`c = 4.685 σ̂`).
    Tukey,
}

/// Options of [`CurveModel::fit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveModelOptions {
    /// Consecutive samples closer than this (m) are duplicates (default 0.2 mm).
    pub min_separation: f64,
    /// Half-width of the running median of step 2 (default 4 samples).
    pub median_half_window: usize,
    /// Knot-count choice (default GCV over 2..=85).
    pub knots: KnotChoice,
    /// Robust loss (default Tukey).
    pub robust: RobustLoss,
    /// Fit–correct–reweight iterations at the chosen knot count (default 10).
    pub iterations: usize,
    /// Floor of the robust noise scale σ̂ (m, default 0.1 mm): below the
    /// tracker's resolution, residuals are model error, not noise, and must
    /// not be rejected as outliers.
    pub min_noise: f64,
}

impl Default for CurveModelOptions {
    fn default() -> Self {
        Self {
            min_separation: 2e-4,
            median_half_window: 4,
            knots: KnotChoice::Gcv { min: 2, max: 85 },
            robust: RobustLoss::Tukey,
            iterations: 10,
            min_noise: 1e-4,
        }
    }
}

/// A parameterised point of an output curve: eq. 5.2 `P_i(i, a_i, p_i)` or
/// eq. 5.4 `P_j(t_j, a_j, p_j)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Index `i` (or `t_j = j`).
    pub index: usize,
    /// Auxiliary index `a` ∈ [0, 1]: normalised cumulative length.
    pub a: f64,
    /// The curve parameter `s` of the point.
    pub s: f64,
    /// Position (m, base frame).
    pub p: Point3<f64>,
}

/// A fitted curve model (see the module docs).
#[derive(Clone, Debug)]
pub struct CurveModel {
    path: SplinePath,
    interior_knots: usize,
    samples: Vec<Point3<f64>>,
    params: Vec<f64>,
    weights: Vec<f64>,
    duplicates_removed: usize,
    sigma: f64,
    gcv: Vec<(usize, f64)>,
}

#[derive(Clone)]
struct State {
    u: Vec<f64>,
    w: Vec<f64>,
    sigma: f64,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

fn arr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Foot point of `x` on `poly` from the guess `u` (Newton). The end
/// polynomials are extended beyond `[0, 1]` (to at most ±0.5), so samples past
/// an end get parameters outside the domain and the re-normalisation of step
/// 3 lets the curve grow to cover them; clamping instead would pile them up at
/// the end and freeze a retracted end in place.
fn project(poly: &PiecewiseCubic<3>, x: &Vector3<f64>, mut u: f64) -> (f64, f64) {
    let dist = |u: f64| (v3(poly.eval_extended(u)[0]) - x).norm();
    let mut best = dist(u);
    for _ in 0..8 {
        let e = poly.eval_extended(u);
        let (p, d1, d2) = (v3(e[0]), v3(e[1]), v3(e[2]));
        let r = p - x;
        let g = r.dot(&d1);
        let mut h = d1.norm_squared() + r.dot(&d2);
        if !(h > 0.0) {
            h = d1.norm_squared();
        }
        if !(h > 0.0) {
            break;
        }
        let next = (u - g / h).clamp(-0.5, 1.5);
        let dn = dist(next);
        if !(dn <= best) {
            break;
        }
        let step = (next - u).abs();
        u = next;
        best = dn;
        if step < 1e-13 {
            break;
        }
    }
    (u, best)
}

impl CurveModel {
    /// Fits the curve model to a traced sequence of probe positions (m).
    ///
    /// Errors: fewer than [`MIN_SAMPLES`] samples (after merging duplicates),
    /// a non-finite sample, or a trace that does not move.
    pub fn fit(samples: &[Point3<f64>], options: &CurveModelOptions) -> Result<Self, InterpError> {
        stamps::validate_points(samples, SCHEME, MIN_SAMPLES)?;
        // Step 1: merge pauses.
        let mut xs: Vec<Point3<f64>> = Vec::with_capacity(samples.len());
        for p in samples {
            match xs.last() {
                Some(last) if (p - last).norm() < options.min_separation.max(0.0) => {}
                _ => xs.push(*p),
            }
        }
        let duplicates_removed = samples.len() - xs.len();
        if xs.len() < MIN_SAMPLES {
            return Err(if xs.len() == 1 {
                InterpError::CoincidentPoints { index: 0 }
            } else {
                InterpError::TooFewPoints {
                    scheme: SCHEME,
                    needed: MIN_SAMPLES,
                    got: xs.len(),
                }
            });
        }
        let n = xs.len();
        let x: Vec<[f64; 3]> = xs.iter().map(arr).collect();

        // Step 2: running median, initial parameter and weights.
        let hw = options.median_half_window;
        let smooth: Vec<Point3<f64>> = (0..n)
            .map(|i| {
                // Symmetric window, shrinking at the ends (an asymmetric one
                // would pull the end samples inwards and flag them).
                let h = hw.min(i).min(n - 1 - i);
                let (lo, hi) = (i - h, i + h + 1);
                let mut c = [0.0; 3];
                for (d, cd) in c.iter_mut().enumerate() {
                    let mut v: Vec<f64> = x[lo..hi].iter().map(|p| p[d]).collect();
                    *cd = median(&mut v);
                }
                Point3::new(c[0], c[1], c[2])
            })
            .collect();
        let d: Vec<f64> = stamps::chord_lengths(&smooth);
        let total: f64 = d.iter().sum();
        if !(total > 0.0) {
            return Err(InterpError::CoincidentPoints { index: 0 });
        }
        let mut u = Vec::with_capacity(n);
        let mut acc = 0.0;
        u.push(0.0);
        for di in &d {
            acc += di;
            u.push(acc / total);
        }
        let r0: Vec<f64> = xs.iter().zip(&smooth).map(|(a, b)| (a - b).norm()).collect();
        let med0 = median(&mut r0.clone());
        let w: Vec<f64> = r0
            .iter()
            .map(|&r| if r <= 5.0 * med0.max(options.min_noise) { 1.0 } else { 0.0 })
            .collect();
        let mut state = State { u, w, sigma: med0 };

        let n_max = (n / 6).saturating_sub(4).max(1);
        let (k_lo, k_hi) = match options.knots {
            KnotChoice::Gcv { min, max } => (min.max(1), max.min(n_max).max(min.max(1))),
            KnotChoice::Fixed(k) => (k.max(1), k.max(1)),
        };
        let coarse_loss = match options.robust {
            RobustLoss::None => RobustLoss::None,
            _ => RobustLoss::Huber,
        };

        // Coarse stage: a stiff curve to make the parameter geometric.
        let k0 = k_lo.min(4);
        for _ in 0..6 {
            iterate(&UniformBasis::new(k0), &x, &mut state, coarse_loss, options.min_noise)?;
        }

        // Knot-count search by GCV (step 4).
        let mut gcv = Vec::new();
        let chosen = if k_lo == k_hi {
            k_lo
        } else {
            let ladder: Vec<usize> = std::iter::once(k_lo)
                .chain(KNOT_LADDER.iter().copied().filter(|&k| k > k_lo && k < k_hi))
                .chain(std::iter::once(k_hi))
                .collect();
            let mut best: Option<(usize, f64, State)> = None;
            let mut worse = 0;
            for &k in &ladder {
                let basis = UniformBasis::new(k);
                for _ in 0..3 {
                    iterate(&basis, &x, &mut state, options.robust, options.min_noise)?;
                }
                let score = gcv_score(&basis, &x, &state)?;
                gcv.push((k, score));
                match &best {
                    Some((_, b, _)) if score >= *b => {
                        worse += 1;
                        if worse >= 3 {
                            break;
                        }
                    }
                    _ => {
                        best = Some((k, score, state.clone()));
                        worse = 0;
                    }
                }
            }
            match best {
                Some((k, _, s)) => {
                    state = s;
                    k
                }
                None => k_lo,
            }
        };

        let basis = UniformBasis::new(chosen);
        for _ in 0..options.iterations.max(1) {
            iterate(&basis, &x, &mut state, options.robust, options.min_noise)?;
        }
        let fit = fit_lsq(&basis, &state.u, &x, &state.w).ok_or(InterpError::CoincidentPoints { index: 0 })?;
        let poly = basis
            .to_piecewise(&fit.ctrl)
            .ok_or(InterpError::Unsupported("a degenerate B-spline"))?;
        // Step 5: end points.
        let (u0, u1) = end_params(&poly, &state);
        let poly = poly.restrict(u0, u1).unwrap_or(poly);
        for ui in state.u.iter_mut() {
            *ui = ((*ui - u0) / (u1 - u0)).clamp(0.0, 1.0);
        }
        Ok(Self {
            path: SplinePath::new(Scheme::SmoothingBSpline, poly),
            interior_knots: chosen,
            samples: xs,
            params: state.u,
            weights: state.w,
            duplicates_removed,
            sigma: state.sigma,
            gcv,
        })
    }

    /// The fitted curve, `s ∈ [0, 1]` its B-spline parameter.
    pub fn path(&self) -> &SplinePath {
        &self.path
    }

    /// The fitted curve, by value.
    pub fn into_path(self) -> SplinePath {
        self.path
    }

    /// Number of interior knots used.
    pub fn interior_knots(&self) -> usize {
        self.interior_knots
    }

    /// The GCV score of each knot count tried, in order (empty for a fixed count).
    pub fn gcv_scores(&self) -> &[(usize, f64)] {
        &self.gcv
    }

    /// The samples after merging duplicates.
    pub fn samples(&self) -> &[Point3<f64>] {
        &self.samples
    }

    /// Number of samples merged as duplicates (pauses).
    pub fn duplicates_removed(&self) -> usize {
        self.duplicates_removed
    }

    /// Final curve parameter (foot point) of each kept sample.
    pub fn sample_params(&self) -> &[f64] {
        &self.params
    }

    /// Final robust weight of each kept sample (0 = rejected as outlier).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Number of samples with weight zero.
    pub fn outliers(&self) -> usize {
        self.weights.iter().filter(|w| **w == 0.0).count()
    }

    /// Robust estimate of the tracking noise σ (m, per coordinate of the
    /// normal plane) from the final residuals.
    pub fn noise_sigma(&self) -> f64 {
        self.sigma
    }

    /// The output curve as `n_l + 1` points evenly spaced in the curve
    /// parameter, with the auxiliary index a_i of eq. 5.3 (eq. 5.2).
    pub fn output_curve(&self, n_l: usize) -> Vec<CurvePoint> {
        let n_l = n_l.max(1);
        let pts: Vec<(f64, Point3<f64>)> = (0..=n_l)
            .map(|i| {
                let s = i as f64 / n_l as f64;
                (s, self.path.position(s))
            })
            .collect();
        let d: Vec<f64> = pts.windows(2).map(|w| (w[1].1 - w[0].1).norm()).collect();
        let total: f64 = d.iter().sum();
        let mut acc = 0.0;
        pts.iter()
            .enumerate()
            .map(|(i, &(s, p))| {
                if i > 0 {
                    acc += d[i - 1];
                }
                let a = if total > 0.0 { acc / total } else { s };
                CurvePoint { index: i, a, s, p }
            })
            .collect()
    }

    /// The even re-parameterisation of eq. 5.4: `n_s + 1` points at equal
    /// arc length, `a_j = t_j / N_s`.
    pub fn reparameterised(&self, n_s: usize) -> Vec<CurvePoint> {
        let n_s = n_s.max(1);
        self.path
            .arc_length_samples(n_s)
            .into_iter()
            .enumerate()
            .map(|(j, s)| CurvePoint {
                index: j,
                a: j as f64 / n_s as f64,
                s,
                p: self.path.position(s),
            })
            .collect()
    }
}

/// One fit → parameter correction → reweighting pass.
fn iterate(
    basis: &UniformBasis,
    x: &[[f64; 3]],
    st: &mut State,
    loss: RobustLoss,
    min_noise: f64,
) -> Result<(), InterpError> {
    let fit = fit_lsq(basis, &st.u, x, &st.w).ok_or(InterpError::CoincidentPoints { index: 0 })?;
    let poly = basis
        .to_piecewise(&fit.ctrl)
        .ok_or(InterpError::Unsupported("a degenerate B-spline"))?;
    // Parameter correction: foot points.
    let mut r = Vec::with_capacity(x.len());
    for (xi, ui) in x.iter().zip(st.u.iter_mut()) {
        let (u, dist) = project(&poly, &v3(*xi), *ui);
        *ui = u;
        r.push(dist);
    }
    // Re-normalise the parameters of the weighted samples to [0, 1].
    let (lo, hi) = st
        .u
        .iter()
        .zip(&st.w)
        .filter(|(_, w)| **w > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (u, _)| (lo.min(*u), hi.max(*u)));
    if hi > lo {
        for ui in st.u.iter_mut() {
            *ui = ((*ui - lo) / (hi - lo)).clamp(0.0, 1.0);
        }
    }
    // Robust scale from the orthogonal residuals of the current inliers.
    let mut inl: Vec<f64> = r.iter().zip(&st.w).filter(|(_, w)| **w > 0.0).map(|(r, _)| *r).collect();
    let sigma = (median(&mut inl) / 1.1774).max(min_noise);
    st.sigma = sigma;
    if sigma > 0.0 {
        for (wi, ri) in st.w.iter_mut().zip(&r) {
            *wi = match loss {
                RobustLoss::None => *wi,
                RobustLoss::Huber => {
                    let k = 1.345 * sigma;
                    if *ri <= k { 1.0 } else { k / ri }
                }
                RobustLoss::Tukey => {
                    let c = 4.685 * sigma;
                    if *ri < c {
                        let q = 1.0 - (ri / c).powi(2);
                        q * q
                    } else {
                        0.0
                    }
                }
            };
        }
    }
    Ok(())
}

/// The curve parameters of the trace's start and end (step 5): the arc-length
/// positions `l_i` of the foot points of the first (last) `m` inlier samples
/// in time are regressed on the sample index by a quadratic (the hand
/// accelerates away from the start and decelerates into the end; a straight
/// line would be biased outwards), evaluated at the first (last) inlier.
/// Using the extreme foot points instead would extend each end by about 2σ
/// of along-track noise.
fn end_params(poly: &PiecewiseCubic<3>, st: &State) -> (f64, f64) {
    let table = ArcTable::new(poly);
    let total = table.total();
    let inliers: Vec<usize> = (0..st.u.len()).filter(|&i| st.w[i] > 0.0).collect();
    let m = (inliers.len() / 8).clamp(12, 120);
    if inliers.len() < 2 * m || !(total > 0.0) {
        return (0.0, 1.0);
    }
    let fit_at = |idx: &[usize], at: usize| -> f64 {
        // Weighted least squares l = c0 + c1 x + c2 x², x = (i − at)/m.
        let mut a = Matrix3::<f64>::zeros();
        let mut b = Vector3::<f64>::zeros();
        let mut mean = (0.0, 0.0);
        for &i in idx {
            let (w, x, y) = (st.w[i], (i as f64 - at as f64) / m as f64, table.length_at(poly, st.u[i]));
            let phi = Vector3::new(1.0, x, x * x);
            a += phi * phi.transpose() * w;
            b += phi * (w * y);
            mean = (mean.0 + w * y, mean.1 + w);
        }
        match a.cholesky() {
            Some(c) => c.solve(&b)[0],
            None => mean.0 / mean.1,
        }
    };
    let first = &inliers[..m];
    let last = &inliers[inliers.len() - m..];
    let l0 = fit_at(first, first[0]).clamp(0.0, total);
    let l1 = fit_at(last, last[m - 1]).clamp(0.0, total);
    if !(l1 - l0 > 0.5 * total) {
        return (0.0, 1.0);
    }
    (table.param_at(poly, l0), table.param_at(poly, l1))
}

/// GCV of the weighted fit with the current parameters and weights.
fn gcv_score(basis: &UniformBasis, x: &[[f64; 3]], st: &State) -> Result<f64, InterpError> {
    let fit = fit_lsq(basis, &st.u, x, &st.w).ok_or(InterpError::CoincidentPoints { index: 0 })?;
    let poly = basis
        .to_piecewise(&fit.ctrl)
        .ok_or(InterpError::Unsupported("a degenerate B-spline"))?;
    let mut rss = 0.0;
    let mut nw = 0.0;
    for ((xi, ui), wi) in x.iter().zip(&st.u).zip(&st.w) {
        if *wi <= 0.0 {
            continue;
        }
        let (_, dist) = project(&poly, &v3(*xi), *ui);
        rss += wi * dist * dist;
        nw += wi;
    }
    let denom = nw - fit.dof;
    Ok(if denom > 0.0 { nw * rss / (denom * denom) } else { f64::INFINITY })
}

impl GeometricPath for CurveModel {
    fn position(&self, s: f64) -> Point3<f64> {
        self.path.position(s)
    }
    fn d1(&self, s: f64) -> Vector3<f64> {
        self.path.d1(s)
    }
    fn d2(&self, s: f64) -> Vector3<f64> {
        self.path.d2(s)
    }
    fn arc_length(&self) -> f64 {
        self.path.arc_length()
    }
    fn arc_length_samples(&self, n: usize) -> Vec<f64> {
        self.path.arc_length_samples(n)
    }
    fn param_at_length(&self, length: f64) -> f64 {
        self.path.param_at_length(length)
    }
}
