//! Forward/inverse kinematics, Jacobian, wrist mapping and workspace fan.

mod common;

use common::{random_q, rng, scorbot};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::RngExt;
use rpar_sdk::{Frame, IkError, Pose, RobotModel};

#[test]
fn fk_at_zero_matches_table_6_1_by_hand() {
    let r = scorbot();
    let p = r.fk(&[0.0; 5]).expect("fk");
    // x = a1 + a2 + a3, y = d3 (z1 = +y at θ1 = 0), z = d1 − d5, tool axis down.
    let t = p.end_effector.translation.vector;
    assert!((t - Vector3::new(0.600, -0.035, 0.3855 - 0.231)).norm() < 1e-12, "{t}");
    assert!((p.end_effector.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    assert_eq!(p.links.len(), 5);
    assert!((p.links[0].translation.vector - Vector3::new(0.05, 0.0, 0.3855)).norm() < 1e-12);
    assert!((p.links[1].translation.vector - Vector3::new(0.35, 0.0, 0.3855)).norm() < 1e-12);
    assert_eq!(p.links[4], p.flange);
}

#[test]
fn ik_round_trip_on_10000_random_reachable_poses() {
    let r = scorbot();
    let mut g = rng(7);
    let mut total = 0usize;
    for _ in 0..10_000 {
        let q = random_q(&r, &mut g);
        let seed = random_q(&r, &mut g);
        let target = rpar_robot_serial::kinematics::end_effector(r.chain(), &q);
        let sols = r
            .ik(&Pose::new(Frame::Base, Frame::EndEffector, target), &seed)
            .unwrap_or_else(|e| panic!("q = {q:?}: {e}"));
        assert!(!sols.is_empty());
        // The generating configuration is among the solutions (all branches found).
        assert!(
            sols.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6)),
            "q = {q:?} not among {sols:?}"
        );
        let mut last = -1.0;
        for s in &sols {
            assert!(s.iter().all(|v| v.is_finite()));
            assert_eq!(r.limits().first_position_violation(s.as_slice()), None, "{s}");
            let t = rpar_robot_serial::kinematics::end_effector(r.chain(), s.as_slice());
            let ep = (t.translation.vector - target.translation.vector).norm();
            let er = t.rotation.angle_to(&target.rotation);
            assert!(ep < 1e-9 && er < 1e-9, "ep = {ep:e}, er = {er:e}");
            // Nearest to the seed first.
            let d: f64 = s.iter().zip(&seed).map(|(a, b)| (a - b).powi(2)).sum();
            assert!(d >= last - 1e-12);
            last = d;
            total += 1;
        }
    }
    assert!(total >= 10_000);
}

#[test]
fn unreachable_poses_give_typed_errors() {
    let r = scorbot();
    let seed = [0.0; 5];
    let far = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(2.0, 0.0, 0.3));
    assert!(matches!(r.ik(&far, &seed), Err(IkError::Unreachable { distance_m }) if distance_m.is_finite() && distance_m > 0.5));
    // Inside the offset cylinder around the base axis.
    let axis = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(0.0, 0.01, 0.9));
    assert!(matches!(r.ik(&axis, &seed), Err(IkError::Unreachable { .. })));
    // An orientation a 5-DOF wrist cannot take: tool axis out of the arm plane.
    let q = [0.3, -0.5, 0.8, 0.4, 0.1];
    let mut t = r.fk(&q).expect("fk").end_effector;
    t.rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.4) * t.rotation;
    let e = r.ik(&Pose::new(Frame::Base, Frame::EndEffector, t), &seed).expect_err("not reachable");
    assert!(matches!(e, IkError::Unreachable { distance_m } if distance_m.is_finite() && distance_m > 0.0), "{e}");
    // A reachable position whose only solutions violate joint ranges (elbow folded back).
    let q_out = [0.0, -0.3, 2.9, 0.0, 0.0];
    let t = rpar_robot_serial::kinematics::end_effector(r.chain(), &q_out);
    let res = r.ik(&Pose::new(Frame::Base, Frame::EndEffector, t), &seed);
    assert!(matches!(res, Err(IkError::JointLimit { .. }) | Ok(_)));
    if let Ok(s) = res {
        for s in s {
            assert_eq!(r.limits().first_position_violation(s.as_slice()), None);
        }
    }
    // Wrong frame, NaN target, wrong seed length.
    let cam = Pose::new(Frame::Camera, Frame::EndEffector, Isometry3::identity());
    assert!(matches!(r.ik(&cam, &seed), Err(IkError::WrongFrame { .. })));
    let nan = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(f64::NAN, 0.0, 0.0));
    assert!(r.ik(&nan, &seed).is_err());
    assert!(r.ik(&far, &[0.0; 3]).is_err());
    // A random sweep through space: never a panic, never NaN in a solution.
    let mut g = rng(3);
    for _ in 0..2000 {
        let p = Vector3::new(g.random_range(-1.0..1.0), g.random_range(-1.0..1.0), g.random_range(-0.5..1.5));
        let rot = UnitQuaternion::from_euler_angles(g.random_range(-3.0..3.0), g.random_range(-3.0..3.0), g.random_range(-3.0..3.0));
        let target = Pose::new(Frame::Base, Frame::EndEffector, Isometry3::from_parts(p.into(), rot));
        match r.ik(&target, &seed) {
            Ok(sols) => assert!(sols.iter().all(|s| s.iter().all(|v| v.is_finite()))),
            Err(IkError::Unreachable { distance_m }) => assert!(distance_m.is_finite() && distance_m >= 0.0),
            Err(IkError::JointLimit { value, .. }) => assert!(value.is_finite()),
            Err(e) => panic!("unexpected {e}"),
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let r = scorbot();
    let mut g = rng(11);
    for _ in 0..50 {
        let q = random_q(&r, &mut g);
        let j = r.jacobian(&q).expect("jacobian");
        let t0 = r.fk(&q).expect("fk").end_effector;
        let h = 1e-6;
        for k in 0..5 {
            let mut qp = q.clone();
            qp[k] += h;
            let t1 = r.fk(&qp).expect("fk").end_effector;
            let v = (t1.translation.vector - t0.translation.vector) / h;
            let w = (t1.rotation * t0.rotation.inverse()).scaled_axis() / h;
            for i in 0..3 {
                assert!((j[(i, k)] - v[i]).abs() < 1e-5, "v {i},{k}");
                assert!((j[(i + 3, k)] - w[i]).abs() < 1e-5, "w {i},{k}");
            }
        }
    }
}

#[test]
fn dls_fallback_solves_a_urdf_robot() {
    let r = scorbot();
    let u = rpar_robot_serial::SerialRobot::from_chain(
        rpar_robot_serial::urdf::parse_urdf(&r.to_urdf(), "export", None).expect("parse"),
        rpar_robot_serial::ModelSource::Code,
    )
    .expect("valid");
    // The exported URDF has the preset's D-H layout, so the model takes the
    // closed form; the damped-least-squares solver every other chain uses is
    // run on the URDF chain directly.
    assert!(u.five_dof_arm().is_some());
    let mut g = rng(5);
    for _ in 0..20 {
        let q = random_q(&u, &mut g);
        let mut seed = q.clone();
        for s in &mut seed {
            *s += g.random_range(-0.2..0.2);
        }
        let target = u.fk(&q).expect("fk").end_effector;
        let sols = rpar_robot_serial::ik::solve_dls(u.chain(), &target, &seed).expect("converges");
        let t = u.fk(sols[0].as_slice()).expect("fk").end_effector;
        assert!((t.translation.vector - target.translation.vector).norm() < 1e-9);
        assert!(t.rotation.angle_to(&target.rotation) < 1e-9);
    }
}

#[test]
fn reduced_wrist_mapping_gives_reachable_poses_and_keeps_reachable_ones() {
    let r = scorbot();
    let mut g = rng(21);
    let mut reached = 0;
    for _ in 0..500 {
        let q = random_q(&r, &mut g);
        let t = r.fk(&q).expect("fk").end_effector;
        // A reachable pose maps to itself.
        let m = r.reduce_pose(&t).expect("maps");
        assert!((m.translation.vector - t.translation.vector).norm() < 1e-12);
        assert!(m.rotation.angle_to(&t.rotation) < 1e-9, "{}", m.rotation.angle_to(&t.rotation));
        // A perturbed (6-DOF) orientation maps to a pose the IK reaches, same position.
        let tilt = UnitQuaternion::from_euler_angles(g.random_range(-0.1..0.1), g.random_range(-0.1..0.1), g.random_range(-0.1..0.1));
        let probe = Isometry3::from_parts(t.translation, tilt * t.rotation);
        let m = r.reduce_pose(&probe).expect("maps");
        assert!((m.translation.vector - t.translation.vector).norm() < 1e-12);
        match r.ik(&Pose::new(Frame::Base, Frame::EndEffector, m), &q) {
            Ok(_) => reached += 1,
            // Moving the tool axis moves the wrist point: it may leave the reach.
            Err(IkError::JointLimit { .. } | IkError::Unreachable { .. }) => {}
            Err(e) => panic!("unexpected {e}"),
        }
    }
    assert!(reached > 250, "{reached}");
}

#[test]
fn workspace_fan_bounds_every_sampled_tcp() {
    let r = scorbot();
    let z = 0.2;
    let fan = r.workspace_fan(z).expect("reachable at 0.2 m");
    assert!(fan.r_min < fan.r_max && fan.r_max < 0.832, "{fan:?}");
    assert!((fan.angle_max - 155f64.to_radians()).abs() < 1e-12);
    let mut g = rng(9);
    let mut hits = 0;
    for _ in 0..40_000 {
        let q = random_q(&r, &mut g);
        let t = rpar_robot_serial::kinematics::end_effector(r.chain(), &q).translation.vector;
        if (t.z - z).abs() < 2e-3 {
            let rad = t.x.hypot(t.y);
            assert!(rad <= fan.r_max + 5e-3 && rad >= fan.r_min - 5e-3, "{rad} outside {fan:?}");
            hits += 1;
        }
    }
    assert!(hits > 20, "{hits}");
    assert!(r.workspace_fan(5.0).is_none());
}

#[test]
fn sampled_workspace_fan_covers_6_and_7_axis_arms() {
    // The cue is read off 20 000 samples: fresh random configurations' TCPs
    // must fall inside the fan at their height, to within 5 cm (the sampled
    // boundary's shortfall), in at least 98 % of cases; r_max never exceeds
    // the arm's length.
    for robot in [common::ur5(), common::panda_like(0.02)] {
        let mut g = rng(61);
        let mut inside = 0;
        let trials = 2000;
        for _ in 0..trials {
            let q = random_q(&robot, &mut g);
            let p = robot.fk(&q).expect("fk").end_effector.translation.vector;
            let fan = robot.workspace_fan(p.z).expect("a fan at a reached height");
            let r = p.x.hypot(p.y);
            assert!(fan.r_min <= fan.r_max && fan.r_max < 1.3, "{fan:?}");
            inside += usize::from(r >= fan.r_min - 0.05 && r <= fan.r_max + 0.05);
        }
        assert!(inside * 100 >= trials * 98, "{}: {inside}/{trials} inside", robot.name());
        assert!(robot.workspace_fan(5.0).is_none(), "nothing at 5 m");
        // A vertical first joint gives the base angle range.
        let fan = robot.workspace_fan(0.3).expect("fan");
        assert_eq!((fan.angle_min, fan.angle_max), (robot.limits().joints()[0].position_min, robot.limits().joints()[0].position_max));
    }
}

#[test]
fn range_variants_are_the_nested_product_of_every_joints_copies() {
    // The reference: for each joint, every q + 2πk (|k| ≤ 2) within its
    // range, appended to every partial set in turn (first joint most
    // significant). Joint ranges widened past 2π so joints have 2–3 copies.
    let r = scorbot();
    let mut chain = r.chain().clone();
    let wide: Vec<_> = chain.limits.joints().iter().enumerate().map(|(j, l)| rpar_sdk::JointLimit { position_min: -3.5 - j as f64, position_max: 3.5 + j as f64, ..*l }).collect();
    chain.limits = rpar_sdk::Limits::new(wide).expect("limits");
    let mut g = rng(11);
    for _ in 0..200 {
        let q: Vec<f64> = (0..chain.dof()).map(|_| g.random_range(-3.0..3.0)).collect();
        let mut expected: Vec<Vec<f64>> = vec![Vec::new()];
        for (j, (&v, l)) in q.iter().zip(chain.limits.joints()).enumerate() {
            let copies: Vec<f64> = (-2..=2).map(|k| v + std::f64::consts::TAU * f64::from(k)).filter(|c| l.contains_position(*c)).collect();
            assert!(!copies.is_empty(), "joint {j}");
            expected = expected.into_iter().flat_map(|s| copies.iter().map(move |c| [s.clone(), vec![*c]].concat())).collect();
        }
        assert_eq!(rpar_robot_serial::ik::range_variants(&chain, &q).expect("in range"), expected);
    }
    // A joint with no copy in range names itself.
    let mut q = vec![0.0; chain.dof()];
    chain.limits = rpar_sdk::Limits::new(chain.limits.joints().iter().enumerate().map(|(j, l)| if j == 2 { rpar_sdk::JointLimit { position_min: 0.5, position_max: 0.6, ..*l } } else { *l }).collect()).expect("limits");
    q[2] = 0.0;
    assert_eq!(rpar_robot_serial::ik::range_variants(&chain, &q), Err((2, 0.0)));
}

#[test]
fn the_fk_table_gives_the_end_effector_pose_to_the_bit() {
    use rpar_robot_serial::kinematics::{FkTable, end_effector_tf};
    let r = scorbot();
    let table = FkTable::new(r.chain());
    let mut g = rng(17);
    for _ in 0..500 {
        let q = random_q(&r, &mut g);
        assert_eq!(table.end_effector(r.chain(), &q), end_effector_tf(r.chain(), &q));
    }
}
