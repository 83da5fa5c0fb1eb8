//! A tiny exact solver for linear programs in two variables.
//!
//! The reachability passes (TOPP-RA, and the feasible start of the barrier
//! method) only ever ask two questions of a polygon
//! `P = {(x, y) : a_k x + b_k y ≤ h_k}`: *what is its shadow on the x-axis*
//! (the interval of x for which some y exists) and *which y are allowed at a
//! given x*. The first is answered exactly by Fourier–Motzkin elimination of
//! `y` (every pair of a lower and an upper bound on `y` gives one bound on
//! `x`), the second by intersecting half-lines. A general 2-D LP
//! ([`maximize`]) reduces to a shadow after rotating the objective onto the
//! x-axis.
//!
//! Cost is O(m_lo · m_up) for m_lo lower and m_up upper bounds on y: a few
//! hundred flops for the ≤ 3·ndof constraints of one path segment.

/// The half-plane `a·x + b·y ≤ h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    /// Coefficient of x.
    pub a: f64,
    /// Coefficient of y.
    pub b: f64,
    /// Right-hand side.
    pub h: f64,
}

impl HalfPlane {
    /// `a·x + b·y ≤ h`.
    pub const fn new(a: f64, b: f64, h: f64) -> Self {
        Self { a, b, h }
    }

    /// `|a| + |b|`, the scale of the tolerance tests (1 for a zero or
    /// non-finite normal). The tests below are those of the half-plane
    /// scaled to |a| + |b| = 1, written without the divisions.
    fn scale(&self) -> f64 {
        let n = self.a.abs() + self.b.abs();
        if n > 0.0 && n.is_finite() { n } else { 1.0 }
    }

    /// `a·x + b·y − h` (≤ 0 inside).
    pub fn value(&self, x: f64, y: f64) -> f64 {
        self.a * x + self.b * y - self.h
    }
}

/// A closed interval `[lo, hi]` (bounds may be infinite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// Whether `lo ≤ hi` (no NaN).
    pub fn is_empty(&self) -> bool {
        self.lo.partial_cmp(&self.hi) == Some(std::cmp::Ordering::Greater) || self.lo.is_nan() || self.hi.is_nan()
    }

    /// Whether `v` lies in the interval, with an absolute slack `tol`.
    pub fn contains(&self, v: f64, tol: f64) -> bool {
        v >= self.lo - tol && v <= self.hi + tol
    }
}

/// Relative tolerance for "0 ≤ rhs" tests on normalised half-planes.
const TOL: f64 = 1e-12;

/// `coef·x ≤ rhs` into (lo, hi), for a constraint of tolerance scale
/// `scale`; `false` if it is infeasible for every x.
#[inline(always)]
fn push_bound(lo: &mut f64, hi: &mut f64, coef: f64, rhs: f64, scale: f64) -> bool {
    if coef > TOL * scale {
        let v = rhs / coef;
        if v < *hi {
            *hi = v;
        }
    } else if coef < -TOL * scale {
        let v = rhs / coef;
        if v > *lo {
            *lo = v;
        }
    } else {
        return rhs >= -TOL * scale.max(rhs.abs());
    }
    true
}

/// The shadow of the polygon on the x-axis: `{x : ∃ y, (x, y) ∈ P}`, exactly,
/// by Fourier–Motzkin elimination of y. `None` if the polygon is empty.
///
/// ```
/// use rpar_optim_logbarrier::lp2::{HalfPlane, project_x};
/// // The triangle x ≥ 0, y ≥ 0, x + y ≤ 1.
/// let p = [HalfPlane::new(-1.0, 0.0, 0.0), HalfPlane::new(0.0, -1.0, 0.0), HalfPlane::new(1.0, 1.0, 1.0)];
/// let s = project_x(&p).unwrap();
/// assert_eq!((s.lo, s.hi), (0.0, 1.0));
/// ```
pub fn project_x(planes: &[HalfPlane]) -> Option<Interval> {
    const CAP: usize = 32;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    // Split by the sign of b (relative to |a| + |b|), keeping each plane's scale.
    let zero = (HalfPlane::new(0.0, 0.0, 0.0), 0.0);
    let mut ups = [zero; CAP];
    let mut los = [zero; CAP];
    let (mut nu, mut nl) = (0usize, 0usize);
    let mut spill: Vec<(HalfPlane, f64)> = Vec::new(); // only for > CAP planes of one sign
    let mut spill_lo: Vec<(HalfPlane, f64)> = Vec::new();
    for p in planes {
        if !(p.a.is_finite() && p.b.is_finite()) || p.h.is_nan() {
            return None;
        }
        let s = p.scale();
        if p.b > TOL * s {
            if nu < CAP {
                ups[nu] = (*p, s);
                nu += 1;
            } else {
                spill.push((*p, s));
            }
        } else if p.b < -TOL * s {
            if nl < CAP {
                los[nl] = (*p, s);
                nl += 1;
            } else {
                spill_lo.push((*p, s));
            }
        } else if !push_bound(&mut lo, &mut hi, p.a, p.h, s) {
            return None;
        }
    }
    for (u, su) in ups[..nu].iter().chain(&spill) {
        for (l, sl) in los[..nl].iter().chain(&spill_lo) {
            // u.b > 0, l.b < 0: (u.b·l.a − l.b·u.a) x ≤ u.b·l.h − l.b·u.h
            let coef = u.b * l.a - l.b * u.a;
            let rhs = u.b * l.h - l.b * u.h;
            if !push_bound(&mut lo, &mut hi, coef, rhs, su * sl) {
                return None;
            }
        }
    }
    let iv = Interval::new(lo, hi);
    (!iv.is_empty()).then_some(iv)
}

/// The allowed y at a given x: `{y : (x, y) ∈ P}`. `None` if empty (or if
/// `x` is outside the shadow). Bounds that cross by round-off (≤ 1e-9
/// relative) are snapped to their midpoint.
pub fn y_range(planes: &[HalfPlane], x: f64) -> Option<Interval> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for p in planes {
        // b·y ≤ h − a·x
        let ax = p.a * x;
        if !push_bound(&mut lo, &mut hi, p.b, p.h - ax, p.scale() + ax.abs()) {
            return None;
        }
    }
    let iv = Interval::new(lo, hi);
    // At a vertex the two bounds may cross by round-off: snap them.
    if iv.lo > iv.hi && iv.lo - iv.hi <= 1e-9 * (1.0 + iv.lo.abs() + iv.hi.abs()) {
        let mid = 0.5 * (iv.lo + iv.hi);
        return Some(Interval::new(mid, mid));
    }
    (!iv.is_empty()).then_some(iv)
}

/// The result of a 2-D LP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lp2 {
    /// An optimal point and the objective value there.
    Optimal {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// c·(x, y).
        value: f64,
    },
    /// The objective is unbounded above on the polygon.
    Unbounded,
    /// The polygon is empty.
    Infeasible,
}

/// Maximises `c·(x, y)` over the polygon, exactly (up to round-off).
///
/// The objective direction is rotated onto the first axis, the polygon's
/// shadow on it gives the optimal value, and any allowed point on the
/// optimal line is returned.
///
/// ```
/// use rpar_optim_logbarrier::lp2::{HalfPlane, Lp2, maximize};
/// let p = [HalfPlane::new(-1.0, 0.0, 0.0), HalfPlane::new(0.0, -1.0, 0.0), HalfPlane::new(1.0, 2.0, 4.0), HalfPlane::new(3.0, 1.0, 6.0)];
/// let Lp2::Optimal { x, y, value } = maximize([1.0, 1.0], &p) else { panic!() };
/// assert!((x - 1.6).abs() < 1e-12 && (y - 1.2).abs() < 1e-12 && (value - 2.8).abs() < 1e-12);
/// ```
pub fn maximize(c: [f64; 2], planes: &[HalfPlane]) -> Lp2 {
    let n = c[0].hypot(c[1]);
    if !(n.is_finite()) {
        return Lp2::Infeasible;
    }
    // Basis: e = c/|c| (u-axis), f = e rotated by +90° (w-axis); z = u e + w f.
    let (ex, ey) = if n > 0.0 { (c[0] / n, c[1] / n) } else { (1.0, 0.0) };
    let (fx, fy) = (-ey, ex);
    let rotated: Vec<HalfPlane> = planes
        .iter()
        .map(|p| HalfPlane::new(p.a * ex + p.b * ey, p.a * fx + p.b * fy, p.h))
        .collect();
    let Some(shadow) = project_x(&rotated) else {
        return Lp2::Infeasible;
    };
    let u = if n > 0.0 || shadow.hi.is_finite() { shadow.hi } else { shadow.lo };
    if !u.is_finite() {
        return Lp2::Unbounded;
    }
    let Some(wr) = y_range(&rotated, u) else {
        return Lp2::Infeasible;
    };
    let w = match (wr.lo.is_finite(), wr.hi.is_finite()) {
        (true, true) => 0.5 * (wr.lo + wr.hi),
        (true, false) => wr.lo,
        (false, true) => wr.hi,
        (false, false) => 0.0,
    };
    let (x, y) = (u * ex + w * fx, u * ey + w * fy);
    Lp2::Optimal { x, y, value: c[0] * x + c[1] * y }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every pairwise vertex, keep the feasible best.
    fn brute(c: [f64; 2], p: &[HalfPlane]) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let det = p[i].a * p[j].b - p[i].b * p[j].a;
                if det.abs() < 1e-12 {
                    continue;
                }
                let x = (p[i].h * p[j].b - p[i].b * p[j].h) / det;
                let y = (p[i].a * p[j].h - p[i].h * p[j].a) / det;
                if p.iter().all(|q| q.value(x, y) <= 1e-9) {
                    let v = c[0] * x + c[1] * y;
                    best = Some(best.map_or(v, |b: f64| b.max(v)));
                }
            }
        }
        best
    }

    #[test]
    fn matches_vertex_enumeration_on_random_bounded_polygons() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..300 {
            // A box keeps it bounded; random cuts through it.
            let mut p = vec![
                HalfPlane::new(1.0, 0.0, 3.0),
                HalfPlane::new(-1.0, 0.0, 3.0),
                HalfPlane::new(0.0, 1.0, 3.0),
                HalfPlane::new(0.0, -1.0, 3.0),
            ];
            for _ in 0..6 {
                p.push(HalfPlane::new(rnd(), rnd(), rnd() + 0.5));
            }
            let c = [rnd(), rnd()];
            match (maximize(c, &p), brute(c, &p)) {
                (Lp2::Optimal { x, y, value }, Some(b)) => {
                    assert!((value - b).abs() < 1e-9, "{value} vs {b}");
                    assert!(p.iter().all(|q| q.value(x, y) <= 1e-9));
                }
                (Lp2::Infeasible, None) => {}
                (r, b) => panic!("mismatch {r:?} vs {b:?}"),
            }
        }
    }

    #[test]
    fn the_shadow_is_the_x_range_of_the_vertices() {
        let mut seed = 99u64;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut some, mut none) = (0, 0);
        for _ in 0..3000 {
            let mut p = vec![HalfPlane::new(1.0, 0.0, 3.0), HalfPlane::new(-1.0, 0.0, 3.0), HalfPlane::new(0.0, 1.0, 3.0), HalfPlane::new(0.0, -1.0, 3.0)];
            for _ in 0..(4 + (rnd().abs() * 36.0) as usize) {
                p.push(HalfPlane::new(rnd(), rnd(), rnd() + 0.4));
            }
            match (project_x(&p), brute([1.0, 0.0], &p), brute([-1.0, 0.0], &p)) {
                (Some(iv), Some(hi), Some(lo)) => {
                    assert!((iv.hi - hi).abs() < 1e-9 && (iv.lo + lo).abs() < 1e-9, "{iv:?} vs [{}, {hi}]", -lo);
                    some += 1;
                }
                (None, None, None) => none += 1,
                (r, hi, lo) => panic!("mismatch {r:?} vs {lo:?} {hi:?}"),
            }
        }
        assert!(some > 300 && none > 300, "{some} non-empty, {none} empty");
    }

    #[test]
    fn detects_empty_and_unbounded() {
        let empty = [HalfPlane::new(1.0, 0.0, -1.0), HalfPlane::new(-1.0, 0.0, -1.0)];
        assert_eq!(project_x(&empty), None);
        assert_eq!(maximize([1.0, 0.0], &empty), Lp2::Infeasible);
        let half = [HalfPlane::new(-1.0, 0.0, 0.0)];
        assert_eq!(maximize([1.0, 0.0], &half), Lp2::Unbounded);
        let r = y_range(&[HalfPlane::new(1.0, 1.0, 2.0), HalfPlane::new(0.0, -1.0, 0.0)], 0.5).expect("non-empty");
        assert!((r.hi - 1.5).abs() < 1e-15 && r.lo == 0.0);
    }
}
