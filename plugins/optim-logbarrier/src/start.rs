//! A strictly feasible starting point for the barrier method, and the typed
//! infeasibility diagnosis when there is none.
//!
//! The thesis starts from the parabola of eq. 4.25 with a shrinking
//! coefficient, which can fail (a parabola need not fit under a velocity
//! limit or a torque-limited ramp). Here instead:
//!
//! 1. Backward controllable sets of the problem *shrunk inside* by a margin
//!    θ ([`crate::chain`]; every stage is a polygon in (b_i, b_{i+1})).
//! 2. The shrink: torque
//!    bounds pulled in by θ·(τ̄ − τ̲)/2, velocity bound q̇max² by a factor
//!    1 − θ; θ starts at a quarter of the margin of g alone. A forward pass
//!    then takes b_{i+1} at the fraction ρ = 0.98 (else 0.5, 0.1) of its
//!    allowed range ([`chain::track`]). Any point of
//!    the shrunk set is strictly inside the original one. θ is tried from 0.5
//!    down to 1e-7, so any problem whose feasible set has an interior gets a
//!    start. (The greedy maximal pass is *not* used: in the midpoint
//!    formulation the top of K_i can be a vertex from which only
//!    b_{i+1} = 0 is allowed.)
//!
//! 3. Only if no θ works, the exact controllable and reachable sets of the
//!    original problem decide between "infeasible" (typed error naming the
//!    segment, joint and constraint), "unbounded" and "no interior".
//!
//! Viscous friction (v√b̄, not linear in b) is bounded conservatively in these
//! passes by |v|√b̄ ≤ |v|(b̄ + 1)/2.

use rpar_sdk::error::Constraint;
use rpar_sdk::{PlanError};

use crate::barrier::BarrierProblem;
use crate::chain::{self, ChainFailure};
use crate::lp2::{HalfPlane, Interval};


/// A strictly feasible start.
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// b_0 … b_N, strictly feasible.
    pub b: Vec<f64>,
    /// Upper bounds `B_i` on b_i over the feasible set (may be `inf`), from
    /// [`velocity_upper_bounds`].
    pub upper: Vec<f64>,
    /// The margin θ that produced it (0 for a warm hint taken as it is).
    pub margin: f64,
}

/// The fractions ρ of the allowed range tried by the forward pass. The
/// time-optimal b lies near the top of the feasible set, so a high first ρ
/// starts Newton closer to the solution (Scorbot N = 200 with θ as below:
/// 22–23 steps at ρ = 0.9, 17 at 0.95, 15 at 0.98; 14–17 over N = 100…800);
/// 0.5 and 0.1 are the fallbacks.
const RHOS: [f64; 3] = [0.98, 0.5, 0.1];

/// The first margin θ as a fraction of g's own margin (the shrink pulls the
/// start away from the optimum: a quarter, measured, is faster than a half).
const START_FRACTION_OF_G_MARGIN: f64 = 0.25;
/// The margins tried after the first, largest first.
const MARGINS: [f64; 9] = [0.5, 0.25, 0.1, 0.03, 1e-2, 1e-3, 1e-4, 1e-5, 1e-7];

/// The two torque rows of joint j on segment i (`k = i·ndof + j`), both
/// bounds pulled in by θ of the half range.
fn push_torque_rows(p: &BarrierProblem, k: usize, j: usize, theta: f64, out: &mut Vec<HalfPlane>) {
    let (al, be, g) = (p.alpha[k], p.beta[k], p.g[k]);
    let va = p.v[k].abs();
    let half = 0.5 * (p.tau_max[j] - p.tau_min[j]);
    let hi = p.tau_max[j] - theta * half;
    let lo = p.tau_min[j] + theta * half;
    out.push(HalfPlane::new(al + 0.25 * va, be + 0.25 * va, hi - g - 0.5 * va));
    out.push(HalfPlane::new(-(al - 0.25 * va), -(be - 0.25 * va), g - lo - 0.5 * va));
}

/// The half-planes of segment i's polygon in (b_i, b_{i+1}), shrunk by θ.
pub fn segment_planes(p: &BarrierProblem, i: usize, theta: f64, out: &mut Vec<HalfPlane>) {
    for j in 0..p.ndof {
        let k = i * p.ndof + j;
        push_torque_rows(p, k, j, theta, out);
        let kv = p.kv[k];
        if kv != 0.0 {
            out.push(HalfPlane::new(kv, kv, (1.0 - theta) * p.vmax2[j]));
        }
    }
}

/// [`segment_planes`] with the velocity rows (all of direction (1, 1)) merged
/// into the tightest one: the same polygon with fewer planes for the
/// Fourier–Motzkin shadows.
fn segment_planes_merged(p: &BarrierProblem, i: usize, theta: f64, out: &mut Vec<HalfPlane>) {
    let mut cap = f64::INFINITY;
    for j in 0..p.ndof {
        let k = i * p.ndof + j;
        push_torque_rows(p, k, j, theta, out);
        let kv = p.kv[k];
        if kv != 0.0 {
            // kv (x + y) ≤ (1 − θ) q̇max²  ⇔  x + y ≤ (1 − θ) q̇max² / kv.
            cap = cap.min((1.0 - theta) * p.vmax2[j] / kv);
        }
    }
    if cap < f64::INFINITY {
        out.push(HalfPlane::new(1.0, 1.0, cap));
    }
}

/// Scratch of [`feasible_start_into`]: the stage polygons of one θ, the
/// controllable sets and the planes of one stage, kept between calls.
#[derive(Clone, Debug, Default)]
pub struct StartScratch {
    cache: Vec<HalfPlane>,
    offsets: Vec<usize>,
    kt: Vec<Interval>,
    planes: Vec<HalfPlane>,
}

impl StartScratch {
    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        (self.cache.capacity() + self.planes.capacity()) * size_of::<HalfPlane>()
            + self.offsets.capacity() * size_of::<usize>()
            + self.kt.capacity() * size_of::<Interval>()
    }
}

impl Start {
    /// No start (a buffer for [`feasible_start_into`]).
    pub(crate) fn empty() -> Self {
        Self { b: Vec::new(), upper: Vec::new(), margin: 0.0 }
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        (self.b.capacity() + self.upper.capacity()) * size_of::<f64>()
    }
}

/// Feasibility, upper bounds and a strictly feasible start, or the typed error.
pub fn feasible_start(p: &BarrierProblem) -> Result<Start, PlanError> {
    crate::solve::with_scratch(|s| {
        let mut out = Start::empty();
        feasible_start_into(p, &mut s.start_scratch, &mut out)?;
        Ok(out)
    })
}

/// [`feasible_start`] into `out`, with the working memory in `ws`: no
/// allocation on success once the buffers are large enough. On error `out`
/// is unspecified.
pub fn feasible_start_into(p: &BarrierProblem, ws: &mut StartScratch, out: &mut Start) -> Result<(), PlanError> {
    let n = p.n;
    // Near rest τ ≈ g, so no margin above g's own distance to the bounds can
    // work: start at a quarter of it.
    let theta_g = (0..p.n * p.ndof)
        .map(|k| {
            let j = k % p.ndof;
            let half = 0.5 * (p.tau_max[j] - p.tau_min[j]);
            ((p.tau_max[j] - p.g[k]) / half).min((p.g[k] - p.tau_min[j]) / half)
        })
        .fold(f64::INFINITY, f64::min);
    let first = (START_FRACTION_OF_G_MARGIN * theta_g).min(MARGINS[0]);
    let margins = std::iter::once(first).filter(|t| *t > 0.0).chain(MARGINS.into_iter().filter(|t| *t < first));
    // The stage polygons of one θ, built once for the backward and the forward pass.
    let StartScratch { cache, offsets, kt, planes } = ws;
    cache.reserve(n * (2 * p.ndof + 1));
    offsets.reserve(n + 1);
    for theta in margins {
        cache.clear();
        offsets.clear();
        offsets.push(0);
        for i in 0..n {
            segment_planes_merged(p, i, theta, cache);
            offsets.push(cache.len());
        }
        let (cache, offsets) = (&*cache, &*offsets);
        let stage = |i: usize, out: &mut Vec<HalfPlane>| out.extend_from_slice(&cache[offsets[i]..offsets[i + 1]]);
        if chain::backward_into(n, p.b_end, stage, kt, planes).is_err() {
            continue;
        }
        if (1..n).any(|i| !kt[i].hi.is_finite()) {
            break; // unbounded: reported below
        }
        for rho in RHOS {
            if chain::track_into(kt, p.b_start, rho, stage, &mut out.b, planes).is_err() {
                continue;
            }
            if out.b.iter().all(|x| x.is_finite()) && p.is_strictly_feasible(&out.b) {
                velocity_upper_bounds_into(p, &mut out.upper);
                out.margin = theta;
                return Ok(());
            }
        }
    }
    // No start: find out why on the original problem.
    let stage0 = |i: usize, out: &mut Vec<HalfPlane>| segment_planes(p, i, 0.0, out);
    let k = chain::backward(n, p.b_end, stage0).map_err(|f| diagnose(p, f))?;
    let r = chain::forward_reachable(&k, p.b_start, stage0).map_err(|f| diagnose(p, f))?;
    let upper: Vec<f64> = k.iter().zip(&r).map(|(a, b)| a.hi.min(b.hi)).collect();
    if let Some(i) = (1..n).find(|&i| !upper[i].is_finite()) {
        return Err(PlanError::InvalidPath(format!(
            "the time-optimal problem is unbounded: nothing limits ṡ at grid point {i} (the path does not move there?)"
        )));
    }
    Err(no_interior(p, &upper))
}

/// Upper bounds on every feasible b_i from the velocity rows of the two
/// adjacent segments alone (b ≥ 0 ⇒ kv·b_i ≤ q̇max²); `inf` where no joint
/// moves. Coarse but cheap: they only scale the residual term of the
/// certificate, which multiplies ‖J‖ < 1e-9.
pub fn velocity_upper_bounds(p: &BarrierProblem) -> Vec<f64> {
    let mut ub = Vec::new();
    velocity_upper_bounds_into(p, &mut ub);
    ub
}

/// [`velocity_upper_bounds`] into `ub` (resized to N + 1).
pub fn velocity_upper_bounds_into(p: &BarrierProblem, ub: &mut Vec<f64>) {
    ub.clear();
    ub.resize(p.n + 1, f64::INFINITY);
    ub[0] = p.b_start;
    ub[p.n] = p.b_end;
    for i in 0..p.n {
        for j in 0..p.ndof {
            let kv = p.kv[i * p.ndof + j];
            if kv > 0.0 {
                let cap = p.vmax2[j] / kv;
                for g in [i, i + 1] {
                    if g > 0 && g < p.n {
                        ub[g] = ub[g].min(cap);
                    }
                }
            }
        }
    }
}

/// The worst excess of g alone over a torque range (joint, segment, excess).
fn worst_gravity(p: &BarrierProblem) -> Option<(usize, usize, f64)> {
    let mut worst: Option<(usize, usize, f64)> = None;
    for i in 0..p.n {
        for j in 0..p.ndof {
            let g = p.g[i * p.ndof + j];
            let e = (g - p.tau_max[j]).max(p.tau_min[j] - g);
            if e > 0.0 && worst.is_none_or(|w| e > w.2) {
                worst = Some((j, i, e));
            }
        }
    }
    worst
}

fn gravity_error(p: &BarrierProblem, joint: usize, seg: usize, excess: f64) -> PlanError {
    let out = |i: usize| {
        let g = p.g[i * p.ndof + joint];
        g > p.tau_max[joint] || g < p.tau_min[joint]
    };
    let (mut first, mut last) = (seg, seg);
    while first > 0 && out(first - 1) {
        first -= 1;
    }
    while last + 1 < p.n && out(last + 1) {
        last += 1;
    }
    PlanError::Infeasible { first_segment: first, last_segment: last, joint, constraint: Constraint::Torque, excess }
}

/// Largest b̄ the velocity bounds alone allow on segment i.
fn velocity_cap(p: &BarrierProblem, i: usize) -> f64 {
    (0..p.ndof)
        .filter_map(|j| {
            let kv = p.kv[i * p.ndof + j];
            (kv > 0.0).then(|| p.vmax2[j] / (2.0 * kv))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Names the constraint most violated (relative to its bound) everywhere on
/// a box of (x, y) around the failing stage.
fn worst_on_box(p: &BarrierProblem, i: usize, xb: Interval, yb: Interval) -> PlanError {
    // (joint, constraint, excess in the bound's unit, excess relative to the bound)
    let mut best: Option<(usize, Constraint, f64, f64)> = None;
    let clamp = |v: f64| if v.is_finite() { v } else { 1e12 };
    let xs = [clamp(xb.lo), clamp(xb.hi)];
    let ys = [clamp(yb.lo), clamp(yb.hi)];
    let mut planes = Vec::with_capacity(3);
    for j in 0..p.ndof {
        planes.clear();
        segment_planes_joint(p, i, j, &mut planes);
        for (idx, pl) in planes.iter().enumerate() {
            let min = xs
                .iter()
                .flat_map(|x| ys.iter().map(move |y| pl.value(*x, *y)))
                .fold(f64::INFINITY, f64::min);
            let (constraint, excess, scale) = if idx < 2 {
                let bound = if idx == 0 { p.tau_max[j] } else { -p.tau_min[j] };
                (Constraint::Torque, min, bound)
            } else {
                // kv(x + y) − q̇max² > 0  ⇒  excess in rad/s.
                let v2 = p.vmax2[j];
                (Constraint::Velocity, (min + v2).max(0.0).sqrt() - v2.sqrt(), v2.sqrt())
            };
            let rel = excess / scale;
            if best.is_none_or(|b| rel > b.3) {
                best = Some((j, constraint, excess, rel));
            }
        }
    }
    let (joint, constraint, excess, _) = best.unwrap_or((0, Constraint::Torque, 0.0, 0.0));
    PlanError::Infeasible { first_segment: i, last_segment: i, joint, constraint, excess: excess.max(0.0) }
}

fn segment_planes_joint(p: &BarrierProblem, i: usize, j: usize, out: &mut Vec<HalfPlane>) {
    let k = i * p.ndof + j;
    let (al, be, g) = (p.alpha[k], p.beta[k], p.g[k]);
    let va = p.v[k].abs();
    out.push(HalfPlane::new(al + 0.25 * va, be + 0.25 * va, p.tau_max[j] - g - 0.5 * va));
    out.push(HalfPlane::new(-(al - 0.25 * va), -(be - 0.25 * va), g - p.tau_min[j] - 0.5 * va));
    if p.kv[k] != 0.0 {
        out.push(HalfPlane::new(p.kv[k], p.kv[k], p.vmax2[j]));
    }
}

/// The typed error of an infeasible chain.
fn diagnose(p: &BarrierProblem, failure: ChainFailure) -> PlanError {
    if let Some((j, i, e)) = worst_gravity(p) {
        return gravity_error(p, j, i, e);
    }
    let i = match failure {
        ChainFailure::Stage(i) => i,
        ChainFailure::Start => 0,
    };
    let xb = if i == 0 {
        Interval::new(p.b_start, p.b_start)
    } else {
        Interval::new(0.0, 2.0 * velocity_cap(p, i))
    };
    let yb = if i + 1 == p.n {
        Interval::new(p.b_end, p.b_end)
    } else {
        Interval::new(0.0, 2.0 * velocity_cap(p, i))
    };
    worst_on_box(p, i, xb, yb)
}

/// Feasible but without interior (some b_i forced to 0, or a bound met with
/// equality): name the segment and the tightest constraint there.
fn no_interior(p: &BarrierProblem, upper: &[f64]) -> PlanError {
    if let Some((j, i, e)) = worst_gravity(p) {
        return gravity_error(p, j, i, e);
    }
    // The first interior grid point forced to rest.
    let n = p.n;
    let i = (1..n).find(|&i| upper[i] <= 1e-12).unwrap_or(1).min(n.saturating_sub(1));
    let seg = i.saturating_sub(1);
    let mut best: Option<(usize, Constraint, f64)> = None;
    for j in 0..p.ndof {
        let kk = seg * p.ndof + j;
        let slack_t = (p.tau_max[j] - p.g[kk]).min(p.g[kk] - p.tau_min[j]);
        if best.is_none_or(|b| slack_t < b.2) {
            best = Some((j, Constraint::Torque, slack_t));
        }
        if p.kv[kk] != 0.0 {
            let slack_v = p.vmax2[j].sqrt() - (p.kv[kk] * 2.0 * upper[i].max(0.0)).sqrt();
            if best.is_none_or(|b| slack_v < b.2) {
                best = Some((j, Constraint::Velocity, slack_v));
            }
        }
    }
    let (joint, constraint, _) = best.unwrap_or((0, Constraint::Torque, 0.0));
    PlanError::Infeasible { first_segment: seg, last_segment: (seg + 1).min(n - 1), joint, constraint, excess: 0.0 }
}
