//! The discrete joint controller (§4.5.2, §5.3.6): PD with optional
//! gravity / friction feed-forward, or computed torque. The command is
//! computed once per control period from the measured state and held (zero
//! order hold) while the plant is integrated.

use rpar_sdk::{DynamicsTerms, RobotError, RobotModel, robot::sgn};
use serde::{Deserialize, Serialize};

/// Per-joint gains (the SDK's [`ControllerGains`](rpar_sdk::ControllerGains)):
/// for the PD laws Kp is in N·m/rad and Kd in N·m·s/rad; for
/// [`ControlLaw::ComputedTorque`] they are the outer-loop gains of the error
/// dynamics ë + Kd ė + Kp e = 0 (1/s², 1/s). A robot suggests its own
/// ([`RobotModel::default_gains`](rpar_sdk::RobotModel::default_gains)).
pub use rpar_sdk::ControllerGains as Gains;

/// Which control law turns the tracking error into a torque command.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlLaw {
    /// τ = Kp e + Kd ė (the thesis' PD, no model knowledge).
    #[default]
    Pd,
    /// τ = Kp e + Kd ė + G(q) (gravity feed-forward at the measured q).
    PdGravity,
    /// τ = Kp e + Kd ė + G(q) + F_c sgn(q̇_ref) + F_v q̇_ref (gravity and
    /// friction feed-forward; friction from the reference velocity, which
    /// does not chatter at rest).
    PdGravityFriction,
    /// τ = M(q)(q̈_ref + Kd ė + Kp e) + C(q, q̇) q̇ + G(q) + F(q̇_ref) (computed
    /// torque / inverse dynamics control; one RNE call; friction from the
    /// reference velocity).
    ComputedTorque,
}

/// The reference and measured state at one control instant.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<'a> {
    /// q_ref.
    pub q_ref: &'a [f64],
    /// q̇_ref.
    pub qd_ref: &'a [f64],
    /// q̈_ref.
    pub qdd_ref: &'a [f64],
    /// Measured q.
    pub q: &'a [f64],
    /// Measured q̇.
    pub qd: &'a [f64],
}

/// A controller: a law, its gains, and scratch space (allocated once).
#[derive(Clone, Debug)]
pub struct Controller {
    law: ControlLaw,
    gains: Gains,
    zeros: Vec<f64>,
    acc: Vec<f64>,
}

impl Controller {
    /// A controller for `gains.dof()` joints.
    pub fn new(law: ControlLaw, gains: Gains) -> Self {
        let n = gains.dof();
        Self { law, gains, zeros: vec![0.0; n], acc: vec![0.0; n] }
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The law.
    pub fn law(&self) -> ControlLaw {
        self.law
    }

    /// The (unsaturated) torque command into `tau` (once per control step).
    pub fn command(&mut self, robot: &dyn RobotModel, x: &ControlInput<'_>, tau: &mut [f64]) -> Result<(), RobotError> {
        let n = tau.len();
        let g = &self.gains;
        let pd = |j: usize| pd_term(g, x, j);
        match self.law {
            ControlLaw::Pd => {
                for (j, t) in tau.iter_mut().enumerate() {
                    *t = pd(j);
                }
            }
            ControlLaw::PdGravity | ControlLaw::PdGravityFriction => {
                // G(q): RNE at rest with zero acceleration, gravity only.
                let gravity = DynamicsTerms { gravity: true, friction: false };
                robot.rnea(x.q, &self.zeros, &self.zeros, gravity, tau)?;
                for (j, t) in tau.iter_mut().enumerate() {
                    *t += pd(j);
                }
                if self.law == ControlLaw::PdGravityFriction {
                    for (j, f) in robot.friction().iter().enumerate().take(n) {
                        tau[j] += f.coulomb * sgn(x.qd_ref[j]) + f.viscous * x.qd_ref[j];
                    }
                }
            }
            ControlLaw::ComputedTorque => {
                for (j, a) in self.acc.iter_mut().enumerate() {
                    *a = x.qdd_ref[j] + pd(j);
                }
                // Friction from the reference velocity, as in PdGravityFriction:
                // compensating sgn(measured q̇) chatters on the light wrist.
                robot.rnea(x.q, x.qd, &self.acc, DynamicsTerms { gravity: true, friction: false }, tau)?;
                for (j, f) in robot.friction().iter().enumerate().take(n) {
                    tau[j] += f.coulomb * sgn(x.qd_ref[j]) + f.viscous * x.qd_ref[j];
                }
            }
        }
        Ok(())
    }
}

/// Kp e + Kd ė of joint `j` (inlined into each law's loop).
#[inline(always)]
fn pd_term(g: &Gains, x: &ControlInput<'_>, j: usize) -> f64 {
    g.kp[j] * (x.q_ref[j] - x.q[j]) + g.kd[j] * (x.qd_ref[j] - x.qd[j])
}
