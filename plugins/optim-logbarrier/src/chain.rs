//! Reachability on a chain of two-variable polygons.
//!
//! Both formulations of the discretised problem are chains: stage `i`
//! constrains only the pair `(x, y) = (b_i, b_{i+1})` by a polygon `P_i`
//! (torque and velocity bounds are linear in b once a_i = (b_{i+1} − b_i)/(2Δs)
//! is substituted). So the set of feasible b_i is an interval, and
//!
//! * the **backward controllable sets** `K_N = {b_N}`,
//!   `K_i = {x ≥ 0 : ∃ y ∈ K_{i+1}, (x, y) ∈ P_i}` are shadows of polygons
//!   ([`lp2::project_x`]);
//! * the **forward reachable sets** `R_0 = {b_0}`,
//!   `R_{i+1} = {y ∈ K_{i+1} : ∃ x ∈ R_i ∩ K_i, (x, y) ∈ P_i}` then are
//!   exactly the projections of the feasible set on each coordinate;
//! * a **greedy pass** picks the largest `y ∈ K_{i+1}` allowed from the
//!   chosen x, which always exists because x ∈ K_i.
//!
//! Each step is O(ndof²), the whole pass O(N·ndof²).

use crate::lp2::{self, HalfPlane, Interval};

/// Where a chain pass failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainFailure {
    /// Stage `i`'s polygon has no point with y in K_{i+1} (and x ≥ 0).
    Stage(usize),
    /// The prescribed b_0 is not in K_0 (it cannot be brought to b_N).
    Start,
}

fn push_interval_y(planes: &mut Vec<HalfPlane>, iv: Interval) {
    if iv.lo.is_finite() {
        planes.push(HalfPlane::new(0.0, -1.0, -iv.lo));
    }
    if iv.hi.is_finite() {
        planes.push(HalfPlane::new(0.0, 1.0, iv.hi));
    }
}

fn push_interval_x(planes: &mut Vec<HalfPlane>, iv: Interval) {
    if iv.lo.is_finite() {
        planes.push(HalfPlane::new(-1.0, 0.0, -iv.lo));
    }
    if iv.hi.is_finite() {
        planes.push(HalfPlane::new(1.0, 0.0, iv.hi));
    }
}

/// Backward controllable sets `K_0 … K_N` for the stages `0..n` ending at
/// `b_end`; `stage(i, out)` appends the half-planes of `P_i` to `out`.
pub fn backward(
    n: usize,
    b_end: f64,
    stage: impl FnMut(usize, &mut Vec<HalfPlane>),
) -> Result<Vec<Interval>, ChainFailure> {
    let mut k = Vec::new();
    backward_into(n, b_end, stage, &mut k, &mut Vec::with_capacity(32))?;
    Ok(k)
}

/// [`backward`] into `k` (resized to n + 1), with `planes` as scratch: no
/// allocation once both are large enough. On failure `k` is unspecified.
pub fn backward_into(
    n: usize,
    b_end: f64,
    mut stage: impl FnMut(usize, &mut Vec<HalfPlane>),
    k: &mut Vec<Interval>,
    planes: &mut Vec<HalfPlane>,
) -> Result<(), ChainFailure> {
    k.clear();
    k.resize(n + 1, Interval::new(0.0, 0.0));
    k[n] = Interval::new(b_end, b_end);
    for i in (0..n).rev() {
        planes.clear();
        stage(i, planes);
        push_interval_y(planes, k[i + 1]);
        planes.push(HalfPlane::new(-1.0, 0.0, 0.0));
        let iv = lp2::project_x(planes).ok_or(ChainFailure::Stage(i))?;
        k[i] = Interval::new(iv.lo.max(0.0), iv.hi);
    }
    Ok(())
}

/// Forward reachable sets from `b_start`, intersected with the controllable
/// sets `k`: the exact range of every b_i over the feasible set.
pub fn forward_reachable(
    k: &[Interval],
    b_start: f64,
    mut stage: impl FnMut(usize, &mut Vec<HalfPlane>),
) -> Result<Vec<Interval>, ChainFailure> {
    let n = k.len().saturating_sub(1);
    if !k[0].contains(b_start, 1e-12 * (1.0 + b_start)) {
        return Err(ChainFailure::Start);
    }
    let mut r = vec![Interval::new(b_start, b_start); n + 1];
    let mut planes = Vec::with_capacity(32);
    for i in 0..n {
        planes.clear();
        stage(i, &mut planes);
        // Swap roles: project on y, so transpose (a, b).
        for p in planes.iter_mut() {
            *p = HalfPlane::new(p.b, p.a, p.h);
        }
        let xr = Interval::new(r[i].lo.max(k[i].lo), r[i].hi.min(k[i].hi));
        push_interval_y(&mut planes, xr);
        push_interval_x(&mut planes, k[i + 1]);
        let iv = lp2::project_x(&planes).ok_or(ChainFailure::Stage(i))?;
        r[i + 1] = Interval::new(iv.lo.max(k[i + 1].lo), iv.hi.min(k[i + 1].hi));
    }
    Ok(r)
}

/// The greedy forward pass: from `b_start`, take the largest allowed
/// `b_{i+1} ∈ K_{i+1}` at every stage.
pub fn greedy(
    k: &[Interval],
    b_start: f64,
    mut stage: impl FnMut(usize, &mut Vec<HalfPlane>),
) -> Result<Vec<f64>, ChainFailure> {
    let n = k.len().saturating_sub(1);
    if !k[0].contains(b_start, 1e-12 * (1.0 + b_start)) {
        return Err(ChainFailure::Start);
    }
    let mut b = vec![b_start; n + 1];
    let mut planes = Vec::with_capacity(32);
    for i in 0..n {
        planes.clear();
        stage(i, &mut planes);
        push_interval_y(&mut planes, k[i + 1]);
        let y = match lp2::y_range(&planes, b[i]) {
            Some(r) => r.hi,
            None => {
                // Round-off at a vertex: relax every plane by a hair.
                for p in planes.iter_mut() {
                    p.h += 1e-10 * (1.0 + p.h.abs());
                }
                lp2::y_range(&planes, b[i]).ok_or(ChainFailure::Stage(i))?.hi
            }
        };
        b[i + 1] = y.clamp(k[i + 1].lo, k[i + 1].hi);
    }
    Ok(b)
}

/// A forward pass that stays inside: at every stage the allowed range
/// `[lo, hi]` of `b_{i+1}` (given b_i, within K_{i+1}) is taken at
/// `lo + ρ (hi − lo)`. Staying off the vertices of the polygons keeps the next
/// stage's range non-degenerate (the greedy pass, ρ = 1, of the midpoint
/// formulation can be forced to b = 0 from the top of K_i).
pub fn track(
    k: &[Interval],
    b_start: f64,
    rho: f64,
    stage: impl FnMut(usize, &mut Vec<HalfPlane>),
) -> Result<Vec<f64>, ChainFailure> {
    let mut b = Vec::new();
    track_into(k, b_start, rho, stage, &mut b, &mut Vec::with_capacity(32))?;
    Ok(b)
}

/// [`track`] into `b` (resized to n + 1), with `planes` as scratch: no
/// allocation once both are large enough. On failure `b` is unspecified.
pub fn track_into(
    k: &[Interval],
    b_start: f64,
    rho: f64,
    mut stage: impl FnMut(usize, &mut Vec<HalfPlane>),
    b: &mut Vec<f64>,
    planes: &mut Vec<HalfPlane>,
) -> Result<(), ChainFailure> {
    let n = k.len().saturating_sub(1);
    if !k[0].contains(b_start, 1e-12 * (1.0 + b_start)) {
        return Err(ChainFailure::Start);
    }
    b.clear();
    b.resize(n + 1, b_start);
    for i in 0..n {
        planes.clear();
        stage(i, planes);
        push_interval_y(planes, k[i + 1]);
        let r = lp2::y_range(planes, b[i]).ok_or(ChainFailure::Stage(i))?;
        let (lo, hi) = (r.lo.max(k[i + 1].lo), r.hi.min(k[i + 1].hi));
        b[i + 1] = if i + 1 == n { k[n].lo } else { lo + rho * (hi - lo) };
    }
    Ok(())
}
