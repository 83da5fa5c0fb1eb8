//! In-process round trips through the ABI: providers served with `own` and
//! called through their proxies exactly as across a library boundary.

use std::sync::Arc;

use nalgebra::{DMatrix, Isometry3};

use super::optimizer::{OptimizerServer, RemoteOptimizer, check_trajectory};
use super::robot::{RemoteRobot, RobotServer};
use super::wire::{Remote, own};
use crate::prelude::*;
use crate::{Friction, IkError, JointVector, LinkPoses, PlanError, RobotError};
use crate::robot::LinkGeometry;

/// A point mass of 2 kg on a vertical prismatic joint; `fk` panics at q > 10.
struct Lift {
    limits: Limits,
    friction: [Friction; 1],
}

fn lift() -> Lift {
    Lift { limits: Limits::new(vec![JointLimit::symmetric((0.0, 1.0), 1.0, 50.0)]).expect("valid"), friction: [Friction { coulomb: 0.5, viscous: 0.1 }] }
}

impl RobotModel for Lift {
    fn name(&self) -> &str {
        "lift"
    }
    fn dof(&self) -> usize {
        1
    }
    fn limits(&self) -> &Limits {
        &self.limits
    }
    fn friction(&self) -> &[Friction] {
        &self.friction
    }
    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        assert!(q[0] <= 10.0, "lift fk asked for q = {}", q[0]);
        let p = Isometry3::translation(0.0, 0.0, q[0]);
        Ok(LinkPoses { links: vec![p], flange: p, end_effector: p })
    }
    fn ik(&self, target: &Pose, _seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        // Deliberately unchecked: the proxy must refuse out-of-range answers.
        Ok(vec![JointVector::from_vec(vec![target.translation().z])])
    }
    fn jacobian(&self, _q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        Ok(DMatrix::from_column_slice(6, 1, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    }
    fn rnea(&self, _q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        let f = if terms.friction { self.friction[0].torque(qd[0]) } else { 0.0 };
        tau[0] = 2.0 * (qdd[0] + if terms.gravity { 9.81 } else { 0.0 }) + f;
        Ok(())
    }
    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        Vec::new()
    }
}

fn remote_lift() -> RemoteRobot {
    // SAFETY: the object was just given away by `own`.
    let remote = unsafe { Remote::owned(own::<RobotServer>(Box::new(lift())), Arc::from("robot/lift")) };
    RemoteRobot::connect(remote).expect("statics")
}

#[test]
fn a_robot_answers_through_the_boundary_as_it_does_directly() {
    let (direct, remote) = (lift(), remote_lift());
    assert_eq!((remote.name(), remote.dof()), ("lift", 1));
    assert_eq!(remote.limits(), direct.limits());
    for q in [0.0, 0.3, 0.9] {
        assert_eq!(remote.fk(&[q]).expect("fk"), direct.fk(&[q]).expect("fk"));
        assert_eq!(remote.mass_matrix(&[q]).expect("M"), direct.mass_matrix(&[q]).expect("M"));
        let (a, b) = (remote.path_dynamics(&[q], &[0.2], &[0.1]).expect("pd"), direct.path_dynamics(&[q], &[0.2], &[0.1]).expect("pd"));
        assert_eq!(a, b, "bit-identical: postcard keeps every f64 bit");
    }
    assert_eq!(remote.describe(), direct.describe());
}

#[test]
fn a_panic_in_the_plugin_is_a_typed_error_and_the_object_stays_usable() {
    let remote = remote_lift();
    let err = remote.fk(&[11.0]).expect_err("fk panics");
    let RobotError::Plugin(fault) = &err else { panic!("expected a plugin fault, got {err:?}") };
    assert_eq!((fault.provider.as_str(), fault.call.as_str()), ("robot/lift", "fk"));
    assert!(fault.message.contains("panicked") && fault.message.contains("q = 11"), "{fault}");
    assert!(remote.fk(&[0.5]).is_ok(), "the next call works");
}

#[test]
fn out_of_range_ik_answers_are_refused_by_the_host() {
    let remote = remote_lift();
    let inside = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(0.0, 0.0, 0.5));
    assert_eq!(remote.ik(&inside, &[0.0]).expect("in range")[0][0], 0.5);
    let outside = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(0.0, 0.0, 3.0));
    let err = remote.ik(&outside, &[0.0]).expect_err("q = 3 is outside [0, 1]");
    assert!(err.to_string().contains("outside [0, 1]"), "{err}");
}

/// Moves at a fixed ṡ² whatever the limits.
struct Fixed(f64);

impl Optimizer for Fixed {
    fn optimize(&self, robot: &dyn RobotModel, path: &JointPath, _: &Limits, _: &OptimizerParams) -> Result<Trajectory, PlanError> {
        // Uses the lent robot, so the call goes back across the boundary.
        robot.path_dynamics(path.q().row(0), path.dq().row(0), path.ddq().row(0))?;
        let mut b = vec![self.0; path.n_segments() + 1];
        (b[0], *b.last_mut().expect("N ≥ 1")) = (0.0, 0.0);
        let t = Trajectory::time_stamps(&b);
        Ok(Trajectory { duration: t[path.n_segments()], t, b, ..Default::default() })
    }
}

fn line_path() -> JointPath {
    // q(s) = 0.8 s on N = 4 segments: q' = 0.8.
    let n = 4;
    let s: Vec<f64> = (0..=2 * n).map(|k| k as f64 / (2 * n) as f64).collect();
    let q = JointTable::from_rows(&s.iter().map(|s| [0.8 * s]).collect::<Vec<_>>()).expect("rows");
    let dq = JointTable::from_rows(&vec![[0.8]; 2 * n + 1]).expect("rows");
    let ddq = JointTable::zeros(2 * n + 1, 1);
    JointPath::new(n, s, q, dq, ddq).expect("valid path")
}

#[test]
fn an_optimiser_gets_the_host_robot_and_its_answer_is_checked() {
    let path = line_path();
    let robot = lift();
    let make = |b| {
        // SAFETY: the object was just given away by `own`.
        RemoteOptimizer::new(unsafe { Remote::owned(own::<OptimizerServer>(Box::new(Fixed(b))), Arc::from("optimizer/fixed")) })
    };
    // ṡ² = 1: |q' ṡ| = 0.8 ≤ 1 and the torques stay far inside ±50.
    let ok = make(1.0).optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).expect("feasible");
    assert!(check_trajectory(&robot, &path, robot.limits(), &ok).is_ok());
    // ṡ² = 4: 0.8 · 2 = 1.6 > 1 rad/s, refused by the host whatever the plugin says.
    let err = make(4.0).optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).expect_err("too fast");
    assert!(matches!(&err, PlanError::Plugin(f) if f.message.contains("velocity")), "{err}");
}

#[test]
fn the_fingerprint_sees_layouts() {
    assert_eq!(super::layout_fingerprint(), super::layout_fingerprint());
    assert_eq!(super::header().layout, super::layout_fingerprint());
    assert_ne!(super::layout_fingerprint(), 0);
}

#[test]
fn the_trajectory_check_refuses_what_a_plugin_could_get_wrong() {
    let (path, robot) = (line_path(), lift());
    let good = Fixed(1.0).optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).expect("feasible");
    assert!(check_trajectory(&robot, &path, robot.limits(), &good).is_ok());
    let mut stalled = good.clone();
    stalled.b = vec![0.0; stalled.b.len()];
    stalled.duration = f64::INFINITY;
    assert!(check_trajectory(&robot, &path, robot.limits(), &stalled).is_err(), "ṡ = 0 everywhere never arrives");
    let mut shifted = good.clone();
    shifted.t[2] += 0.1;
    assert!(check_trajectory(&robot, &path, robot.limits(), &shifted).unwrap_err().contains("time stamps"));
    let mut bound = good.clone();
    bound.lower_bound = Some(good.duration * 2.0);
    assert!(check_trajectory(&robot, &path, robot.limits(), &bound).unwrap_err().contains("lower bound"));
    let mut table = good;
    table.qd = JointTable::zeros(3, 1);
    assert!(check_trajectory(&robot, &path, robot.limits(), &table).unwrap_err().contains("qd is 3 × 1"));
}
