//! Reachability vs the exact solver, infeasibility errors, input validation,
//! the registry door, the JSON report and resampling.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

mod common;

use common::{PlanarArm, exact_duration, grid_rows};
use rpar_optim_logbarrier::{OptimLogBarrierPlugin, joint_path_from_fns, resample};
use rpar_sdk::error::Constraint;
use rpar_sdk::prelude::*;
use rpar_sdk::registry::OptimizerKind;
use rpar_sdk::{JointLimit, RobotError};

fn swing(n: usize, q0: [f64; 2], dl: [f64; 2]) -> JointPath {
    let pi = std::f64::consts::PI;
    let amp = [0.3, 0.4];
    joint_path_from_fns(
        n,
        |s| [q0[0] + dl[0] * s + amp[0] * (pi * s).sin(), q0[1] + dl[1] * s + amp[1] * (pi * s).sin()],
        |s| [dl[0] + amp[0] * pi * (pi * s).cos(), dl[1] + amp[1] * pi * (pi * s).cos()],
        |s| [-amp[0] * pi * pi * (pi * s).sin(), -amp[1] * pi * pi * (pi * s).sin()],
    )
    .unwrap()
}

fn registry() -> Registry {
    let mut r = Registry::new();
    r.add_plugin(&OptimLogBarrierPlugin).unwrap();
    r
}

#[test]
fn reachability_is_within_its_certified_bound_of_the_exact_grid_point_optimum() {
    let n = 80;
    let path = swing(n, [-0.3, 0.2], [1.5, -0.8]);
    let reach = registry().create::<OptimizerKind>("optimizer/reachability", &ProviderConfig::default()).unwrap();
    for robot in [PlanarArm::new([25.0, 12.0], [50.0, 50.0]), PlanarArm::new([60.0, 30.0], [1.2, 1.5])] {
        let t = reach.optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap();
        let t_star = exact_duration(n, &grid_rows(&robot, &path), 0.0, 0.0);
        let lb = t.lower_bound.unwrap();
        // T ≥ T* ≥ bound (the SOCP to ≈ 1e-10); the second joint reverses
        // (q' = 0 inside), where the greedy pass may lose a little.
        let rel = (t.duration - t_star) / t_star;
        assert!(rel > -1e-9 && rel < 1e-5, "TOPP-RA {} vs exact {t_star}: {rel:e}", t.duration);
        assert!(lb <= t_star * (1.0 + 1e-9) && lb >= t_star * (1.0 - 1e-3), "bound {lb} vs exact {t_star}");
        // Grid-point constraints hold (to round-off).
        let lim = robot.limits().joints();
        for i in 0..n {
            for j in 0..2 {
                let tau = t.tau.row(i)[j];
                assert!(tau <= lim[j].torque_max * (1.0 + 1e-9) && tau >= lim[j].torque_min * (1.0 + 1e-9));
                assert!(t.qd.row(i)[j].abs() <= lim[j].velocity_max * (1.0 + 1e-9));
            }
        }
    }
}

#[test]
fn the_two_formulations_differ_so_they_are_not_mixed() {
    // Same path and robot: midpoint (barrier at κ → 0) and grid point (TOPP-RA)
    // optima differ by O(1/N), more than either solver's tolerance.
    let n = 20;
    let path = swing(n, [-0.3, 0.2], [1.5, -0.8]);
    let robot = PlanarArm::new([60.0, 30.0], [1.2, 1.5]);
    let r = registry();
    let reach = r.create::<OptimizerKind>("optimizer/reachability", &ProviderConfig::default()).unwrap();
    let lb = r.create::<OptimizerKind>("optimizer/log-barrier", &ProviderConfig::default()).unwrap();
    let p = OptimizerParams { kappa_tau: 1e-5, kappa_v: 1e-5, ..OptimizerParams::default() };
    let a = reach.optimize(&robot, &path, robot.limits(), &p).unwrap().duration;
    let b = lb.optimize(&robot, &path, robot.limits(), &p).unwrap().duration;
    assert!((a - b).abs() / a > 1e-3, "grid {a} vs midpoint {b}");
}

#[test]
fn gravity_beyond_a_torque_bound_is_a_typed_error() {
    // Arm horizontal: joint 0 must hold (m1 l1 + m2 (l1 + l2)) g = 14.715 N·m > 10.
    let robot = PlanarArm::new([10.0, 12.0], [5.0, 5.0]);
    let path = joint_path_from_fns(40, |s| [0.1 * s, 0.0], |_| [0.1, 0.0], |_| [0.0, 0.0]).unwrap();
    for id in ["optimizer/log-barrier", "optimizer/reachability"] {
        let opt = registry().create::<OptimizerKind>(id, &ProviderConfig::default()).unwrap();
        let err = opt.optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap_err();
        match err {
            PlanError::Infeasible { first_segment, last_segment, joint, constraint, excess } => {
                assert_eq!((joint, constraint), (0, Constraint::Torque), "{id}");
                assert_eq!(first_segment, 0, "{id}");
                assert!(last_segment >= 38, "{id}: {last_segment}");
                assert!((excess - 4.715).abs() < 0.01, "{id}: excess {excess}");
            }
            e => panic!("{id}: {e}"),
        }
    }
    // Only part of the path out of reach: the segments are named.
    let path = joint_path_from_fns(40, |s| [1.5 - 1.5 * s, 0.0], |_| [-1.5, 0.0], |_| [0.0, 0.0]).unwrap();
    let err = rpar_optim_logbarrier::solve::optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap_err();
    let PlanError::Infeasible { first_segment, last_segment, joint: 0, constraint: Constraint::Torque, .. } = err else { panic!("{err}") };
    // cos q > 10/14.715 ⇔ q < 0.8226 ⇔ s > 0.4516: segments 18..=39.
    assert_eq!((first_segment, last_segment), (18, 39));
    assert!(err.to_string().contains("segments 18..=39"));
}

#[test]
fn a_start_speed_above_the_velocity_bound_is_a_typed_error() {
    let robot = PlanarArm::new([60.0, 30.0], [1.0, 1.0]);
    let path = swing(30, [-0.3, 0.2], [1.5, -0.8]);
    // q'_0(0) = 1.5 + 0.3π ≈ 2.44: b_0 = 4 gives |q̇_0| ≈ 4.9 rad/s at s = 0.
    let p = OptimizerParams { b_start: 4.0, ..OptimizerParams::default() };
    for id in ["optimizer/log-barrier", "optimizer/reachability"] {
        let opt = registry().create::<OptimizerKind>(id, &ProviderConfig::default()).unwrap();
        let err = opt.optimize(&robot, &path, robot.limits(), &p).unwrap_err();
        let PlanError::Infeasible { first_segment: 0, constraint: Constraint::Velocity, excess, .. } = err else { panic!("{id}: {err}") };
        assert!(excess > 0.5, "{id}: {excess}");
    }
}

#[test]
fn bad_inputs_are_rejected_not_panicked_on() {
    let robot = PlanarArm::new([25.0, 12.0], [5.0, 5.0]);
    let path3 = joint_path_from_fns(10, |s| [s, s, s], |_| [1.0; 3], |_| [0.0; 3]).unwrap();
    let lb = registry().create::<OptimizerKind>("optimizer/log-barrier", &ProviderConfig::default()).unwrap();
    let err = lb.optimize(&robot, &path3, robot.limits(), &OptimizerParams::default()).unwrap_err();
    assert!(matches!(err, PlanError::Robot(RobotError::DofMismatch { expected: 2, got: 3, .. })), "{err}");
    let path = swing(10, [-0.3, 0.2], [1.5, -0.8]);
    for (p, name) in [
        (OptimizerParams { kappa_tau: f64::NAN, ..Default::default() }, "kappa_tau"),
        (OptimizerParams { kappa_v: -1.0, ..Default::default() }, "kappa_v"),
        (OptimizerParams { b_end: f64::INFINITY, ..Default::default() }, "b_end"),
    ] {
        let err = lb.optimize(&robot, &path, robot.limits(), &p).unwrap_err();
        assert!(matches!(err, PlanError::InvalidParameter { name: n, .. } if n == name), "{err}");
    }
    // Limits built without validation (e.g. deserialised): NaN bound.
    let json = r#"{"joints":[{"position_min":-1,"position_max":1,"velocity_max":1,"torque_min":-1,"torque_max":1},
                             {"position_min":-1,"position_max":1,"velocity_max":null,"torque_min":-1,"torque_max":1}]}"#;
    if let Ok(bad) = serde_json::from_str::<Limits>(json) {
        assert!(lb.optimize(&robot, &path, &bad, &OptimizerParams::default()).is_err());
    }
    let bad = Limits::new(vec![JointLimit::symmetric((-1.0, 1.0), 1.0, 1.0)]).unwrap();
    assert!(lb.optimize(&robot, &path, &bad, &OptimizerParams::default()).is_err());
    // A path that does not move: nothing bounds ṡ.
    let still = joint_path_from_fns(10, |_| [0.3, 0.1], |_| [0.0, 0.0], |_| [0.0, 0.0]).unwrap();
    assert!(matches!(lb.optimize(&robot, &still, robot.limits(), &OptimizerParams::default()), Err(PlanError::InvalidPath(_))));
}

#[test]
fn registry_lists_both_providers_with_the_crate_as_origin() {
    let r = registry();
    let ids: Vec<&str> = r.providers(ProviderKind::Optimizer).map(|i| i.id.as_str()).collect();
    assert_eq!(ids, ["optimizer/log-barrier", "optimizer/reachability"]);
    assert_eq!(r.default_id(ProviderKind::Optimizer).unwrap().as_str(), "optimizer/log-barrier");
    let info = r.info("optimizer/reachability").unwrap();
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    assert!(info.origin.to_string().contains("rpar-optim-logbarrier"));
}

#[test]
fn the_joint_path_file_round_trips_through_the_sdk() {
    let path = swing(20, [-0.3, 0.2], [1.5, -0.8]);
    let text = serde_json::to_string(&path).unwrap();
    let back: JointPath = serde_json::from_str(&text).unwrap();
    assert_eq!(back, path);
}

#[test]
fn resampling_is_uniform_and_consistent_with_the_grid() {
    let robot = PlanarArm::new([25.0, 12.0], [5.0, 5.0]);
    let path = swing(40, [-0.3, 0.2], [1.5, -0.8]);
    let t = rpar_optim_logbarrier::solve::optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap();
    let dt = 0.005;
    let r = resample(&robot, &path, &t, dt).unwrap();
    assert_eq!(r.t.len(), (t.duration / dt).ceil() as usize + 1);
    for w in r.t.windows(2).take(r.t.len() - 2) {
        assert!((w[1] - w[0] - dt).abs() < 1e-12);
    }
    assert!((r.t.last().unwrap() - t.duration).abs() < 1e-12);
    assert!((r.q.row(0)[0] - path.grid_q(0)[0]).abs() < 1e-12);
    assert!((r.q.row(r.t.len() - 1)[1] - path.grid_q(40)[1]).abs() < 1e-9);
    // At a grid time stamp the resampled state matches the grid values.
    let i = 17;
    let k = (t.t[i] / dt).round() as usize;
    let tk = r.t[k];
    let ds = r.s[k] - i as f64 / 40.0;
    assert!(ds.abs() < 2.0 * dt * t.b.iter().fold(0.0f64, |a, b| a.max(b.sqrt())), "s off by {ds} at t = {tk}");
    // Velocities stay near the bound (the bound is imposed at midpoints only).
    for k in 0..r.t.len() {
        for j in 0..2 {
            assert!(r.qd.row(k)[j].abs() < 5.0 * 1.05);
        }
    }
    assert!(resample(&robot, &path, &t, 0.0).is_err());
}
