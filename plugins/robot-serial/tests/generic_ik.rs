//! Numerical IK on 6- and 7-axis arms: 10⁴ random reachable poses each,
//! solved to 1e-9 m / 1e-9 rad inside the joint ranges from a nearby seed,
//! the generating branch recovered; unreachable poses give typed errors.

mod common;

use common::{panda_like, random_q, rng, ur5};
use rand::RngExt;
use rpar_robot_serial::SerialRobot;
use rpar_sdk::{Frame, IkError, Pose, RobotModel};

const POSES: usize = 10_000;

/// Solves `POSES` poses of `robot` from seeds within ±`spread` rad of the
/// generating configuration; returns the largest joint distance between a
/// solution and its generating configuration and how many solutions are
/// that configuration (to 1e-6 rad).
fn round_trip(robot: &SerialRobot, spread: f64, seed: u64) -> (f64, usize) {
    let mut g = rng(seed);
    let limits = robot.limits().joints().to_vec();
    let mut worst_branch: f64 = 0.0;
    let mut same = 0;
    for k in 0..POSES {
        let q = random_q(robot, &mut g);
        let seed_q: Vec<f64> = q.iter().zip(&limits).map(|(v, l)| (v + g.random_range(-spread..=spread)).clamp(l.position_min, l.position_max)).collect();
        let target = robot.fk(&q).expect("fk").end_effector;
        let pose = Pose::new(Frame::Base, Frame::EndEffector, target);
        let sols = robot.ik(&pose, &seed_q).unwrap_or_else(|e| panic!("pose {k}: q = {q:?}, seed {seed_q:?}: {e}"));
        let s = sols[0].as_slice();
        for (v, l) in s.iter().zip(&limits) {
            assert!(l.contains_position(*v), "pose {k}: {v} outside [{}, {}]", l.position_min, l.position_max);
        }
        let reached = robot.fk(s).expect("fk").end_effector;
        let (ep, er) = ((reached.translation.vector - target.translation.vector).norm(), reached.rotation.angle_to(&target.rotation));
        assert!(ep < 1e-9 && er < 1e-9, "pose {k}: residual {ep} m, {er} rad");
        let d = s.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        worst_branch = worst_branch.max(d);
        same += usize::from(d < 1e-6);
    }
    (worst_branch, same)
}

#[test]
fn ur5_solves_10000_poses_on_the_generating_branch() {
    // A 6-axis arm has isolated solutions: from a seed within ±0.05 rad the
    // generating configuration itself comes back, except next to a
    // singularity (wrist q5 ≈ 0, ±π; elbow folded), where branches meet and
    // the seed may lie across: there a neighbour on the same side is found.
    let (worst, same) = round_trip(&ur5(), 0.05, 51);
    assert!(same >= POSES - POSES / 200, "only {same} of {POSES} solutions are the generating configuration");
    assert!(worst < 0.25, "a solution left the generating branch by {worst} rad");
}

#[test]
fn panda_like_solves_10000_poses_near_the_seed() {
    // Seven axes: a one-parameter family of solutions; the null-space pull
    // keeps the one next to the seed, so the elbow stays where it was.
    let (worst, _) = round_trip(&panda_like(0.02), 0.05, 52);
    assert!(worst < 0.25, "a solution moved {worst} rad away from the generating configuration");
}

#[test]
fn far_seeds_mostly_converge_through_restarts() {
    for (robot, floor) in [(ur5(), 0.97), (panda_like(0.02), 0.97)] {
        let mut g = rng(53);
        let n = robot.dof();
        let trials = 300;
        let mut solved = 0;
        for _ in 0..trials {
            let q = random_q(&robot, &mut g);
            let pose = Pose::new(Frame::Base, Frame::EndEffector, robot.fk(&q).expect("fk").end_effector);
            match robot.ik(&pose, &vec![0.0; n]) {
                Ok(sols) => {
                    let t = robot.fk(sols[0].as_slice()).expect("fk").end_effector;
                    assert!((t.translation.vector - pose.iso.translation.vector).norm() < 1e-9);
                    solved += 1;
                }
                Err(IkError::NotConverged { residual, .. }) => assert!(residual.is_finite()),
                Err(e) => panic!("reachable pose gave {e}"),
            }
        }
        let rate = f64::from(solved) / f64::from(trials);
        assert!(rate >= floor, "{}: {solved}/{trials} from a zero seed", robot.name());
    }
}

#[test]
fn unreachable_poses_give_typed_errors() {
    for robot in [ur5(), panda_like(0.02)] {
        let n = robot.dof();
        let mut far = robot.fk(&vec![0.0; n]).expect("fk").end_effector;
        far.translation.vector.x += 3.0;
        match robot.ik(&Pose::new(Frame::Base, Frame::EndEffector, far), &vec![0.0; n]) {
            Err(IkError::Unreachable { distance_m }) => assert!(distance_m > 1.0 && distance_m.is_finite(), "{distance_m}"),
            other => panic!("{}: expected Unreachable, got {other:?}", robot.name()),
        }
        let mut nan = far;
        nan.translation.vector.y = f64::NAN;
        assert!(robot.ik(&Pose::new(Frame::Base, Frame::EndEffector, nan), &vec![0.0; n]).is_err());
        assert!(robot.ik(&Pose::new(Frame::Base, Frame::EndEffector, far), &[0.0]).is_err(), "wrong seed length");
    }
}
