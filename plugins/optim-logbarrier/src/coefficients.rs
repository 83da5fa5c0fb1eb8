//! Path coefficients (eq. 4.15–4.18) and input validation.
//!
//! Along a joint path q(s) with b = ṡ², a = s̈ the actuator torque is
//! `τ = m(s)·a + c(s)·b + g(s) + v(s)·√b` with `m = M q'`,
//! `c = M q'' + C(q, q') q'`, `g = F_c sgn(q') + G` and `v = F_v q'`
//! (viscous friction, zero for most models). They are evaluated once per
//! sample, at the segment midpoints for the barrier method (row 2i+1 of the
//! [`JointPath`]) or at the grid points for reachability (row 2i).

use rpar_sdk::error::Constraint;
use rpar_sdk::{JointPath, Limits, PathDynamics, PlanError, RobotError, RobotModel};

/// Where the coefficients are sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// N samples at the segment midpoints s_{i+½} (barrier formulation).
    Midpoints,
    /// N+1 samples at the grid points s_i (reachability formulation).
    GridPoints,
}

/// The coefficients m, c, g, v and q', q'' at every sample, with the bounds.
///
/// Storage is row-major: sample `k`, joint `j` at index `k·ndof + j`.
#[derive(Clone, Debug, PartialEq)]
pub struct PathCoefficients {
    /// Where the samples are.
    pub sampling: Sampling,
    /// Number of segments N.
    pub n_segments: usize,
    /// Number of joints.
    pub ndof: usize,
    /// m(s) = M q' (eq. 4.16).
    pub m: Vec<f64>,
    /// c(s) = M q'' + C q' (eq. 4.17).
    pub c: Vec<f64>,
    /// g(s) = F_c sgn(q') + G (eq. 4.18).
    pub g: Vec<f64>,
    /// v(s) = F_v q' (viscous friction).
    pub v: Vec<f64>,
    /// q'(s).
    pub dq: Vec<f64>,
    /// q''(s).
    pub ddq: Vec<f64>,
    /// Lower torque bounds τ̲_j.
    pub tau_min: Vec<f64>,
    /// Upper torque bounds τ̄_j.
    pub tau_max: Vec<f64>,
    /// Velocity bounds q̇max_j.
    pub vel_max: Vec<f64>,
}

/// Checks that robot, path and limits agree and that the limits are sane.
pub fn validate_inputs(robot: &dyn RobotModel, path: &JointPath, limits: &Limits) -> Result<(), PlanError> {
    let n = robot.dof();
    if path.ndof() != n {
        return Err(PlanError::Robot(RobotError::DofMismatch { what: "joint path", expected: n, got: path.ndof() }));
    }
    if limits.dof() != n {
        return Err(PlanError::Robot(RobotError::DofMismatch { what: "limits", expected: n, got: limits.dof() }));
    }
    // Limits may have been deserialised without validation: check again.
    for l in limits.joints() {
        if !(l.velocity_max.is_finite() && l.velocity_max > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "velocity_max",
                value: l.velocity_max,
                reason: "every joint's velocity bound must be finite and > 0",
            });
        }
        if !(l.torque_min.is_finite() && l.torque_max.is_finite() && l.torque_min < 0.0 && l.torque_max > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "torque bounds",
                value: if l.torque_max > 0.0 { l.torque_min } else { l.torque_max },
                reason: "every joint needs finite torque_min < 0 < torque_max",
            });
        }
    }
    Ok(())
}

/// The largest κ_τ or κ_v accepted.
pub const MAX_KAPPA: f64 = 1e6;

/// Checks κ_τ, κ_v, b_start, b_end, the iteration cap and the tolerance.
pub fn validate_params(p: &rpar_sdk::OptimizerParams) -> Result<(), PlanError> {
    let pos = |name, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(PlanError::InvalidParameter { name, value, reason: "must be finite and > 0" })
        }
    };
    // A barrier weight is a trade-off factor of order 1 (the ladder spans
    // 0.01 … 2.51); beyond 1e6 the barrier swamps the time term and the
    // Hessian overflows.
    for (name, value) in [("kappa_tau", p.kappa_tau), ("kappa_v", p.kappa_v)] {
        pos(name, value)?;
        if value > MAX_KAPPA {
            return Err(PlanError::InvalidParameter { name, value, reason: "must be ≤ 1e6" });
        }
    }
    pos("tolerance", p.tolerance)?;
    for (name, value) in [("b_start", p.b_start), ("b_end", p.b_end)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(PlanError::InvalidParameter { name, value, reason: "must be finite and ≥ 0" });
        }
    }
    if p.max_iterations == 0 {
        return Err(PlanError::InvalidParameter { name: "max_iterations", value: 0.0, reason: "must be ≥ 1" });
    }
    Ok(())
}

impl PathCoefficients {
    /// Evaluates the coefficients along `path` (validated against robot and limits).
    pub fn evaluate(
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        sampling: Sampling,
    ) -> Result<Self, PlanError> {
        let mut out = Self::empty(sampling);
        out.evaluate_into(robot, path, limits, sampling, &mut PathDynamics::default())?;
        Ok(out)
    }

    /// No samples, no joints (a buffer for [`Self::evaluate_into`]).
    pub(crate) fn empty(sampling: Sampling) -> Self {
        Self {
            sampling,
            n_segments: 0,
            ndof: 0,
            m: Vec::new(),
            c: Vec::new(),
            g: Vec::new(),
            v: Vec::new(),
            dq: Vec::new(),
            ddq: Vec::new(),
            tau_min: Vec::new(),
            tau_max: Vec::new(),
            vel_max: Vec::new(),
        }
    }

    /// [`Self::evaluate`] into `self`, reusing its buffers (and `pd`, the
    /// robot's output buffer): no allocation once the buffers are large
    /// enough. On error `self` holds partial data.
    pub(crate) fn evaluate_into(
        &mut self,
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        sampling: Sampling,
        pd: &mut PathDynamics,
    ) -> Result<(), PlanError> {
        validate_inputs(robot, path, limits)?;
        let ndof = robot.dof();
        let n_segments = path.n_segments();
        let (count, row_of): (usize, fn(usize) -> usize) = match sampling {
            Sampling::Midpoints => (n_segments, |k| 2 * k + 1),
            Sampling::GridPoints => (n_segments + 1, |k| 2 * k),
        };
        self.sampling = sampling;
        self.n_segments = n_segments;
        self.ndof = ndof;
        for vec in [&mut self.m, &mut self.c, &mut self.g, &mut self.v, &mut self.dq, &mut self.ddq] {
            vec.clear();
            vec.reserve(count * ndof);
        }
        let out = self;
        let joints = limits.joints();
        out.tau_min.clear();
        out.tau_min.extend(joints.iter().map(|l| l.torque_min));
        out.tau_max.clear();
        out.tau_max.extend(joints.iter().map(|l| l.torque_max));
        out.vel_max.clear();
        out.vel_max.extend(joints.iter().map(|l| l.velocity_max));
        // One reusable buffer: models that override `fill_path_dynamics`
        // (rpar-robot-serial does) evaluate without allocating.
        for k in 0..count {
            let r = row_of(k);
            let (q, dq, ddq) = (path.q().row(r), path.dq().row(r), path.ddq().row(r));
            robot.fill_path_dynamics(q, dq, ddq, pd)?;
            for (what, vec) in [("m(s)", &pd.m), ("c(s)", &pd.c), ("g(s)", &pd.g), ("v(s)", &pd.v)] {
                if vec.len() != ndof {
                    return Err(PlanError::Robot(RobotError::DofMismatch { what, expected: ndof, got: vec.len() }));
                }
                if let Some(index) = vec.iter().position(|x| !x.is_finite()) {
                    return Err(PlanError::Robot(RobotError::NotFinite { what, index, value: vec[index] }));
                }
            }
            out.m.extend_from_slice(pd.m.as_slice());
            out.c.extend_from_slice(pd.c.as_slice());
            out.g.extend_from_slice(pd.g.as_slice());
            out.v.extend_from_slice(pd.v.as_slice());
            out.dq.extend_from_slice(dq);
            out.ddq.extend_from_slice(ddq);
        }
        Ok(())
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        [&self.m, &self.c, &self.g, &self.v, &self.dq, &self.ddq, &self.tau_min, &self.tau_max, &self.vel_max]
            .iter()
            .map(|v| v.capacity())
            .sum::<usize>()
            * size_of::<f64>()
    }

    /// Number of samples (N or N+1).
    pub fn samples(&self) -> usize {
        self.m.len().checked_div(self.ndof).unwrap_or(0)
    }

    /// Whether any viscous coefficient is non-zero.
    pub fn has_viscous(&self) -> bool {
        self.v.iter().any(|v| *v != 0.0)
    }

    /// Torque at sample `k`, joint `j` for given a, b (eq. 4.15 with viscous term).
    pub fn torque(&self, k: usize, j: usize, a: f64, b: f64) -> f64 {
        let i = k * self.ndof + j;
        self.m[i] * a + self.c[i] * b + self.g[i] + self.v[i] * b.max(0.0).sqrt()
    }

    /// The worst static excess: joint, sample and by how much |g| leaves the
    /// torque range, if it does anywhere (gravity/Coulomb alone).
    pub fn worst_gravity_excess(&self) -> Option<(usize, usize, f64)> {
        let mut worst: Option<(usize, usize, f64)> = None;
        for k in 0..self.samples() {
            for j in 0..self.ndof {
                let g = self.g[k * self.ndof + j];
                let e = (g - self.tau_max[j]).max(self.tau_min[j] - g);
                if e > 0.0 && worst.is_none_or(|w| e > w.2) {
                    worst = Some((j, k, e));
                }
            }
        }
        worst
    }

    /// The typed error for a static excess at (joint, sample): the run of
    /// consecutive samples around it where the same joint's g is out of range.
    pub fn gravity_error(&self, joint: usize, sample: usize, excess: f64) -> PlanError {
        let out = |k: usize| {
            let g = self.g[k * self.ndof + joint];
            g > self.tau_max[joint] || g < self.tau_min[joint]
        };
        let mut first = sample;
        while first > 0 && out(first - 1) {
            first -= 1;
        }
        let mut last = sample;
        while last + 1 < self.samples() && out(last + 1) {
            last += 1;
        }
        PlanError::Infeasible { first_segment: first, last_segment: last, joint, constraint: Constraint::Torque, excess }
    }
}
