//! Case studies II and III end to end, and the workflow's guarantees.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

use rpar_interp_spline::{InterpScheme, SplineInterpolator};
use rpar_optim_logbarrier::LogBarrierOptimizer;
use rpar_mode_path_follow::generate;
use rpar_mode_path_follow::synth::gaussian;
use rpar_mode_path_follow::task::{PathFollowTask, replay, run_task};
use rpar_mode_path_follow::{OrientationProfile, PathFollowError, RuledSurface, indicatrix};
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::mode::ModeContext;
use rpar_sdk::{Frame, InteractionMode, Interpolator, ModeError, Pose, ProbeAction, ProbeEvent, RobotModel};

fn robot() -> SerialRobot {
    load_robot("scorbot-er7", &repo_assets_root()).expect("preset")
}

/// The registry's default interpolator (`interp/clamped-cubic`), and the
/// natural cubic case III names.
const CLAMPED: SplineInterpolator = SplineInterpolator::new(InterpScheme::ClampedCubic);
const NATURAL: SplineInterpolator = SplineInterpolator::new(InterpScheme::NaturalCubic);

fn ctx(robot: &SerialRobot) -> ModeContext<'_> {
    ModeContext { robot: Some(robot), interpolator: Some(&CLAMPED) }
}

/// The providers the task names.
fn ctx_for<'a>(robot: &'a SerialRobot, task: &PathFollowTask) -> ModeContext<'a> {
    let interp: &'static SplineInterpolator = match task.interpolator.as_deref() {
        None | Some("interp/clamped-cubic") => &CLAMPED,
        Some("interp/natural-cubic") => &NATURAL,
        Some(other) => panic!("the test knows no {other}"),
    };
    ModeContext { robot: Some(robot), interpolator: Some(interp) }
}

fn shipped(name: &str) -> PathFollowTask {
    let path = repo_assets_root().join("tasks").join(format!("{name}.ron"));
    PathFollowTask::load(&path).expect("shipped task parses")
}

#[test]
fn shipped_task_files_equal_the_generator_output() {
    for t in [generate::case2(), generate::case3()] {
        let path = repo_assets_root().join("tasks").join(format!("{}.ron", t.name));
        let text = std::fs::read_to_string(&path).expect("shipped task");
        let hint = "regenerate with `cargo run -p rpar-mode-path-follow --example generate_tasks`";
        assert!(text == t.to_ron().expect("serialises"), "{}: the shipped file differs from the generator; {hint}", t.name);
        assert_eq!(shipped(&t.name), t, "{}: {hint}", t.name);
    }
}

fn end_to_end(name: &str) {
    let robot = robot();
    let task = shipped(name);
    let out = run_task(&task, &ctx_for(&robot, &task), &LogBarrierOptimizer).expect("plans");
    println!(
        "{name}: tracking mean {:.3} mm max {:.3} mm (raw trace {:.3} mm); duration {:.3} s; |τ|/τmax {:.3}; |q̇|/q̇max {:.3}; indicatrix turning {:.3} rad; σ_min {:.3} at a = {:.3} (joint {}); issues per step {:?}",
        out.tracking.mean * 1e3,
        out.tracking.max * 1e3,
        out.tracking.trace_mean * 1e3,
        out.trajectory.duration,
        out.torque_ratio,
        out.velocity_ratio,
        out.indicatrix.total_turning,
        out.singularity.min_sigma,
        out.singularity.at_a,
        out.singularity.weakest_joint + 1,
        out.issue_log
    );
    assert!(out.tracking.mean < 2e-3, "tracking accuracy {} m", out.tracking.mean);
    assert!(out.issues.is_empty());
    for (k, (inc, alpha)) in out.inclinations.iter().enumerate() {
        assert!(inc <= alpha, "control point {}: {inc} > {alpha}", k + 1);
    }
    assert!(out.trajectory.duration.is_finite() && out.trajectory.duration > 0.0);
    assert!(out.torque_ratio <= 1.0 + 1e-6 && out.velocity_ratio <= 1.0 + 1e-6);
    assert_eq!(out.joint_path.q().rows(), 2 * task.plan.segments + 1);
}

#[test]
fn case2_s_curve_end_to_end() {
    end_to_end("case2-s-curve");
}

#[test]
fn case3_circle_end_to_end_and_the_modification_fixes_a_collision() {
    end_to_end("case3-circle");
    let robot = robot();
    let task = shipped("case3-circle");
    let (mode, log) = replay(&task, &ctx_for(&robot, &task)).expect("replays");
    // After the initial orientations the EE hits the post between control
    // points (Fig. 6.9a); the insertions of the modification mode fix it.
    let orient_done = log.len() - 3;
    assert!(log[orient_done] > 0, "{log:?}");
    assert_eq!(*log.last().expect("log"), 0);
    assert!(mode.issues().is_empty());
}

#[test]
fn planned_orientations_are_reachable_by_the_5dof_wrist() {
    let robot = robot();
    for name in ["case2-s-curve", "case3-circle"] {
        let task = shipped(name);
        let (mode, _) = replay(&task, &ctx_for(&robot, &task)).expect("replays");
        let surface = mode.surface().expect("surface");
        for r in surface.rulings().iter().step_by(10) {
            // The pose is a fixed point of the §5.3.1 mapping and has an exact IK solution.
            let mapped = robot.reduce_pose(&r.pose()).expect("maps");
            assert!(mapped.rotation.angle_to(&r.rotation) < 1e-9, "{name} a = {}", r.a);
            let sols = robot.ik(&Pose::new(Frame::Base, Frame::EndEffector, r.pose()), &[0.0; 5]).expect("reachable");
            let fk = robot.fk(sols[0].as_slice()).expect("fk").end_effector;
            assert!((fk.translation.vector - r.p.coords).norm() < 1e-9);
        }
    }
}

fn tip(p: Point3<f64>, q: UnitQuaternion<f64>, action: ProbeAction) -> ProbeEvent {
    ProbeEvent { time: 0.0, tip: Some(Pose::from_parts(Frame::Base, Frame::Tip, p.coords, q)), action: Some(action) }
}

#[test]
fn an_orientation_outside_the_inclination_range_is_rejected_with_a_message() {
    let robot = robot();
    let (mut mode, _) = replay(&shipped("case2-s-curve"), &ctx(&robot)).expect("replays");
    let cp = mode.control_points()[2].clone();
    let before = mode.control_points().to_vec();
    // Probe tilted 45° from the normal (α = 30°) inside the arm plane.
    let n = cp.normal().expect("frame");
    let plane = mode_plane(&robot);
    let (r, _) = plane.axes(&cp.p).expect("plane");
    let o = (n * 45f64.to_radians().cos() + (r - n * r.dot(&n)).normalize() * 45f64.to_radians().sin()).normalize();
    let q = UnitQuaternion::rotation_between(&Vector3::z(), &(-o)).expect("rotation");
    let err = mode.handle(&tip(cp.p, q, ProbeAction::Secondary), &ctx(&robot)).expect_err("rejected");
    let ModeError::Rejected(msg) = err else { panic!("{err:?}") };
    assert!(msg.contains("outside its inclination range") && msg.contains("α = 30.0°"), "{msg}");
    assert_eq!(mode.control_points(), &before[..], "a rejected edit leaves the plan unchanged");
    let direct = mode.set_orientation(2, &q, &ctx(&robot)).expect_err("rejected");
    assert!(matches!(direct, PathFollowError::InclinationExceeded { k: 3, .. }), "{direct:?}");
}

fn mode_plane(robot: &SerialRobot) -> rpar_sdk::ArmPlane {
    match robot.tool_reach() {
        rpar_sdk::ToolReach::ArmPlane(plane) => plane,
        rpar_sdk::ToolReach::Full => panic!("the Scorbot has a reduced wrist"),
    }
}

#[test]
fn modification_mode_delete_insert_undo_redo() {
    let robot = robot();
    let (mut mode, _) = replay(&shipped("case2-s-curve"), &ctx(&robot)).expect("replays");
    let ctx = ctx(&robot);
    let n0 = mode.control_points().len();
    let start = mode.control_points().to_vec();
    let p = mode.control_points()[1].p;
    mode.handle(&tip(p, UnitQuaternion::identity(), ProbeAction::Delete), &ctx).expect("delete");
    assert_eq!(mode.control_points().len(), n0 - 1);
    mode.handle(&ProbeEvent { time: 0.0, tip: None, action: Some(ProbeAction::Undo) }, &ctx).expect("undo");
    assert_eq!(mode.control_points(), &start[..]);
    mode.handle(&ProbeEvent { time: 0.0, tip: None, action: Some(ProbeAction::Redo) }, &ctx).expect("redo");
    assert_eq!(mode.control_points().len(), n0 - 1);
    assert!(mode.surface().is_some(), "the surface is regenerated after each edit");
    // The ends cannot be deleted.
    let end = mode.control_points()[0].p;
    assert!(mode.handle(&tip(end, UnitQuaternion::identity(), ProbeAction::Delete), &ctx).is_err());
    let json = serde_json::to_string(mode.control_points()).expect("serialise");
    assert!(json.contains("\"R\"") && json.contains("\"alpha\"") && json.contains("\"beta\""));
}

/// Fig. 6.10: with orientations sampled with the same jitter, 9 control
/// points give a larger total turning of the indicatrix than 5.
#[test]
fn more_control_points_turn_the_indicatrix_more() {
    let robot = robot();
    let (mode, _) = replay(&shipped("case2-s-curve"), &ctx(&robot)).expect("replays");
    let d = mode.directrix().expect("curve");
    let natural = SplineInterpolator::new(InterpScheme::NaturalCubic);
    let plane = mode_plane(&robot);
    let turning = |n: usize, seed: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let beta: Vec<f64> = a.iter().map(|_| (8.0 + 5.0 * gaussian(&mut rng)).to_radians()).collect();
        let profile = OrientationProfile::Beta { beta: Arc::from(natural.fit_scalar(&a, &beta).expect("fit")), plane, sigma: 1.0 };
        indicatrix(&RuledSurface::build(d, &profile, 0.231).expect("surface")).total_turning
    };
    let mut wins = 0;
    for seed in 1..=8 {
        let (t5, t9) = (turning(5, seed), turning(9, seed));
        println!("seed {seed}: total turning 5 CPs {t5:.4} rad, 9 CPs {t9:.4} rad");
        wins += usize::from(t9 > t5);
    }
    assert!(wins >= 7, "9 control points turned more in only {wins} of 8 seeds");
    assert!(turning(9, 42) > turning(5, 42));
}

#[test]
fn joint_path_derivatives_are_consistent_with_q() {
    let robot = robot();
    let out = run_task(&shipped("case2-s-curve"), &ctx(&robot), &LogBarrierOptimizer).expect("plans");
    let jp = &out.joint_path;
    let n = 2 * jp.n_segments();
    let ds = 1.0 / n as f64;
    for k in 1..n {
        for j in 0..jp.ndof() {
            let fd = (jp.q().row(k + 1)[j] - jp.q().row(k - 1)[j]) / (2.0 * ds);
            let scale = 1.0 + jp.dq().row(k)[j].abs();
            assert!((fd - jp.dq().row(k)[j]).abs() / scale < 2e-2, "row {k} joint {j}: {fd} vs {}", jp.dq().row(k)[j]);
        }
    }
    let _ = Isometry3::<f64>::from_parts(Translation3::identity(), UnitQuaternion::identity());
}
