//! The Scorbot ER-VII preset (rpar-robot-serial), N = 200.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

mod common;

use rpar_optim_logbarrier::{joint_path_from_fns, solve::optimize};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::error::Constraint;
use rpar_sdk::{JointLimit, JointPath, Limits, OptimizerParams, PlanError, RobotModel};

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Upper arm within ±0.15 rad of vertical, elbow and wrist swinging, base turning.
pub fn scorbot_path(n: usize) -> JointPath {
    let pi = std::f64::consts::PI;
    joint_path_from_fns(
        n,
        |s| [0.8 * s, -HALF_PI + 0.15 * (pi * s).sin(), -0.6 + 1.2 * s, 0.5 * s, -0.4 + 0.8 * s],
        |s| [0.8, 0.15 * pi * (pi * s).cos(), 1.2, 0.5, 0.8],
        |s| [0.0, -0.15 * pi * pi * (pi * s).sin(), 0.0, 0.0, 0.0],
    )
    .unwrap()
}

/// The preset's limits (10 N·m, 1 rad/s) or the same with `vel` rad/s: with
/// 1 rad/s any move longer than a few centiradians is velocity-bound, so the
/// torque-bound case raises the velocity bound.
pub fn limits(robot: &dyn RobotModel, vel: Option<f64>) -> Limits {
    let j: Vec<JointLimit> = robot.limits().joints().iter().map(|l| JointLimit { velocity_max: vel.unwrap_or(l.velocity_max), ..*l }).collect();
    Limits::new(j).unwrap()
}

fn share_torque_bound(robot: &dyn RobotModel, lim: &Limits, t: &rpar_sdk::Trajectory) -> f64 {
    let l = lim.joints();
    let n = t.tau.rows();
    let hits = (0..n)
        .filter(|&i| (0..robot.dof()).any(|j| {
            let tj = t.tau.row(i)[j];
            tj / if tj >= 0.0 { l[j].torque_max } else { l[j].torque_min } >= 0.95
        }))
        .count();
    hits as f64 / n as f64
}

#[test]
fn scorbot_torque_and_velocity_bound_paths_solve_with_certificates() {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let path = scorbot_path(200);
    for (vel, torque_bound) in [(Some(5.0), true), (None, false)] {
        let lim = limits(&robot, vel);
        let p = OptimizerParams { kappa_tau: 1e-3, kappa_v: 1e-3, ..OptimizerParams::default() };
        let t = optimize(&robot, &path, &lim, &p).unwrap();
        let lb = t.lower_bound.unwrap();
        assert!(t.duration > lb && (t.duration - lb) / t.duration < 2e-3, "T {} lb {lb}", t.duration);
        let share = share_torque_bound(&robot, &lim, &t);
        if torque_bound {
            assert!(share > 0.5, "torque-bound path: torque near a bound on {:.0} % of segments", share * 100.0);
        } else {
            assert!(share < 0.2, "velocity-bound path: torque near a bound on {:.0} % of segments", share * 100.0);
            let qd = rpar_optim_logbarrier::output::midpoint_velocities(&path, &t.b);
            let vmax = (0..200).map(|i| qd.row(i)[2].abs()).fold(0.0, f64::max);
            assert!(vmax > 0.99 && vmax < 1.0, "elbow peak {vmax}");
        }
    }
}

#[test]
fn scorbot_arm_tilted_too_far_is_infeasible() {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    // Upper arm tilted 0.6 rad from vertical, forearm straight: the shoulder
    // cannot hold it with 10 N·m.
    let path = joint_path_from_fns(
        50,
        |s| [0.5 * s, -HALF_PI + 0.6, 0.0, 0.0, 0.0],
        |_| [0.5, 0.0, 0.0, 0.0, 0.0],
        |_| [0.0; 5],
    )
    .unwrap();
    let err = optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap_err();
    let PlanError::Infeasible { first_segment: 0, last_segment: 49, joint: 1, constraint: Constraint::Torque, excess } = err else { panic!("{err}") };
    assert!(excess > 0.0);
}




#[test]
fn every_kappa_pair_of_the_thesis_ladders_gets_the_same_t_star() {
    // Each single call continues from its own κ (a small κ_τ with the
    // largest κ_v once stalled on a gradient floor of 1.3e-9 and gave none).
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let path = scorbot_path(200);
    for vel in [Some(5.0), None] {
        let lim = limits(&robot, vel);
        let mut all = Vec::new();
        for kt in rpar_sdk::optimizer::KAPPA_TAU_LADDER {
            for kv in rpar_sdk::optimizer::KAPPA_V_LADDER {
                let p = OptimizerParams { kappa_tau: kt, kappa_v: kv, ..OptimizerParams::default() };
                let t = optimize(&robot, &path, &lim, &p).unwrap();
                let ts = t.t_star.unwrap_or_else(|| panic!("no T* at κ = ({kt}, {kv})"));
                assert!(ts <= t.duration && ts >= t.lower_bound.unwrap());
                all.push(ts);
            }
        }
        let (lo, hi) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(*t), b.max(*t)));
        assert!(hi - lo <= rpar_optim_logbarrier::exact::RELATIVE_GAP * lo, "T* from {lo} to {hi}");
    }
}

#[test]
fn the_primal_dual_method_reaches_t_star_from_every_thesis_kappa_in_a_few_steps() {
    // T* of every call comes from the predictor–corrector, not the slow
    // fallback: it meets RELATIVE_GAP from each κ pair of the thesis ladders
    // on the Scorbot (torque- and velocity-bound), at the same T*.
    use rpar_optim_logbarrier::exact::RELATIVE_GAP;
    use rpar_optim_logbarrier::primal_dual::{self, DualScratch};
    use rpar_optim_logbarrier::solve::{self, Prepared};
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let path = scorbot_path(200);
    let mut scratch = DualScratch::default();
    for vel in [Some(5.0), None] {
        let lim = limits(&robot, vel);
        let prep = Prepared::new(&robot, &path, &lim, 0.0, 0.0).unwrap();
        let (mut lo, mut hi, mut most) = (f64::INFINITY, 0.0f64, 0);
        for kt in rpar_sdk::optimizer::KAPPA_TAU_LADDER {
            for kv in rpar_sdk::optimizer::KAPPA_V_LADDER {
                let p = OptimizerParams { kappa_tau: kt, kappa_v: kv, ..OptimizerParams::default() };
                let (_, sol) = solve::solve(&prep, &path, &p).unwrap();
                let w = prep.problem.weights(kt, kv);
                let d = primal_dual::to_optimum(&prep.problem, &sol.b, w, &prep.start.upper, RELATIVE_GAP, &mut scratch)
                    .unwrap_or_else(|| panic!("κ = ({kt}, {kv}): the primal–dual method fell short"));
                assert!(d.lower_bound <= d.duration && d.duration - d.lower_bound <= RELATIVE_GAP * d.duration);
                (lo, hi, most) = (lo.min(d.duration), hi.max(d.duration), most.max(d.iterations));
            }
        }
        eprintln!("vel {vel:?}: T* {lo} … {hi}, at most {most} predictor–corrector steps");
        assert!(hi - lo <= RELATIVE_GAP * lo, "T* from {lo} to {hi}");
        assert!(most <= 15, "{most} steps");
    }
}

/// The path of `scorbot_path` with its upper arm swing scaled by `amp`:
/// a nearby path, as after one control-point edit.
fn edited_path(n: usize, amp: f64) -> JointPath {
    let pi = std::f64::consts::PI;
    joint_path_from_fns(
        n,
        |s| [0.8 * s, -HALF_PI + amp * (pi * s).sin(), -0.6 + 1.2 * s, 0.5 * s, -0.4 + 0.8 * s],
        |s| [0.8, amp * pi * (pi * s).cos(), 1.2, 0.5, 0.8],
        |s| [0.0, -amp * pi * pi * (pi * s).sin(), 0.0, 0.0, 0.0],
    )
    .unwrap()
}

/// A warm start from the previous edit's profile gives the cold solve's
/// optimum (duration to 1e-12 relative, b to 1e-7 of its range, T* to 1e-9:
/// both are Newton iterates within the tolerance of one minimiser) in fewer Newton
/// steps; a hint that does not fit (another grid, other end velocities,
/// NaN) is ignored, and a poor one (far outside the feasible set, zeros)
/// still gives the same minimiser.
#[test]
fn a_warm_start_from_the_previous_edit_gives_the_cold_optimum_in_fewer_steps() {
    use rpar_optim_logbarrier::solve::optimize_warm;
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    for vel in [Some(5.0), None] {
        let lim = limits(&robot, vel);
        for (kappa, stages) in [(1e-3, true), (0.05, false)] {
            let p = OptimizerParams { kappa_tau: kappa, kappa_v: kappa, ..OptimizerParams::default() };
            let before = optimize(&robot, &edited_path(200, 0.15), &lim, &p).unwrap();
            let path = edited_path(200, 0.16);
            let cold = optimize(&robot, &path, &lim, &p).unwrap();
            let warm = optimize_warm(&robot, &path, &lim, &p, &before.b).unwrap();
            assert!(((warm.duration - cold.duration) / cold.duration).abs() < 1e-12, "T warm {} cold {}", warm.duration, cold.duration);
            let range = cold.b.iter().fold(0.0f64, |m, v| m.max(*v));
            let db = warm.b.iter().zip(&cold.b).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(db < 1e-7 * range, "max |Δb| {db:e} of {range}");
            // T* is certified to 1e-4 from wherever its method starts; from two
            // iterates of one minimiser it agrees far closer.
            let (ws, cs) = (warm.t_star.unwrap(), cold.t_star.unwrap());
            assert!(((ws - cs) / cs).abs() < 1e-9, "T* warm {ws} cold {cs}");
            assert!(warm.iterations < cold.iterations, "κ {kappa} (stages {stages}): warm {} vs cold {} Newton steps", warm.iterations, cold.iterations);
            let mut far = before.b.clone();
            far.iter_mut().skip(1).take(199).for_each(|v| *v *= 1e6);
            let short = &before.b[..150];
            let mut nan = before.b.clone();
            nan[7] = f64::NAN;
            let mut moving = before.b.clone();
            moving[0] = 0.5;
            for bad in [&far[..], short, &nan[..], &moving[..], &[0.0; 201][..]] {
                // (A hint that fits the grid but is poor starts Newton far off:
                // the same minimiser, to the Newton tolerance.)
                let t = optimize_warm(&robot, &path, &lim, &p, bad).unwrap();
                assert!(((t.duration - cold.duration) / cold.duration).abs() < 1e-9, "T {} vs cold {}", t.duration, cold.duration);
            }
        }
    }
}

/// `optimize_alongside` gives the trajectory of `optimize` / `optimize_warm`
/// to the bit, T* included, and runs the caller's work once on it (its
/// timing, before T* is known) on success, never on failure.
#[test]
fn the_work_alongside_t_star_sees_the_trajectory_once_and_changes_nothing() {
    use rpar_optim_logbarrier::solve::{optimize_alongside, optimize_warm};
    use std::sync::Mutex;
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let lim = limits(&robot, Some(5.0));
    let p = OptimizerParams { kappa_tau: 0.631, kappa_v: 2.51, ..OptimizerParams::default() };
    let before = optimize(&robot, &edited_path(200, 0.15), &lim, &p).unwrap();
    let path = edited_path(200, 0.16);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for hint in [None, Some(&before.b[..])] {
        let plain = match hint {
            Some(b) => optimize_warm(&robot, &path, &lim, &p, b).unwrap(),
            None => optimize(&robot, &path, &lim, &p).unwrap(),
        };
        let seen = Mutex::new(Vec::new());
        let traj = optimize_alongside(&robot, &path, &lim, &p, hint, &|t| seen.lock().unwrap().push((t.duration, bits(&t.b), std::thread::current().id()))).unwrap();
        assert_eq!((traj.duration.to_bits(), bits(&traj.b), traj.t_star.map(f64::to_bits)), (plain.duration.to_bits(), bits(&plain.b), plain.t_star.map(f64::to_bits)));
        assert!(traj.t_star.is_some());
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen.len(), 1, "once");
        assert_eq!((seen[0].0.to_bits(), &seen[0].1), (plain.duration.to_bits(), &bits(&plain.b)));
        assert_ne!(seen[0].2, std::thread::current().id(), "on another thread, next to T*");
    }
    // A path no timing can follow (the upper arm held too far out for 10
    // N·m): an error, and nothing to work on.
    let held = joint_path_from_fns(50, |s| [0.5 * s, -HALF_PI + 0.6, 0.0, 0.0, 0.0], |_| [0.5, 0.0, 0.0, 0.0, 0.0], |_| [0.0; 5]).unwrap();
    let calls = Mutex::new(0);
    let err = optimize_alongside(&robot, &held, robot.limits(), &p, None, &|_| *calls.lock().unwrap() += 1).unwrap_err();
    assert!(matches!(err, PlanError::Infeasible { .. }), "{err}");
    assert_eq!(*calls.lock().unwrap(), 0);
}

/// The primal–dual T* steps only with the rows that are not slack over the
/// whole box 0 ≤ b ≤ B (on the Scorbot most of them: the massless wrist's
/// torques, joints far from their speed bound), and still ends within its
/// certificate of the independent SOCP optimum over every row.
#[test]
fn the_primal_dual_t_star_drops_the_rows_slack_over_the_box_and_keeps_the_optimum() {
    use rpar_optim_logbarrier::exact::RELATIVE_GAP;
    use rpar_optim_logbarrier::primal_dual::{self, DualScratch};
    use rpar_optim_logbarrier::solve::{self, Prepared};
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let n = 60;
    let path = scorbot_path(n);
    for vel in [Some(5.0), None] {
        let lim = limits(&robot, vel);
        let prep = Prepared::new(&robot, &path, &lim, 0.0, 0.0).unwrap();
        let all = common::midpoint_rows_with(&robot, &path, &lim);
        let exact = common::exact_duration(n, &all, 0.0, 0.0);
        let p = OptimizerParams { kappa_tau: 0.631, kappa_v: 2.51, ..OptimizerParams::default() };
        let (_, sol) = solve::solve(&prep, &path, &p).unwrap();
        let w = prep.problem.weights(p.kappa_tau, p.kappa_v);
        let d = primal_dual::to_optimum(&prep.problem, &sol.b, w, &prep.start.upper, RELATIVE_GAP, &mut DualScratch::default()).expect("T*");
        eprintln!("vel {vel:?}: {} of {} rows, {} steps, T* {} (exact {exact})", d.rows, all.len(), d.iterations, d.duration);
        assert!(3 * d.rows < 2 * all.len(), "{} of {} rows kept", d.rows, all.len());
        assert!(d.duration >= exact * (1.0 - 1e-9) && d.duration - exact <= RELATIVE_GAP * exact, "T* {} vs exact {exact}", d.duration);
        assert!(d.lower_bound <= exact * (1.0 + 1e-9));
    }
}
