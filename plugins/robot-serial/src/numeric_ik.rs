//! Numerical inverse kinematics for any chain: Levenberg–Marquardt on the
//! 6-D pose error `e = (p_t − p; log(R_t Rᵀ))` with the geometric Jacobian,
//! joints projected onto their ranges after every step, from the seed first
//! (its branch is the one a nearby seed should give) and then from
//! deterministic restarts. For redundant chains (n > 6) the step carries a
//! null-space term `(I − J⁺J)·k(q_seed − q)` that pulls the free motion
//! toward the seed, so a 7-axis arm keeps its elbow where the user had it.
//!
//! Plain arrays throughout: no allocation in the iteration, and fast in the
//! unoptimised test profile too.

#![allow(clippy::needless_range_loop)] // index-based dense linear algebra reads clearer

use nalgebra::{Isometry3, Matrix3, Rotation3};
use rpar_sdk::{IkError, JointVector};

use crate::chain::{Chain, JointKind, MAX_DOF};
use crate::ik::IK_TOLERANCE;
use crate::kinematics::motion_tf;
use crate::tf::Tf;

/// Largest change of one joint in one iteration (rad or m).
const MAX_STEP: f64 = 0.2;

/// w̄ of the damping λ² = ½‖e‖² + w̄ (m², rad²).
const DAMPING_FLOOR: f64 = 1e-5;

/// Halvings of a step tried before the damping is raised.
const BACKTRACKS: usize = 8;

/// Iteration budget and restarts of [`solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSettings {
    /// Levenberg–Marquardt iterations per start.
    pub iterations: usize,
    /// Starts after the seed: the range midpoint, then pseudo-random ones.
    pub restarts: usize,
    /// Gain `k` of the null-space pull toward the seed (redundant chains).
    pub null_space_gain: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self { iterations: 100, restarts: 12, null_space_gain: 0.2 }
    }
}

/// The joint axes `z_i` and points `p_i` in B and `T_B_E`, for the Jacobian.
struct Frames {
    axes: [[f64; 3]; MAX_DOF],
    points: [[f64; 3]; MAX_DOF],
    end_effector: Tf,
}

fn frames(chain: &Chain, q: &[f64], origins: &[Tf], tip: &Tf) -> Frames {
    let mut f = Frames { axes: [[0.0; 3]; MAX_DOF], points: [[0.0; 3]; MAX_DOF], end_effector: Tf::IDENTITY };
    let mut t = Tf::from_iso(&chain.base);
    for (i, e) in chain.elements.iter().enumerate() {
        t = t.mul(&origins[i]);
        // The motion leaves the axis fixed: z_i = R · axis before or after it.
        let a = e.axis;
        f.axes[i] = [
            t.r[0][0] * a.x + t.r[0][1] * a.y + t.r[0][2] * a.z,
            t.r[1][0] * a.x + t.r[1][1] * a.y + t.r[1][2] * a.z,
            t.r[2][0] * a.x + t.r[2][1] * a.y + t.r[2][2] * a.z,
        ];
        t = t.mul(&motion_tf(e, q[i]));
        f.points[i] = t.p;
    }
    f.end_effector = t.mul(tip);
    f
}

/// `(p_t − p; log(R_t Rᵀ))` in B.
fn pose_error(target: &Tf, cur: &Tf) -> [f64; 6] {
    // E = R_t · R_cᵀ.
    let mut e = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            e[i][j] = target.r[i][0] * cur.r[j][0] + target.r[i][1] * cur.r[j][1] + target.r[i][2] * cur.r[j][2];
        }
    }
    let v = [e[2][1] - e[1][2], e[0][2] - e[2][0], e[1][0] - e[0][1]];
    let s = 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let c = 0.5 * (e[0][0] + e[1][1] + e[2][2] - 1.0);
    let angle = s.atan2(c);
    let w = if s > 1e-6 || c > 0.0 {
        // θ/(2 sin θ) · vee(E − Eᵀ); → 1/2 as θ → 0.
        let k = if s > 1e-12 { angle / (2.0 * s) } else { 0.5 };
        [k * v[0], k * v[1], k * v[2]]
    } else {
        // Near θ = π the vee vanishes: take the axis from the full matrix.
        let m = Matrix3::from_fn(|i, j| e[i][j]);
        let r = Rotation3::from_matrix_unchecked(m).scaled_axis();
        [r.x, r.y, r.z]
    };
    let dp = [target.p[0] - cur.p[0], target.p[1] - cur.p[1], target.p[2] - cur.p[2]];
    [dp[0], dp[1], dp[2], w[0], w[1], w[2]]
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Solves `A x = b` for a symmetric positive definite 6×6 `A` (Cholesky).
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / d;
        }
    }
    for i in 0..6 {
        for k in 0..i {
            b[i] -= a[i][k] * b[k];
        }
        b[i] /= a[i][i];
    }
    for i in (0..6).rev() {
        for k in i + 1..6 {
            b[i] -= a[k][i] * b[k];
        }
        b[i] /= a[i][i];
    }
    Some(b)
}

/// The chain's fixed parts as [`Tf`]s, computed once per solve.
struct Prepared {
    origins: [Tf; MAX_DOF],
    tip: Tf,
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
}

impl Prepared {
    fn new(chain: &Chain) -> Self {
        let mut p = Prepared { origins: [Tf::IDENTITY; MAX_DOF], tip: Tf::from_iso(&(chain.flange * chain.tool)), lo: [0.0; MAX_DOF], hi: [0.0; MAX_DOF] };
        for (i, (e, l)) in chain.elements.iter().zip(chain.limits.joints()).enumerate() {
            p.origins[i] = Tf::from_iso(&e.origin);
            p.lo[i] = l.position_min;
            p.hi[i] = l.position_max;
        }
        p
    }
}

/// The damped least-squares step `Jᵀ (J Jᵀ + λ² I)⁻¹ e` (`damping` = λ²) (plus the null-space
/// pull toward the seed when `pull`), with joints that sit at a limit and
/// would be pushed past it taken out of the Jacobian (an active set: the
/// step then moves the other joints instead of being clamped to nothing).
#[allow(clippy::too_many_arguments)]
fn step(jac: &[[f64; 6]; MAX_DOF], q: &[f64; MAX_DOF], err: &[f64; 6], seed: &[f64], n: usize, damping: f64, pull: bool, gain: f64, prep: &Prepared) -> Option<[f64; MAX_DOF]> {
    let mut free = [true; MAX_DOF];
    let mut dq = [0.0; MAX_DOF];
    for _ in 0..=n {
        let mut a = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in r..6 {
                let s: f64 = (0..n).filter(|&i| free[i]).map(|i| jac[i][r] * jac[i][c]).sum();
                a[r][c] = s;
                a[c][r] = s;
            }
            a[r][r] += damping;
        }
        let y = solve6(a, *err)?;
        for i in 0..n {
            dq[i] = if free[i] { (0..6).map(|r| jac[i][r] * y[r]).sum() } else { 0.0 };
        }
        if pull {
            // (I − Jᵀ A⁻¹ J) z with z = k (q_seed − q), on the free joints.
            let mut z = [0.0; MAX_DOF];
            for i in (0..n).filter(|&i| free[i]) {
                z[i] = gain * (seed[i] - q[i]);
            }
            let mut jz = [0.0; 6];
            for r in 0..6 {
                jz[r] = (0..n).map(|i| jac[i][r] * z[i]).sum();
            }
            let w = solve6(a, jz)?;
            for i in (0..n).filter(|&i| free[i]) {
                dq[i] += z[i] - (0..6).map(|r| jac[i][r] * w[r]).sum::<f64>();
            }
        }
        let mut blocked = false;
        for i in 0..n {
            if free[i] && ((q[i] <= prep.lo[i] + 1e-12 && dq[i] < 0.0) || (q[i] >= prep.hi[i] - 1e-12 && dq[i] > 0.0)) {
                free[i] = false;
                blocked = true;
            }
        }
        if !blocked {
            return Some(dq);
        }
    }
    Some(dq)
}

/// One Levenberg–Marquardt descent from `start`; returns the final `q` and
/// its `(position, orientation)` residual.
fn descend(chain: &Chain, prep: &Prepared, target: &Tf, start: &[f64], seed: &[f64], settings: &IkSettings) -> ([f64; MAX_DOF], (f64, f64)) {
    let n = chain.dof();
    let mut q = [0.0; MAX_DOF];
    for i in 0..n {
        q[i] = start[i].clamp(prep.lo[i], prep.hi[i]);
    }
    let mut f = frames(chain, &q[..n], &prep.origins, &prep.tip);
    let mut err = pose_error(target, &f.end_effector);
    let mut err_norm = norm(&err);
    // Damping λ² = ½‖e‖² + w̄ (Sugihara's error-dependent Levenberg–Marquardt,
    // IEEE T-RO 27(5), 2011): strong far from the solution and at singular
    // configurations, vanishing toward w̄ as e → 0. w̄ itself adapts as in
    // Levenberg–Marquardt (÷10 after a step that lowers the error, ×10 after
    // one that does not), so near-singular solutions converge fast too.
    let mut boost = 1.0;
    let mut pull = n > 6 && settings.null_space_gain > 0.0;
    // The pull acts while the pose error is large; the last steps are pure
    // least squares so the convergence to 1e-10 is not disturbed.
    for _ in 0..settings.iterations {
        if err_norm < 0.05 * IK_TOLERANCE {
            break;
        }
        // Columns (z × (p_E − p_i); z) for revolute, (z; 0) for prismatic joints.
        let mut jac = [[0.0; 6]; MAX_DOF];
        let pe = f.end_effector.p;
        for i in 0..n {
            let z = f.axes[i];
            jac[i] = match chain.elements[i].kind {
                JointKind::Revolute => {
                    let d = [pe[0] - f.points[i][0], pe[1] - f.points[i][1], pe[2] - f.points[i][2]];
                    [z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0], z[0], z[1], z[2]]
                }
                JointKind::Prismatic => [z[0], z[1], z[2], 0.0, 0.0, 0.0],
            };
        }
        let Some(mut dq) = step(&jac, &q, &err, seed, n, 0.5 * err_norm * err_norm + DAMPING_FLOOR * boost, pull && err_norm > 1e-6, settings.null_space_gain, prep) else { break };
        // A trust region: near a singularity the least-squares step is huge
        // and lands on another branch; no joint moves more than MAX_STEP.
        let biggest = dq[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if biggest > MAX_STEP {
            for v in &mut dq[..n] {
                *v *= MAX_STEP / biggest;
            }
        }
        // Backtracking along the step: it is a descent direction of ‖e‖², so
        // some fraction of it lowers the error unless q is a local minimum.
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..BACKTRACKS {
            let mut trial = q;
            for i in 0..n {
                trial[i] = (q[i] + alpha * dq[i]).clamp(prep.lo[i], prep.hi[i]);
            }
            let ft = frames(chain, &trial[..n], &prep.origins, &prep.tip);
            let et = pose_error(target, &ft.end_effector);
            let nt = norm(&et);

            if nt < err_norm {
                q = trial;
                f = ft;
                err = et;
                err_norm = nt;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if accepted {
            boost = (boost * 0.1).max(1e-7);
        } else if pull {
            pull = false; // the seed pull fights the last steps: finish without it
        } else {
            boost *= 10.0;
            if boost > 1e6 {
                break;
            }
        }
    }
    let residual = target.distance(&f.end_effector);
    (q, residual)
}

/// A bound on how far the end-effector can be from the first joint's point:
/// the lengths of every fixed offset after it plus the prismatic strokes.
fn reach_bound(chain: &Chain) -> f64 {
    let mut r = (chain.flange * chain.tool).translation.vector.norm();
    for (i, (e, l)) in chain.elements.iter().zip(chain.limits.joints()).enumerate() {
        if i > 0 {
            r += e.origin.translation.vector.norm();
        }
        if e.kind == JointKind::Prismatic {
            r += l.position_min.abs().max(l.position_max.abs()) + e.offset.abs();
        }
    }
    r
}

/// Numerical IK of `T_B_E = target`: the solution the seed descends to
/// (its branch), else the distinct solutions of up to three converging
/// restarts, nearest to the seed first. A target beyond the chain's
/// reach is [`IkError::Unreachable`]; no convergence from any start is
/// [`IkError::NotConverged`] with the best residual.
pub fn solve(chain: &Chain, target: &Isometry3<f64>, seed: &[f64], settings: &IkSettings) -> Result<Vec<JointVector>, IkError> {
    let n = chain.dof();
    let prep = Prepared::new(chain);
    let goal = Tf::from_iso(target);
    let first = (chain.base * chain.elements[0].origin).translation.vector;
    let distance = (target.translation.vector - first).norm();
    let bound = reach_bound(chain);
    if distance > bound + 1e-9 {
        return Err(IkError::Unreachable { distance_m: distance - bound });
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next_start = |k: usize, out: &mut [f64; MAX_DOF]| {
        for i in 0..n {
            out[i] = if k == 0 {
                0.5 * (prep.lo[i] + prep.hi[i])
            } else {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                prep.lo[i] + u * (prep.hi[i] - prep.lo[i])
            };
        }
    };
    let mut best = f64::INFINITY;
    let mut start = [0.0; MAX_DOF];
    start[..n].copy_from_slice(seed);
    let mut found: Vec<Vec<f64>> = Vec::new();
    for k in 0..=settings.restarts {
        if k > 0 {
            next_start(k - 1, &mut start);
        }
        let (q, (ep, er)) = descend(chain, &prep, &goal, &start[..n], seed, settings);
        if ep < IK_TOLERANCE && er < IK_TOLERANCE {
            if k == 0 {
                return Ok(vec![JointVector::from_column_slice(&q[..n])]);
            }
            found.push(q[..n].to_vec());
            if found.len() == 3 {
                break;
            }
        }
        best = best.min(ep + er);
    }
    if found.is_empty() {
        return Err(IkError::NotConverged { iterations: settings.iterations * (settings.restarts + 1), residual: best });
    }
    Ok(crate::ik::sort_dedupe(found, seed))
}
