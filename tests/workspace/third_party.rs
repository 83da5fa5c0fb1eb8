//! Providers written outside `plugins/` (the toy plugin of this crate),
//! registered through `RparPlugin`, are used by id exactly like the built-ins.

use rpar_builtins::{builtin_registry, repo_assets_root};
use rpar_pipeline::plan::run_plan;
use rpar_sdk::{ProviderConfig, ProviderKind, Registry, RobotModel, Selection};
use rpar_workspace_tests::toy::{PlanarArm, ToyPlugin};

fn registry() -> Registry {
    let mut r = builtin_registry(&repo_assets_root());
    r.add_plugin(&ToyPlugin).expect("the toy plugin registers");
    r
}

const TASK: &str = r#"Task(
    name: "toy-waypoints",
    robot: "robot/toy-planar",
    mode: "mode/toy-waypoints",
    interpolator: Some("interp/toy-polyline"),
    optimizer: Some("optimizer/toy-constant"),
    mode_section: ToyWaypoints(points_mm: [(450.0, 0.0, 0.0), (300.0, 250.0, 0.0), (0.0, 420.0, 0.0)]),
    plan: (segments: 60, ladder: false),
    simulation: (skip: true),
)"#;

#[test]
fn rpar_plan_runs_a_task_on_third_party_providers_by_id() {
    let dir = std::env::temp_dir().join(format!("rpar-toy-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("toy.ron");
    std::fs::write(&task, TASK).unwrap();
    let report = run_plan(&task, &dir.join("out"), &registry()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.providers, ["robot/toy-planar", "mode/toy-waypoints", "interp/toy-polyline", "optimizer/toy-constant"]);
    assert!(report.checks.passed, "{:?}", report.checks.issues);
    // Chord length of the waypoints: the polyline's own length.
    let chord = 0.25_f64.hypot(0.15) + 0.3_f64.hypot(0.17);
    assert!((report.path_length_m - chord).abs() < 1e-9, "{} vs {chord}", report.path_length_m);
    // The constant speed is the largest the limits allow: some joint is at
    // its velocity or torque bound, none beyond (1.5 rad/s, 4 N·m).
    let (qd, tau) = (report.max_joint_speed.expect("qd"), report.max_abs_torque.expect("tau"));
    assert!(qd <= 1.5 + 1e-9 && tau <= 4.0 + 1e-9, "q̇ {qd}, τ {tau}");
    assert!((qd - 1.5).abs() < 1e-6 || (tau - 4.0).abs() < 1e-6, "neither bound is active: q̇ {qd}, τ {tau}");
    let duration = report.duration_s.expect("duration");
    assert!(duration.is_finite() && duration > 0.0);
    for f in ["report.json", "joint_path.json", "trajectory.json"] {
        assert!(dir.join("out").join(f).is_file(), "{f} written");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_toy_providers_are_listed_and_instantiated_like_builtins() {
    let r = registry();
    for (kind, id) in [
        (ProviderKind::Robot, "robot/toy-planar"),
        (ProviderKind::Interpolator, "interp/toy-polyline"),
        (ProviderKind::Optimizer, "optimizer/toy-constant"),
        (ProviderKind::Mode, "mode/toy-waypoints"),
        (ProviderKind::Tracker, "tracker/toy-replay"),
    ] {
        assert!(r.providers(kind).any(|i| i.id.as_str() == id), "{id} listed");
    }
    let sel = Selection::default().select("tracker/toy-replay", ProviderConfig::default().with("radius_mm", "200")).unwrap();
    let mut active = r.instantiate(&sel).unwrap();
    let tracker = &mut active.tracker.as_mut().expect("tracker").provider;
    let pose = tracker.poll(0.0).unwrap().expect("a pose");
    assert!((pose.tip_position().coords.norm() - 0.2).abs() < 1e-12);
    let bad = Selection::default().select("tracker/toy-replay", ProviderConfig::default().with("radius_mm", "-1")).unwrap();
    let err = r.instantiate(&bad).err().expect("a bad option is refused");
    assert!(err.to_string().contains("radius_mm"), "{err}");
}

/// The toy arm's dynamics against the SDK's generic mass matrix (one RNE
/// pass per column) and a finite-difference check of τ's velocity terms.
#[test]
fn the_toy_arm_is_a_consistent_model() {
    let arm = PlanarArm::new();
    let q = [0.4, -0.9];
    let m = arm.mass_matrix(&q).unwrap();
    let ([l1, l2], [m1, m2]) = (arm.l, arm.m);
    let c2 = q[1].cos();
    assert!((m[(0, 0)] - (m1 * l1 * l1 + m2 * (l1 * l1 + 2.0 * l1 * l2 * c2 + l2 * l2))).abs() < 1e-12);
    assert!((m[(0, 1)] - m[(1, 0)]).abs() < 1e-15);
    // Power balance: with q̈ = 0, q̇ᵀτ = q̇ᵀC q̇ = ½ q̇ᵀṀ q̇ = dE/dt of
    // E = ½ q̇ᵀM q̇ at fixed q̇ — true only if the Coriolis terms are right.
    let qd = [0.7, -1.1];
    let tau = arm.inverse_dynamics(&q, &qd, &[0.0, 0.0]).unwrap();
    let h = 1e-6;
    let energy = |q: &[f64; 2], qd: &[f64; 2]| {
        let m = arm.mass_matrix(q).unwrap();
        0.5 * (qd[0] * (m[(0, 0)] * qd[0] + m[(0, 1)] * qd[1]) + qd[1] * (m[(1, 0)] * qd[0] + m[(1, 1)] * qd[1]))
    };
    let dedt = (energy(&[q[0] + h * qd[0], q[1] + h * qd[1]], &qd) - energy(&[q[0] - h * qd[0], q[1] - h * qd[1]], &qd)) / (2.0 * h);
    let power = qd[0] * tau[0] + qd[1] * tau[1];
    assert!((power - dedt).abs() < 1e-6, "q̇ᵀτ {power} vs dE/dt {dedt}");
    let fk = arm.fk(&q).unwrap();
    let sols = arm.ik(&rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, fk.end_effector), &q).unwrap();
    assert!(sols[0].iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-12));
}
