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
        // k[2s] = dq/dt, k[2s+1] = dq̇/dt of stage s. (Zipped iterators, no
        // index: this runs 3000 times per simulated second at 1 ms.)
        let [k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v] = &mut self.k;
        let (q, qd, tq, tqd) = (&mut self.q, &mut self.qd, &mut self.tq, &mut self.tqd);
        k1q.copy_from_slice(qd);
        robot.forward_dynamics_into(q, qd, tau, k1v)?;
        let mut stage = |c: f64, pq: &[f64], pv: &[f64], oq: &mut [f64], ov: &mut [f64]| {
            for ((((tq, tqd), q), qd), (pq, pv)) in tq.iter_mut().zip(tqd.iter_mut()).zip(q.iter()).zip(qd.iter()).zip(pq.iter().zip(pv)) {
                *tq = q + c * pq;
                *tqd = qd + c * pv;
            }
            robot.forward_dynamics_into(tq, tqd, tau, ov)?;
            oq.copy_from_slice(tqd);
            Ok::<(), RobotError>(())
        };
        stage(0.5 * h, k1q, k1v, k2q, k2v)?;
        stage(0.5 * h, k2q, k2v, k3q, k3v)?;
        stage(h, k3q, k3v, k4q, k4v)?;
        let c = h / 6.0;
        for ((q, (a, b)), (d, e)) in q.iter_mut().zip(k1q.iter().zip(k2q.iter())).zip(k3q.iter().zip(k4q.iter())) {
            *q += c * (a + 2.0 * b + 2.0 * d + e);
        }
        for ((qd, (a, b)), (d, e)) in qd.iter_mut().zip(k1v.iter().zip(k2v.iter())).zip(k3v.iter().zip(k4v.iter())) {
            *qd += c * (a + 2.0 * b + 2.0 * d + e);
        }
        Ok(())
    }
}
