//! Inverse kinematics (§3.3.2.2): closed form for the Scorbot-type 5-DOF arm
//! (base yaw, three parallel pitch joints, tool roll); any other chain is
//! solved numerically ([`crate::numeric_ik`]).

use nalgebra::{DMatrix, DVector, Isometry3, Vector3, Vector6};
use rpar_sdk::{IkError, JointVector};

use crate::chain::Chain;
use crate::dh::DhRow;
use crate::kinematics::{FkTable, end_effector, jacobian};
use crate::tf::Tf;

/// Residual accepted as an exact solution: position (m) and orientation (rad).
pub const IK_TOLERANCE: f64 = 1e-10;

/// The closed-form structure of the Scorbot ER-VII (Table 6-1), detected from a
/// standard D-H table: 5 revolute joints, |sin α₁| = 1, α₂ = α₃ = 0 (joints 2,
/// 3, 4 parallel), |sin α₄| = 1, a₄ = 0; d₂ + d₃ + d₄ is a lateral offset δ of
/// the arm plane from the base axis; a₅, d₅, α₅ and the tool are arbitrary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiveDofArm {
    rows: [DhRow; 5],
    /// (sin α, cos α) of each row, formed once (IK runs per path sample).
    twist: [(f64, f64); 5],
    /// `−sin α₁` (z₁ = k·(−s₁, c₁, 0)).
    k1: f64,
    /// `sin α₄`.
    s4: f64,
    /// δ = d₂ + d₃ + d₄ (m): offset of the arm plane from the base z-axis.
    pub delta: f64,
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

impl FiveDofArm {
    /// Detects the structure; `None` if the table is not of this type.
    pub fn detect(rows: &[DhRow]) -> Option<Self> {
        let rows: [DhRow; 5] = rows.try_into().ok()?;
        let rev = rows.iter().all(|r| r.kind == crate::chain::JointKind::Revolute);
        let unit = |x: f64| close(x.sin().abs(), 1.0);
        let zero = |x: f64| close(x.sin(), 0.0) && x.cos() > 0.0;
        let ok = rev
            && unit(rows[0].alpha)
            && zero(rows[1].alpha)
            && zero(rows[2].alpha)
            && unit(rows[3].alpha)
            && close(rows[3].a, 0.0)
            && rows[1].a.abs() > 1e-9
            && rows[2].a.abs() > 1e-9;
        ok.then(|| Self {
            rows,
            twist: rows.map(|r| r.alpha.sin_cos()),
            k1: -rows[0].alpha.sin(),
            s4: rows[3].alpha.sin(),
            delta: rows[1].d + rows[2].d + rows[3].d,
        })
    }

    /// The D-H rows.
    pub fn rows(&self) -> &[DhRow; 5] {
        &self.rows
    }

    /// `R_iᵀ v` for row `i` (0-based) at the joint angle with sine `s`, cosine
    /// `c`: `R_i = Rz(θ) Rx(α)`, so `Rz(θ)ᵀ` first, then `Rx(α)ᵀ`.
    #[inline]
    fn rotate_back(&self, i: usize, s: f64, c: f64, v: &Vector3<f64>) -> Vector3<f64> {
        let (sa, ca) = self.twist[i];
        let (x, y) = (c * v.x + s * v.y, c * v.y - s * v.x);
        Vector3::new(x, ca * y + sa * v.z, ca * v.z - sa * y)
    }

    /// Whether rows 2 and 3 are untwisted to the bit (α = 0 exactly, as a
    /// D-H table gives it): then R₂ and R₃ leave z unchanged, and a set's
    /// orientation defect is known from its θ₁ alone ([`ArmPlane::defect`]).
    fn planes_exact(&self) -> bool {
        self.twist[1] == (0.0, 1.0) && self.twist[2] == (0.0, 1.0)
    }

    /// All closed-form D-H angle sets θ (not yet offset, wrapped or range
    /// filtered) for the D-H frame-4 pose `w = T_0_4 · Rz(θ₅)`; `seed_theta1`
    /// resolves the base-axis singularity. Each with its orientation defect:
    /// how far (as a sine) the target's z₄ lies outside the arm plane of the
    /// set's θ₁. The position is exact by construction, so a set with a
    /// defect at round-off is an exact solution; a larger one is only a
    /// start for the polish.
    pub fn solve_theta(&self, w: &Isometry3<f64>, seed_theta1: f64) -> Result<Vec<([f64; 5], f64)>, IkError> {
        let target = WristTarget::of(w);
        let mut out = Vec::with_capacity(4);
        for plane in self.arm_planes(&target, seed_theta1)?.into_iter().flatten() {
            for t3 in plane.elbows() {
                out.push(self.finish(&plane, t3));
            }
        }
        Ok(out)
    }

    /// Stage 1 of [`solve_theta`](Self::solve_theta): the arm plane of each
    /// base angle θ₁, `None` where the wrist point is out of the arm's
    /// reach in it; `Err` when it is out of reach in every one.
    fn arm_planes(&self, t: &WristTarget, seed_theta1: f64) -> Result<[Option<ArmPlane>; 2], IkError> {
        let [r1, r2, r3, _, _] = self.rows;
        let o4 = t.o4;
        let (px, py) = (o4.x, o4.y);
        let r = px.hypot(py);
        let dk = self.delta * self.k1;
        // θ₁: the wrist point lies in the arm plane, −s₁ px + c₁ py = k δ.
        // θ₁ candidates: one on the base axis (the seed's), else two.
        let theta1s: ([f64; 2], usize) = if r < 1e-12 && dk.abs() < 1e-12 {
            ([seed_theta1, 0.0], 1)
        } else if r < dk.abs() {
            return Err(IkError::Unreachable { distance_m: dk.abs() - r });
        } else {
            let phi = py.atan2(px);
            let s = (dk / r).clamp(-1.0, 1.0).asin();
            ([phi - s, phi - std::f64::consts::PI + s], 2)
        };
        let (a2, a3) = (r2.a, r3.a);
        let mut planes = [None, None];
        let mut best_miss = f64::INFINITY;
        for (slot, &t1) in planes.iter_mut().zip(&theta1s.0[..theta1s.1]) {
            let (s1, c1) = t1.sin_cos();
            let x = px * c1 + py * s1 - r1.a;
            let y = (o4.z - r1.d) * -self.k1; // −k1 = sin α₁
            let rho2 = x * x + y * y;
            let d = (rho2 - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
            if d.abs() > 1.0 + 1e-12 {
                let rho = rho2.sqrt();
                let miss = if d > 0.0 { rho - (a2 + a3).abs() } else { (a2.abs() - a3.abs()).abs() - rho };
                best_miss = best_miss.min(miss.max(0.0));
                continue;
            }
            let t3a = d.clamp(-1.0, 1.0).acos();
            // R₁ᵀ of z₄ and x₄' (the target's x axis) on the way to frame 3.
            let (tz, tx) = (self.rotate_back(0, s1, c1, &t.z4), self.rotate_back(0, s1, c1, &t.x4));
            *slot = Some(ArmPlane { t1, t3a, phi2: y.atan2(x), tz, tx });
        }
        if planes.iter().all(Option::is_none) {
            return Err(IkError::Unreachable { distance_m: if best_miss.is_finite() { best_miss } else { 0.0 } });
        }
        Ok(planes)
    }

    /// Stage 2 of [`solve_theta`](Self::solve_theta): the set of one elbow
    /// `t3` in `plane`, with its orientation defect.
    fn finish(&self, plane: &ArmPlane, t3: f64) -> ([f64; 5], f64) {
        let (a2, a3) = (self.rows[1].a, self.rows[2].a);
        let (s3, c3) = t3.sin_cos();
        let t2 = plane.phi2 - (a3 * s3).atan2(a2 + a3 * c3);
        let (s2, c2) = t2.sin_cos();
        // u = R₀₃ᵀ z₄ and R₀₃ᵀ x₄', by the rows' plane rotations.
        let u = self.rotate_back(2, s3, c3, &self.rotate_back(1, s2, c2, &plane.tz));
        let xu = self.rotate_back(2, s3, c3, &self.rotate_back(1, s2, c2, &plane.tx));
        // z₄ in frame 3 is (sα₄ s₄, −sα₄ c₄, 0).
        let t4 = (u.x * self.s4).atan2(-u.y * self.s4);
        let (s4, c4) = t4.sin_cos();
        // θ₅ turns x₄ onto the target's x axis: (R₀₄ᵀ x₄')_{x,y} = (c₅, s₅).
        let m = self.rotate_back(3, s4, c4, &xu);
        let t5 = m.y.atan2(m.x);
        ([plane.t1, t2, t3, t4, t5], u.z.abs())
    }
}

/// The frame-4 target of one IK call: its origin and its z and x axes.
struct WristTarget {
    o4: Vector3<f64>,
    z4: Vector3<f64>,
    x4: Vector3<f64>,
}

impl WristTarget {
    fn of(w: &Isometry3<f64>) -> Self {
        Self { o4: w.translation.vector, z4: w.rotation * Vector3::z(), x4: w.rotation * Vector3::x() }
    }
}

/// One base angle's arm plane: θ₁, the elbow angle |θ₃|, the plane angle
/// of the wrist point and the target's axes turned by R₁ᵀ.
struct ArmPlane {
    t1: f64,
    t3a: f64,
    phi2: f64,
    tz: Vector3<f64>,
    tx: Vector3<f64>,
}

impl ArmPlane {
    /// θ₃ of each elbow (one when the arm is stretched).
    fn elbows(&self) -> impl Iterator<Item = f64> {
        let count = if self.t3a.abs() < 1e-15 { 1 } else { 2 };
        [self.t3a, -self.t3a].into_iter().take(count)
    }

    /// The orientation defect of every set in this plane when
    /// [`FiveDofArm::planes_exact`]: `(R₃ᵀ R₂ᵀ tz).z` is `tz.z` to the bit.
    fn defect(&self) -> f64 {
        self.tz.z.abs()
    }
}

/// Pose error `(p_t − p; log(R_t Rᵀ))` in B.
pub fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Every copy `q + 2πk` (revolute joints, |k| ≤ 2) of each joint inside its
/// range, as a cartesian product (the first joint most significant);
/// `Err((joint, value))` if some joint has none.
pub fn range_variants(chain: &Chain, q: &[f64]) -> Result<Vec<Vec<f64>>, (usize, f64)> {
    const COPIES: usize = 5;
    let tau = std::f64::consts::TAU;
    // The copies of each joint in fixed arrays: the product is then built
    // once, without a vector per joint and per partial set.
    let mut cands: Vec<([f64; COPIES], usize)> = Vec::with_capacity(q.len());
    let mut total = 1usize;
    for (j, (&v, l)) in q.iter().zip(chain.limits.joints()).enumerate() {
        let revolute = chain.elements[j].kind == crate::chain::JointKind::Revolute;
        let (mut c, mut len) = ([0.0; COPIES], 0);
        if revolute {
            for k in -2..=2 {
                let x = v + tau * f64::from(k);
                if l.contains_position(x) {
                    c[len] = x;
                    len += 1;
                }
            }
        } else if l.contains_position(v) {
            (c[0], len) = (v, 1);
        }
        if len == 0 {
            return Err((j, v));
        }
        total = total.saturating_mul(len);
        cands.push((c, len));
    }
    let mut sets = Vec::with_capacity(total);
    for index in 0..total {
        let mut rest = index;
        let mut s = vec![0.0; cands.len()];
        for (j, (c, len)) in cands.iter().enumerate().rev() {
            s[j] = c[rest % len];
            rest /= len;
        }
        sets.push(s);
    }
    Ok(sets)
}

/// A few Gauss–Newton steps polishing `q` towards `target`; returns the final residual.
pub fn polish(chain: &Chain, target: &Isometry3<f64>, q: &mut [f64], steps: usize) -> (f64, f64) {
    polish_with(&FkTable::new(chain), chain, target, q, steps)
}

/// [`polish`] with the chain's [`FkTable`] (shared by the candidates of one IK call).
fn polish_with(table: &FkTable, chain: &Chain, target: &Isometry3<f64>, q: &mut [f64], steps: usize) -> (f64, f64) {
    // (position error m, orientation error rad) of q against the target.
    let target_tf = Tf::from_iso(target);
    let residual = |q: &[f64]| target_tf.distance(&table.end_effector(chain, q));
    let mut res = residual(q);
    for _ in 0..steps {
        if res.0 < 1e-13 && res.1 < 1e-13 {
            break;
        }
        let e = pose_error(target, &end_effector(chain, q));
        let j = jacobian(chain, q);
        let jt = j.transpose();
        let a = &j * &jt + DMatrix::identity(6, 6) * 1e-14;
        let Some(ch) = a.cholesky() else { break };
        let dq = &jt * ch.solve(&DVector::from_column_slice(e.as_slice()));
        let mut trial: Vec<f64> = q.iter().zip(dq.iter()).map(|(a, b)| a + b).collect();
        let r2 = residual(&trial);
        if r2.0 + r2.1 < res.0 + res.1 {
            q.swap_with_slice(&mut trial);
            res = r2;
        } else {
            break;
        }
    }
    res
}

pub(crate) fn sort_dedupe(mut sols: Vec<Vec<f64>>, seed: &[f64]) -> Vec<JointVector> {
    let dist = |s: &Vec<f64>| s.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
    sols.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
    let mut out: Vec<Vec<f64>> = Vec::new();
    for s in sols {
        if !out.iter().any(|o| o.iter().zip(&s).all(|(a, b)| (a - b).abs() < 1e-9)) {
            out.push(s);
        }
    }
    out.into_iter().map(JointVector::from_vec).collect()
}

/// Closed-form IK of a [`FiveDofArm`] chain for `T_B_E`; `table` is the
/// chain's [`FkTable`] (for the residual checks; the robot keeps one).
pub fn solve_five_dof(arm: &FiveDofArm, chain: &Chain, table: &FkTable, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
    let sets = joint_sets(arm, chain, target, seed)?;
    let lever = chain.flange.translation.vector.norm() + chain.tool.translation.vector.norm();
    let mut sols = Vec::new();
    let mut worst_miss = f64::INFINITY;
    let mut limit_violation = None;
    for (set, _) in sets {
        let mut q = set.to_vec();
        let (ep, er) = polish_with(table, chain, target, &mut q, 3);
        if !(ep < IK_TOLERANCE && er < IK_TOLERANCE) {
            worst_miss = worst_miss.min(ep + er * lever.max(1e-3));
            continue;
        }
        match range_variants(chain, &q) {
            Ok(v) => sols.extend(v),
            Err(jv) => {
                limit_violation.get_or_insert(jv);
            }
        }
    }
    if sols.is_empty() {
        if let Some((joint, value)) = limit_violation {
            return Err(IkError::JointLimit { joint, value });
        }
        return Err(IkError::Unreachable { distance_m: if worst_miss.is_finite() { worst_miss } else { 0.0 } });
    }
    Ok(sort_dedupe(sols, seed))
}

/// The first solution of [`solve_five_dof`] (the one nearest `seed`) without
/// polishing and expanding every candidate: the closed-form candidates are
/// ranked by their nearest in-range copy, and only the best is polished.
/// Along a path (one IK per sample, seeded by the previous one) this is the
/// call that matters.
///
/// It takes that short way only where the ranking cannot differ from the
/// full solve's: every candidate exact (the orientation reachable on both
/// sides of the base, as for a tool pointing down, so a polish moves it by
/// round-off only); no copy within [`AMBIGUOUS`] of a joint limit (a polish
/// could move it across) and no two copies of a joint within [`AMBIGUOUS`]
/// of the same distance to the seed; the best candidate ahead of the next by
/// more than that, before and after its polish, which it must pass. Anywhere
/// else it falls back to [`solve_five_dof`].
///
/// The candidates are visited best-first by a lower bound of their distance,
/// θ₁'s and θ₃'s nearest copies (both known before the costly θ₂, θ₄, θ₅);
/// one whose bound is clearly behind the best so far is never finished (a
/// path sample usually finishes one of four). That needs each candidate's
/// defect before it is finished: [`FiveDofArm::planes_exact`].
pub fn solve_five_dof_nearest(arm: &FiveDofArm, chain: &Chain, table: &FkTable, target: &Isometry3<f64>, seed: &[f64]) -> Result<Option<JointVector>, IkError> {
    let (offsets, w) = wrist_pose(chain, target);
    let full = || solve_five_dof(arm, chain, table, target, seed).map(|v| v.into_iter().next());
    let wrist = WristTarget::of(&w);
    let planes = arm.arm_planes(&wrist, seed[0] + offsets[0])?;
    let prune = arm.planes_exact();
    // An inexact set can polish into any solution (even a copy of another
    // set's): only the full solve ranks those.
    if prune && planes.iter().flatten().any(|p| p.defect() > EXACT_DEFECT) {
        return full();
    }
    // (lower bound, plane, θ₃) of each candidate, best bound first.
    let mut order: Vec<(f64, &ArmPlane, f64)> = Vec::with_capacity(4);
    for plane in planes.iter().flatten() {
        let base = least_copy_distance_sq(chain, 0, plane.t1 - offsets[0], seed[0]);
        for t3 in plane.elbows() {
            let bound = if prune { base + least_copy_distance_sq(chain, 2, t3 - offsets[2], seed[2]) } else { 0.0 };
            order.push((bound, plane, t3));
        }
    }
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let tie = |a: f64, b: f64| (a - b).abs() <= AMBIGUOUS * (1.0 + a.min(b));
    // (squared distance to the seed of the nearest copy, candidate); the
    // runner-up's distance, or the bound of one left unfinished.
    let (mut best, mut second) = ((f64::INFINITY, [0.0; 5]), f64::INFINITY);
    for (bound, plane, t3) in order {
        // Every copy of this candidate is at least `bound` away.
        if prune && bound > best.0 && !tie(best.0, bound) {
            second = second.min(bound);
            continue;
        }
        let (th, defect) = arm.finish(plane, t3);
        if defect > EXACT_DEFECT {
            return full();
        }
        let q: [f64; 5] = std::array::from_fn(|i| th[i] - offsets[i]);
        let Some(copy) = nearest_copy(chain, &q, seed) else { return full() };
        let Some(c) = copy else { continue };
        let d = distance_sq(&c, seed);
        if d < best.0 {
            (best, second) = ((d, q), best.0);
        } else {
            second = second.min(d);
        }
    }
    // A near-tie could rank the other way after polishing.
    if !best.0.is_finite() || tie(best.0, second) {
        return full();
    }
    let mut q = best.1.to_vec();
    let (ep, er) = polish_with(table, chain, target, &mut q, 3);
    match nearest_copy(chain, &q, seed) {
        Some(Some(c)) if ep < IK_TOLERANCE && er < IK_TOLERANCE && distance_sq(&c, seed) < second && !tie(distance_sq(&c, seed), second) => Ok(Some(JointVector::from_column_slice(&c))),
        _ => full(),
    }
}

/// The joint offsets of the arm chain (its five joints are the D-H table's)
/// and the D-H frame-4 pose `W = T_0_4 · Rz(θ₅) = base⁻¹ · T_B_E · tool⁻¹ · flange⁻¹`.
fn wrist_pose(chain: &Chain, target: &Isometry3<f64>) -> ([f64; 5], Isometry3<f64>) {
    let offsets: [f64; 5] = std::array::from_fn(|i| chain.elements.get(i).map_or(0.0, |e| e.offset));
    (offsets, chain.base.inverse() * target * chain.tool.inverse() * chain.flange.inverse())
}

/// The closed-form sets of [`FiveDofArm::solve_theta`] for `T_B_E` as joint
/// values (θ less each joint's offset; not wrapped or range filtered), each
/// with its orientation defect.
fn joint_sets(arm: &FiveDofArm, chain: &Chain, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<([f64; 5], f64)>, IkError> {
    let (offsets, w) = wrist_pose(chain, target);
    let sets = arm.solve_theta(&w, seed[0] + offsets[0])?;
    Ok(sets.into_iter().map(|(th, defect)| (std::array::from_fn(|i| th[i] - offsets[i]), defect)).collect())
}

/// The least squared distance from `seed` of a copy of joint `j`'s value
/// `v` that [`nearest_copy`] could keep (in the range widened by
/// [`AMBIGUOUS`]); ∞ if there is none. A lower bound of that joint's share
/// of a candidate's distance, before and after its polish.
fn least_copy_distance_sq(chain: &Chain, j: usize, v: f64, seed: f64) -> f64 {
    let l = &chain.limits.joints()[j];
    copies(chain, j, v).filter(|&x| within_widened(l, x)).map(|x| (x - seed) * (x - seed)).fold(f64::INFINITY, f64::min)
}

/// The orientation defect below which a closed-form set is exact (its
/// polish changes it by round-off only).
const EXACT_DEFECT: f64 = 1e-12;

/// Closer than this (rad, m, or relative for squared distances) counts as a
/// tie the polish or round-off could break either way.
const AMBIGUOUS: f64 = 1e-9;

/// Per joint, the copy of [`range_variants`] nearest `seed` (the set of
/// their product nearest `seed`, since the distance is a sum over joints):
/// `Some(None)` if some joint has no copy in its range, and `None` if the
/// choice is ambiguous (a copy within [`AMBIGUOUS`] of a limit, two copies
/// that near the same distance).
fn nearest_copy(chain: &Chain, q: &[f64], seed: &[f64]) -> Option<Option<[f64; 5]>> {
    let mut out = [0.0; 5];
    let mut in_range = true;
    for (j, ((&v, l), &s)) in q.iter().zip(chain.limits.joints()).zip(seed).enumerate().take(5) {
        // Copy `x` against the range and the best so far: `Err` if the
        // choice is ambiguous. Most copies are far outside (one test; NaN
        // is outside too).
        let consider = |x: f64, best: Option<f64>| -> Result<Option<f64>, ()> {
            if !within_widened(l, x) {
                return Ok(best);
            }
            if x - l.position_min <= AMBIGUOUS || l.position_max - x <= AMBIGUOUS {
                return Err(());
            }
            match best {
                Some(b) if ((x - s).abs() - (b - s).abs()).abs() <= AMBIGUOUS => Err(()),
                Some(b) if (x - s).abs() >= (b - s).abs() => Ok(Some(b)),
                _ => Ok(Some(x)),
            }
        };
        // The first on a tie.
        let mut best = None;
        for x in copies(chain, j, v) {
            best = consider(x, best).ok()?;
        }
        match best {
            Some(x) => out[j] = x,
            None => in_range = false,
        }
    }
    Some(in_range.then_some(out))
}

/// The copies of joint `j`'s value `v` the closed form ranks: the sums of
/// [`range_variants`], so the same bits — `v + 2πk`, |k| ≤ 2, for a
/// revolute joint; `v` itself for a prismatic one.
fn copies(chain: &Chain, j: usize, v: f64) -> impl Iterator<Item = f64> {
    const TURNS: [f64; 5] = [-2.0, -1.0, 0.0, 1.0, 2.0];
    let revolute = chain.elements[j].kind == crate::chain::JointKind::Revolute;
    let turns: &[f64] = if revolute { &TURNS } else { &[] };
    turns.iter().map(move |k| v + std::f64::consts::TAU * k).chain((!revolute).then_some(v))
}

/// Whether `x` lies in joint range `l` widened by [`AMBIGUOUS`] (NaN does not).
fn within_widened(l: &rpar_sdk::JointLimit, x: f64) -> bool {
    x - l.position_min >= -AMBIGUOUS && l.position_max - x >= -AMBIGUOUS
}

fn distance_sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Numerical IK for chains without a closed form (see [`crate::numeric_ik`]),
/// with the default settings.
pub fn solve_dls(chain: &Chain, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
    crate::numeric_ik::solve(chain, target, seed, &crate::numeric_ik::IkSettings::default())
}

/// Target in B with the sanity checks every IK shares.
pub fn check_target(target: &rpar_sdk::Pose, seed: &[f64], n: usize) -> Result<Isometry3<f64>, IkError> {
    if target.parent != rpar_sdk::Frame::Base {
        return Err(IkError::WrongFrame { expected: rpar_sdk::Frame::Base, got: target.parent.clone() });
    }
    rpar_sdk::joint::check_joint_slice("seed", seed, n)?;
    if !target.is_finite() {
        return Err(IkError::Robot(rpar_sdk::RobotError::NotFinite { what: "target", index: 0, value: f64::NAN }));
    }
    Ok(target.iso)
}
