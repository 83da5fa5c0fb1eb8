//! Joint controller gains a robot suggests for simulation (§4.5.2).

use serde::{Deserialize, Serialize};

/// Per-joint gains. For PD laws Kp is in N·m/rad and Kd in N·m·s/rad; for a
/// computed-torque law they are the outer-loop gains of the error dynamics
/// ë + Kd ė + Kp e = 0 (1/s², 1/s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerGains {
    /// Proportional gains, one per joint.
    pub kp: Vec<f64>,
    /// Derivative gains, one per joint.
    pub kd: Vec<f64>,
}

impl ControllerGains {
    /// The same gains on every one of `dof` joints.
    pub fn uniform(dof: usize, kp: f64, kd: f64) -> Self {
        Self { kp: vec![kp; dof], kd: vec![kd; dof] }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.kp.len()
    }

    /// Whether both vectors have `dof` finite, non-negative entries.
    pub fn fits(&self, dof: usize) -> bool {
        self.kp.len() == dof
            && self.kd.len() == dof
            && self.kp.iter().chain(&self.kd).all(|g| g.is_finite() && *g >= 0.0)
    }
}
