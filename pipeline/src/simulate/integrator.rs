//! Integration of the plant q̈ = FD(q, q̇, τ) (the robot's forward dynamics,
//! all terms, `RobotModel::forward_dynamics_into`: no allocation per
//! evaluation) over one sub-step h with τ held constant.

use rpar_sdk::{RobotError, RobotModel};
use serde::{Deserialize, Serialize};

/// The integration scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta on x = (q, q̇): four forward-dynamics
    /// evaluations per sub-step, error O(h⁴).
    #[default]
    Rk4,
    /// Semi-implicit (symplectic) Euler: q̇ ← q̇ + h q̈(q, q̇), q ← q + h q̇.
    /// One evaluation per sub-step; first order, but bounded energy error.
    SemiImplicitEuler,
}

/// The plant state and scratch buffers of the integrator.
#[derive(Clone, Debug)]
pub struct State {
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    k: [Vec<f64>; 8],
    tq: Vec<f64>,
    tqd: Vec<f64>,
}

impl State {
    /// A state at (q, q̇).
    pub fn new(q: &[f64], qd: &[f64]) -> Self {
        let n = q.len();
        Self {
            q: q.to_vec(),
            qd: qd.to_vec(),
            k: std::array::from_fn(|_| vec![0.0; n]),
            tq: vec![0.0; n],
            tqd: vec![0.0; n],
        }
    }

    /// Advances by `h` with the torque `tau` held.
    pub fn step(&mut self, robot: &dyn RobotModel, scheme: Integrator, tau: &[f64], h: f64) -> Result<(), RobotError> {
        match scheme {
            Integrator::SemiImplicitEuler => {
                let a = &mut self.k[1];
                robot.forward_dynamics_into(&self.q, &self.qd, tau, a)?;
                for ((q, qd), a) in self.q.iter_mut().zip(self.qd.iter_mut()).zip(a.iter()) {
                    *qd += h * a;
                    *q += h * *qd;
                }
            }
            Integrator::Rk4 => self.rk4(robot, tau, h)?,
        }
        Ok(())
    }

    fn rk4(&mut self, robot: &dyn RobotModel, tau: &[f64], h: f64) -> Result<(), RobotError> {
        let n = self.q.len();
        // k[2s] = dq/dt, k[2s+1] = dq̇/dt of stage s.
        let [k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v] = &mut self.k;
        k1q.copy_from_slice(&self.qd);
        robot.forward_dynamics_into(&self.q, &self.qd, tau, k1v)?;
        for (stage, c) in [(1usize, 0.5 * h), (2, 0.5 * h), (3, h)] {
            let (pq, pv) = match stage {
                1 => (&*k1q, &*k1v),
                2 => (&*k2q, &*k2v),
                _ => (&*k3q, &*k3v),
            };
            for j in 0..n {
                self.tq[j] = self.q[j] + c * pq[j];
                self.tqd[j] = self.qd[j] + c * pv[j];
            }
            let (oq, ov) = match stage {
                1 => (&mut *k2q, &mut *k2v),
                2 => (&mut *k3q, &mut *k3v),
                _ => (&mut *k4q, &mut *k4v),
            };
            robot.forward_dynamics_into(&self.tq, &self.tqd, tau, ov)?;
            oq.copy_from_slice(&self.tqd);
        }
        for j in 0..n {
            self.q[j] += h / 6.0 * (k1q[j] + 2.0 * k2q[j] + 2.0 * k3q[j] + k4q[j]);
            self.qd[j] += h / 6.0 * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
        }
        Ok(())
    }
}
