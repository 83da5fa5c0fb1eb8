//! Table B-2: the trajectory quantities from a solution b.

use rpar_sdk::{JointPath, JointTable, Trajectory};

use crate::coefficients::{PathCoefficients, Sampling};

/// Builds the [`Trajectory`] for `b` on `path`.
///
/// * `s`, `b`, `t`, `q`, `qd = q'(s_i)·√b_i` at the N+1 grid points;
/// * `qdd = q' a_i + q'' b_s` and `tau = m a_i + c b_s + g + v √b_s` at the N
///   samples of `coef`: segment midpoints (b_s = b̄_i, barrier method) or grid
///   points s_0 … s_{N−1} (b_s = b_i, reachability), with
///   `a_i = (b_{i+1} − b_i)/(2Δs)`;
/// * `duration = Σ 2Δs/(√b_i + √b_{i+1})`;
/// * `energy = Σ Δt_i Σ_j τ_j² W_j` with `W_j = 1/τ̄_j²` for τ_j ≥ 0 and
///   `1/τ̲_j²` below (equal to Table B-2's `W_tau` for symmetric bounds).
#[allow(clippy::needless_range_loop)] // grid index i addresses b, the path rows and the tables
pub fn build_trajectory(path: &JointPath, coef: &PathCoefficients, b: &[f64], iterations: usize, lower_bound: Option<f64>) -> Trajectory {
    let n = path.n_segments();
    let ndof = path.ndof();
    let ds = 1.0 / n as f64;
    let t = Trajectory::time_stamps(b);
    let mut q = JointTable::zeros(n + 1, ndof);
    let mut qd = JointTable::zeros(n + 1, ndof);
    for i in 0..=n {
        q.row_mut(i).copy_from_slice(path.grid_q(i));
        let dq = path.dq().row(2 * i);
        let rb = b[i].max(0.0).sqrt();
        for (o, d) in qd.row_mut(i).iter_mut().zip(dq) {
            *o = d * rb;
        }
    }
    let mut qdd = JointTable::zeros(n, ndof);
    let mut tau = JointTable::zeros(n, ndof);
    let mut energy = 0.0;
    for i in 0..n {
        let a = (b[i + 1] - b[i]) / (2.0 * ds);
        let bs = match coef.sampling {
            Sampling::Midpoints => 0.5 * (b[i] + b[i + 1]),
            Sampling::GridPoints => b[i],
        };
        let dt = t[i + 1] - t[i];
        let mut e = 0.0;
        for j in 0..ndof {
            let k = i * ndof + j;
            qdd.row_mut(i)[j] = coef.dq[k] * a + coef.ddq[k] * bs;
            let tj = coef.torque(i, j, a, bs);
            tau.row_mut(i)[j] = tj;
            let bound = if tj >= 0.0 { coef.tau_max[j] } else { coef.tau_min[j] };
            e += tj * tj / (bound * bound);
        }
        energy += dt * e;
    }
    let duration = t.last().copied().unwrap_or(0.0);
    Trajectory {
        s: (0..=n).map(|i| i as f64 * ds).collect(),
        b: b.to_vec(),
        t,
        q,
        qd,
        qdd,
        tau,
        duration,
        energy,
        lower_bound,
        t_star: None,
        iterations,
    }
}

/// Joint velocities q'(s_{i+½})·√b̄_i at the segment midpoints, where the
/// barrier method imposes the velocity bound (N rows).
pub fn midpoint_velocities(path: &JointPath, b: &[f64]) -> JointTable {
    let n = path.n_segments();
    let mut out = JointTable::zeros(n, path.ndof());
    for i in 0..n {
        let rb = (0.5 * (b[i] + b[i + 1])).max(0.0).sqrt();
        for (o, d) in out.row_mut(i).iter_mut().zip(path.dq().row(2 * i + 1)) {
            *o = d * rb;
        }
    }
    out
}
