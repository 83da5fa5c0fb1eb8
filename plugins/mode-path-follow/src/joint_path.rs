//! Joint path (§5.3.5): IK along the ruled surface, pose = curve point +
//! interpolated EE rotation, as an SDK [`JointPath`] in the path coordinate
//! `s = a` (normalised arc length, the parameter of eq. 5.4).
//!
//! * **Branch continuity**: every sample is solved with the previous
//!   sample's solution as seed, and the IK returns the solution nearest the
//!   seed (2π copies included); a step larger than
//!   [`JointPathOptions::max_jump`] is reported as a branch jump, not hidden.
//! * **Derivatives**: q'(a), q''(a) by second-order central differences of
//!   the closed-form IK, `q' ≈ (q₊ − q₋)/2h`, `q'' ≈ (q₊ − 2q + q₋)/h²` with
//!   `h =` [`JointPathOptions::fd_step`] (default 1e-3 of the path: truncation
//!   ~1e-7 relative, IK round-off ~1e-12/h² ≈ 1e-6), one-sided three-point
//!   formulas at a = 0 and a = 1. The poses are smooth in a (C² curve model,
//!   C² β spline), so this is accurate without differentiating the IK.
//! * **Singularity proximity**: the smallest singular value of the Jacobian
//!   with its linear rows divided by a characteristic length ℓ, per grid row.

use nalgebra::{DMatrix, Isometry3};
use rpar_sdk::{Frame, JointPath, JointTable, Pose, RobotModel};
use serde::{Deserialize, Serialize};

use crate::error::PathFollowError;

/// Options of [`joint_path`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointPathOptions {
    /// Number of segments N (2N + 1 rows).
    pub n_segments: usize,
    /// Finite-difference step h in a.
    pub fd_step: f64,
    /// Largest joint step (rad) accepted between neighbouring rows.
    pub max_jump: f64,
    /// Characteristic length ℓ (m) scaling the Jacobian's linear rows.
    pub length_scale: f64,
    /// σ_min below which a row counts as near-singular.
    pub singular_threshold: f64,
}

impl Default for JointPathOptions {
    fn default() -> Self {
        Self { n_segments: 100, fd_step: 1e-3, max_jump: rpar_mode_kit::BRANCH_JUMP_RAD, length_scale: 0.3, singular_threshold: 0.05 }
    }
}

/// Singularity proximity along the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SingularityReport {
    /// Smallest scaled singular value σ_min over all rows.
    pub min_sigma: f64,
    /// Where (a).
    pub at_a: f64,
    /// The joint that moves most in the direction of the weakest singular
    /// vector there (0-based): the joint "passing" the singularity.
    pub weakest_joint: usize,
    /// Ranges `(a_start, a_end)` where σ_min < the threshold.
    pub near_singular: Vec<(f64, f64)>,
    /// σ_min at every row (2N + 1).
    pub sigma: Vec<f64>,
}

/// A joint path with its diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub struct JointPathResult {
    /// The path for the optimiser.
    pub path: JointPath,
    /// Singularity proximity.
    pub singularity: SingularityReport,
    /// Largest joint step between neighbouring rows (rad).
    pub max_step: f64,
}

fn solve(robot: &dyn RobotModel, pose: &Isometry3<f64>, seed: &[f64], a: f64) -> Result<Vec<f64>, PathFollowError> {
    let target = Pose::new(Frame::Base, Frame::EndEffector, *pose);
    let sols = robot.ik(&target, seed).map_err(|source| PathFollowError::PathIk { a, source })?;
    let q = sols.into_iter().next().ok_or(PathFollowError::PathIk { a, source: rpar_sdk::IkError::Unreachable { distance_m: 0.0 } })?;
    Ok(q.as_slice().to_vec())
}

/// IK along `pose(a)`, a ∈ [0, 1], from `seed`.
pub fn joint_path(
    robot: &dyn RobotModel,
    pose: &dyn Fn(f64) -> Result<Isometry3<f64>, PathFollowError>,
    seed: &[f64],
    opts: &JointPathOptions,
) -> Result<JointPathResult, PathFollowError> {
    let n = opts.n_segments.max(1);
    let rows = 2 * n + 1;
    let ndof = robot.dof();
    if seed.len() != ndof {
        return Err(PathFollowError::InvalidInput(format!("seed has {} joints, robot has {ndof}", seed.len())));
    }
    let h = opts.fd_step;
    if !(h > 0.0 && h < 0.25 / n as f64) {
        return Err(PathFollowError::InvalidInput(format!("finite-difference step {h} must be in (0, 1/(4N))")));
    }
    let s: Vec<f64> = (0..rows).map(|k| k as f64 / (2 * n) as f64).collect();
    let mut q = Vec::with_capacity(rows);
    let mut prev = seed.to_vec();
    let mut max_step: f64 = 0.0;
    for (k, &a) in s.iter().enumerate() {
        let qk = solve(robot, &pose(a)?, &prev, a)?;
        if k > 0 {
            for j in 0..ndof {
                let jump = (qk[j] - prev[j]).abs();
                max_step = max_step.max(jump);
                if jump > opts.max_jump {
                    return Err(PathFollowError::BranchJump { a, joint: j, jump });
                }
            }
        }
        prev = qk.clone();
        q.push(qk);
    }
    let mut dq = Vec::with_capacity(rows);
    let mut ddq = Vec::with_capacity(rows);
    for (k, &a) in s.iter().enumerate() {
        let q0 = &q[k];
        let (d1, d2): (Vec<f64>, Vec<f64>) = if k == 0 || k == rows - 1 {
            // One-sided: q' = ∓(3q₀ − 4q₁ + q₂)/2h, q'' = (q₀ − 2q₁ + q₂)/h².
            let sign = if k == 0 { 1.0 } else { -1.0 };
            let q1 = solve(robot, &pose(a + sign * h)?, q0, a)?;
            let q2 = solve(robot, &pose(a + sign * 2.0 * h)?, &q1, a)?;
            (0..ndof)
                .map(|j| (sign * (-3.0 * q0[j] + 4.0 * q1[j] - q2[j]) / (2.0 * h), (q0[j] - 2.0 * q1[j] + q2[j]) / (h * h)))
                .unzip()
        } else {
            let qp = solve(robot, &pose(a + h)?, q0, a)?;
            let qm = solve(robot, &pose(a - h)?, q0, a)?;
            (0..ndof).map(|j| ((qp[j] - qm[j]) / (2.0 * h), (qp[j] - 2.0 * q0[j] + qm[j]) / (h * h))).unzip()
        };
        dq.push(d1);
        ddq.push(d2);
    }
    let singularity = singularity_report(robot, &s, &q, opts)?;
    let table = |t: &[Vec<f64>]| JointTable::from_rows(t).ok_or_else(|| PathFollowError::InvalidInput("empty joint table".into()));
    let path = JointPath::new(n, s, table(&q)?, table(&dq)?, table(&ddq)?)?;
    Ok(JointPathResult { path, singularity, max_step })
}

fn singularity_report(robot: &dyn RobotModel, s: &[f64], q: &[Vec<f64>], opts: &JointPathOptions) -> Result<SingularityReport, PathFollowError> {
    let mut sigma = Vec::with_capacity(q.len());
    let mut best = (f64::INFINITY, 0.0, 0usize);
    for (a, qk) in s.iter().zip(q) {
        let mut j: DMatrix<f64> = robot.jacobian(qk)?;
        for r in 0..3.min(j.nrows()) {
            j.row_mut(r).scale_mut(1.0 / opts.length_scale);
        }
        let svd = j.svd(false, true);
        let (imin, smin) = svd.singular_values.iter().copied().enumerate().fold((0, f64::INFINITY), |b, (i, v)| if v < b.1 { (i, v) } else { b });
        sigma.push(smin);
        if smin < best.0 {
            let joint = svd
                .v_t
                .as_ref()
                .map(|vt| vt.row(imin).iter().enumerate().fold((0, 0.0), |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b }).0)
                .unwrap_or(0);
            best = (smin, *a, joint);
        }
    }
    let mut near = Vec::new();
    let mut open: Option<f64> = None;
    for (k, (&a, &sg)) in s.iter().zip(&sigma).enumerate() {
        match (open, sg < opts.singular_threshold) {
            (None, true) => open = Some(a),
            (Some(a0), false) => {
                near.push((a0, s[k - 1]));
                open = None;
            }
            _ => {}
        }
    }
    if let Some(a0) = open {
        near.push((a0, 1.0));
    }
    Ok(SingularityReport { min_sigma: best.0, at_a: best.1, weakest_joint: best.2, near_singular: near, sigma })
}
