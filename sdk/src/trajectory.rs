//! The optimiser's result: a time parameterisation of a joint path.

use serde::{Deserialize, Serialize};

use crate::joint::JointTable;

/// A time-parameterised joint path (Table B-2 of the thesis).
///
/// Grid quantities have N+1 entries (`s`, `b`, `t`, `q`, `qd`); segment
/// quantities have N entries (`qdd`, `tau`: evaluated at segment midpoints,
/// where the optimiser imposes its constraints).
///
/// ```
/// use rpar_sdk::Trajectory;
///
/// // Constant ṡ = 1 over s ∈ [0, 1] takes one second.
/// let b = vec![1.0; 11];
/// let t = Trajectory::time_stamps(&b);
/// assert!((t[10] - 1.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Trajectory {
    /// Path coordinate at the grid points.
    pub s: Vec<f64>,
    /// b = ṡ² at the grid points.
    pub b: Vec<f64>,
    /// Time at the grid points (s); `t[0] = 0`.
    pub t: Vec<f64>,
    /// q at the grid points.
    pub q: JointTable,
    /// q̇ at the grid points.
    pub qd: JointTable,
    /// q̈ at the segment midpoints.
    pub qdd: JointTable,
    /// Joint torques at the segment midpoints.
    pub tau: JointTable,
    /// Total duration t_opt (s).
    pub duration: f64,
    /// E_opt = Σ Δt_i Σ_j τ_j²/τmax_j² (s).
    pub energy: f64,
    /// A certified lower bound on the time-optimal duration of the same
    /// discretised problem, when the optimiser provides one (s).
    pub lower_bound: Option<f64>,
    /// T*, the time-optimal duration of the same discretised problem (to the
    /// optimiser's stated accuracy), when the optimiser computes it (s).
    #[serde(default)]
    pub t_star: Option<f64>,
    /// Solver iterations used.
    pub iterations: usize,
}

impl Trajectory {
    /// Grid time stamps from b: Δt_i = 2Δs/(√b_i + √b_{i+1}) with Δs = 1/N.
    ///
    /// A segment with b_i = b_{i+1} = 0 would take forever: its Δt is `inf`.
    pub fn time_stamps(b: &[f64]) -> Vec<f64> {
        let n = b.len().saturating_sub(1).max(1) as f64;
        let mut t = Vec::with_capacity(b.len());
        let mut acc = 0.0;
        t.push(0.0);
        for w in b.windows(2) {
            acc += 2.0 / n / (w[0].max(0.0).sqrt() + w[1].max(0.0).sqrt());
            t.push(acc);
        }
        t
    }

    /// How much slower than the time-optimal T* this trajectory is,
    /// `(T − T*)/T*`.
    pub fn gap_to_t_star(&self) -> Option<f64> {
        self.t_star.filter(|t| *t > 0.0).map(|t| (self.duration - t) / t)
    }

    /// Relative gap to the certified lower bound, `(T − T_lb)/T_lb`.
    pub fn optimality_gap(&self) -> Option<f64> {
        self.lower_bound
            .filter(|lb| *lb > 0.0)
            .map(|lb| (self.duration - lb) / lb)
    }
}
