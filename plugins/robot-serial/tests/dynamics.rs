//! RNE against independent formulations: energy balance, CRBA, forward dynamics, path coefficients.

mod common;

use common::{panda_like, random_q, random_vec, rng, scorbot, scorbot_with_everything, ur5, ur5_continuous_damped};
use rand::RngExt;
use rpar_robot_serial::SerialRobot;
use rpar_sdk::{DynamicsTerms, RobotModel};

/// A smooth joint trajectory q(t) = c + A sin(ω t + φ) with derivatives.
struct Traj {
    c: Vec<f64>,
    a: Vec<f64>,
    w: Vec<f64>,
    p: Vec<f64>,
}

impl Traj {
    fn random(r: &dyn RobotModel, g: &mut rand_chacha::ChaCha8Rng) -> Self {
        let n = r.dof();
        Self {
            c: random_q(r, g),
            a: random_vec(n, 0.8, g),
            w: (0..n).map(|_| g.random_range(0.5..3.0)).collect(),
            p: random_vec(n, 3.0, g),
        }
    }
    fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.c.len();
        let q = (0..n).map(|i| self.c[i] + self.a[i] * (self.w[i] * t + self.p[i]).sin()).collect();
        let qd = (0..n).map(|i| self.a[i] * self.w[i] * (self.w[i] * t + self.p[i]).cos()).collect();
        let qdd = (0..n).map(|i| -self.a[i] * self.w[i] * self.w[i] * (self.w[i] * t + self.p[i]).sin()).collect();
        (q, qd, qdd)
    }
}

fn energy(r: &SerialRobot, q: &[f64], qd: &[f64]) -> f64 {
    r.kinetic_energy(q, qd).expect("T") + r.potential_energy(q).expect("V")
}

/// Every robot the dynamics checks run on: the Scorbot (D-H), the UR5
/// (URDF, 6 axes; also with a continuous joint, damping and friction) and
/// the Panda-like 7-axis tree with its fingers locked.
fn robots() -> Vec<SerialRobot> {
    vec![scorbot(), scorbot_with_everything(), ur5(), ur5_continuous_damped(), panda_like(0.02)]
}

#[test]
fn energy_balance_along_random_smooth_trajectories() {
    // τ·q̇ = d/dt(T + V) + Σ(F_c|q̇| + F_v q̇²); d/dt by a central difference
    // with h = 1e-4 s (truncation ~h²·E''' ≈ 1e-7 W): tolerance 1e-6 W + 1e-6·|τ·q̇|.
    for robot in robots() {
        let mut g = rng(1);
        for _ in 0..20 {
            let tr = Traj::random(&robot, &mut g);
            for k in 0..20 {
                let t = 0.1 * k as f64;
                let (q, qd, qdd) = tr.at(t);
                let tau = robot.inverse_dynamics(&q, &qd, &qdd).expect("rne");
                let power: f64 = tau.iter().zip(&qd).map(|(a, b)| a * b).sum();
                let h = 1e-4;
                let (qa, qda, _) = tr.at(t + h);
                let (qb, qdb, _) = tr.at(t - h);
                let de = (energy(&robot, &qa, &qda) - energy(&robot, &qb, &qdb)) / (2.0 * h);
                let fric: f64 = robot
                    .friction()
                    .iter()
                    .zip(&qd)
                    .map(|(f, v)| f.coulomb * v.abs() + f.viscous * v * v)
                    .sum();
                let err = (power - de - fric).abs();
                assert!(err < 1e-6 + 1e-6 * power.abs(), "t = {t}: τ·q̇ = {power}, dE/dt = {de}, friction = {fric}");
            }
        }
    }
}

#[test]
fn crba_is_spd_and_equals_rne_columns() {
    for robot in robots() {
        let n = robot.dof();
        let mut g = rng(2);
        for _ in 0..200 {
            let q = random_q(&robot, &mut g);
            let m = robot.mass_matrix(&q).expect("crba");
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                let mut col = vec![0.0; n];
                robot.rnea(&q, &vec![0.0; n], &e, DynamicsTerms::INERTIAL, &mut col).expect("rne");
                for i in 0..n {
                    assert!((m[(i, j)] - col[i]).abs() < 1e-12, "M[{i},{j}] = {} vs RNE {}", m[(i, j)], col[i]);
                    assert!((m[(i, j)] - m[(j, i)]).abs() < 1e-15);
                }
            }
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(eig.iter().all(|&l| l > 1e-6), "{eig}");
        }
    }
}

#[test]
fn forward_of_inverse_dynamics_is_identity() {
    for robot in robots() {
        let n = robot.dof();
        let mut g = rng(3);
        for _ in 0..500 {
            let q = random_q(&robot, &mut g);
            let qd = random_vec(n, 1.0, &mut g);
            let qdd = random_vec(n, 3.0, &mut g);
            let tau = robot.inverse_dynamics(&q, &qd, &qdd).expect("rne");
            let back = robot.forward_dynamics(&q, &qd, tau.as_slice()).expect("fd");
            for i in 0..n {
                assert!((back[i] - qdd[i]).abs() < 1e-9, "{back} vs {qdd:?}");
            }
            // The in-place form writes the same values whatever the output
            // buffer held (only its length is checked).
            let mut out = vec![f64::NAN; n];
            robot.forward_dynamics_into(&q, &qd, tau.as_slice(), &mut out).expect("fd into a NaN-filled buffer");
            assert_eq!(out.as_slice(), back.as_slice());
        }
        let mut short = vec![0.0; n - 1];
        assert!(matches!(
            robot.forward_dynamics_into(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n], &mut short),
            Err(rpar_sdk::RobotError::DofMismatch { what: "qdd", .. })
        ));
    }
}

#[test]
fn coulomb_uses_sgn_zero_and_terms_switch() {
    let robot = scorbot();
    let q = [0.1, -0.4, 0.6, 0.2, 0.0];
    let mut all = [0.0; 5];
    let mut nof = [0.0; 5];
    let mut nog = [0.0; 5];
    let qd = [0.0, 0.5, -0.5, 0.0, 1e-300];
    robot.rnea(&q, &qd, &[0.0; 5], DynamicsTerms::ALL, &mut all).expect("rne");
    robot.rnea(&q, &qd, &[0.0; 5], DynamicsTerms { gravity: true, friction: false }, &mut nof).expect("rne");
    robot.rnea(&q, &qd, &[0.0; 5], DynamicsTerms { gravity: false, friction: true }, &mut nog).expect("rne");
    let expect = [0.0, 1.0, -1.0, 0.0, 1.0];
    for i in 0..5 {
        assert!((all[i] - nof[i] - expect[i]).abs() < 1e-12, "joint {i}");
    }
    // Gravity holding torque of the shoulder at q2 = 0 (arm horizontal): 22–27 N·m.
    let mut g0 = [0.0; 5];
    robot.rnea(&[0.0; 5], &[0.0; 5], &[0.0; 5], DynamicsTerms { gravity: true, friction: false }, &mut g0).expect("rne");
    assert!(g0[1].abs() > 22.0 && g0[1].abs() < 28.0, "{g0:?}");
    assert!(nog.iter().all(|v| v.is_finite()));
    // Bad input is an error, never a panic.
    assert!(robot.rnea(&[f64::NAN; 5], &qd, &[0.0; 5], DynamicsTerms::ALL, &mut all).is_err());
    assert!(robot.rnea(&q, &qd, &[0.0; 4], DynamicsTerms::ALL, &mut all).is_err());
    assert!(robot.rnea(&q, &qd, &[0.0; 5], DynamicsTerms::ALL, &mut [0.0; 2]).is_err());
}

#[test]
fn path_dynamics_reproduces_rne_along_a_path() {
    // τ(q, q' ṡ, q'' ṡ² + q' s̈) = m s̈ + c ṡ² + g + v ṡ for ṡ > 0.
    for robot in robots() {
        let n = robot.dof();
        let mut g = rng(4);
        for _ in 0..500 {
            let q = random_q(&robot, &mut g);
            let dq = random_vec(n, 1.0, &mut g);
            let ddq = random_vec(n, 2.0, &mut g);
            let sd: f64 = g.random_range(0.01..2.0);
            let sdd: f64 = g.random_range(-3.0..3.0);
            let pd = robot.path_dynamics(&q, &dq, &ddq).expect("path");
            let qd: Vec<f64> = dq.iter().map(|v| v * sd).collect();
            let qdd: Vec<f64> = (0..n).map(|i| ddq[i] * sd * sd + dq[i] * sdd).collect();
            let tau = robot.inverse_dynamics(&q, &qd, &qdd).expect("rne");
            let b = sd * sd;
            for i in 0..n {
                let t = pd.m[i] * sdd + pd.c[i] * b + pd.g[i] + pd.v[i] * b.sqrt();
                assert!((t - tau[i]).abs() < 1e-10, "joint {i}: {t} vs {}", tau[i]);
            }
            // And agrees with the SDK's three-pass default formulation.
            let mut m = vec![0.0; n];
            robot.rnea(&q, &vec![0.0; n], &dq, DynamicsTerms::INERTIAL, &mut m).expect("rne");
            for (mi, pdm) in m.iter().zip(&pd.m) {
                assert!((mi - pdm).abs() < 1e-12);
            }
        }
    }
}
