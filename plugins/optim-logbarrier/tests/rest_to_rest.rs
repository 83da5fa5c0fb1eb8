//! Rest-to-rest joint-space paths (q' = q'' = 0 at both ends) on the shipped
//! robots: the reachability provider solves them (it used to report a false
//! "torque bound exceeded by 0.0000"), its certified bound brackets the exact
//! optimum of an independent SOCP solver, and the log-barrier agrees.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

mod common;

use common::{exact_duration, grid_rows};
use rpar_optim_logbarrier::reachability::solve_grid;
use rpar_optim_logbarrier::{LogBarrierOptimizer, ReachabilityOptimizer, joint_path_from_fns};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::{JointPath, Optimizer, OptimizerParams, RobotModel};

/// q(s) = qa + (qb − qa)(10s³ − 15s⁴ + 6s⁵).
fn quintic(n: usize, qa: &[f64], qb: &[f64]) -> JointPath {
    let nd = qa.len();
    let (qa, d): (Vec<f64>, Vec<f64>) = (qa.to_vec(), qa.iter().zip(qb).map(|(a, b)| b - a).collect());
    let d1 = d.clone();
    let d2 = d.clone();
    joint_path_from_fns(
        n,
        move |s| (0..nd).map(|j| qa[j] + d[j] * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5))).collect::<Vec<_>>(),
        move |s| (0..nd).map(|j| d1[j] * 30.0 * s * s * (1.0 - s) * (1.0 - s)).collect::<Vec<_>>(),
        move |s| (0..nd).map(|j| d2[j] * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3))).collect::<Vec<_>>(),
    )
    .unwrap()
}

/// (robot, start, goal): moves the robots' limits allow (the Scorbot's upper
/// arm stays near vertical, where its 10 N·m hold it).
fn moves() -> Vec<(&'static str, Vec<f64>, Vec<f64>)> {
    vec![
        ("ur5", vec![0.0, -1.2, 1.0, -1.4, -1.57, 0.0], vec![1.2, -0.6, 0.4, -0.8, -1.0, 0.8]),
        ("ur5", vec![-0.5, -1.57, 0.0, -1.57, 0.0, 0.0], vec![0.5, -1.0, 0.8, -1.0, 0.5, -0.5]),
        ("scorbot-er7", vec![0.0, -1.5, -0.6, 0.0, -0.4], vec![0.8, -1.4, 0.6, 0.5, 0.4]),
    ]
}

#[test]
fn reachability_solves_rest_to_rest_paths_within_its_certified_bound_of_the_exact_optimum() {
    let root = repo_assets_root();
    for (id, qa, qb) in moves() {
        let robot = load_robot(id, &root).unwrap();
        let path = quintic(200, &qa, &qb);
        let t = ReachabilityOptimizer.optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap();
        let exact = exact_duration(200, &grid_rows(&robot, &path), 0.0, 0.0);
        let lb = t.lower_bound.unwrap();
        // T(b) ≥ T* ≥ lower bound, to the SOCP's accuracy (≈ 1e-10 relative).
        assert!(t.duration >= exact * (1.0 - 1e-9), "{id}: reachability {} below the exact {exact}", t.duration);
        assert!(lb <= exact * (1.0 + 1e-9), "{id}: bound {lb} above the exact {exact}");
        let slower = (t.duration - exact) / exact;
        assert!(slower < 2e-3, "{id}: greedy {} is {:.3} % slower than the exact {exact}", t.duration, slower * 100.0);
        eprintln!("{id}: T = {:.6} s, T* = {exact:.6} s (+{:.4} %), bound {lb:.6} s", t.duration, slower * 100.0);
        // Feasible at every grid point (to round-off), finite everywhere.
        let lim = robot.limits().joints();
        for i in 0..200 {
            for j in 0..robot.dof() {
                let tau = t.tau.row(i)[j];
                assert!(tau.is_finite() && tau <= lim[j].torque_max + 1e-9 && tau >= lim[j].torque_min - 1e-9, "{id}: τ[{i}][{j}] = {tau}");
                assert!(t.qd.row(i)[j].abs() <= lim[j].velocity_max * (1.0 + 1e-9));
            }
        }
        // The log-barrier (midpoint formulation) solves the same path; the two
        // formulations agree to O(1/N).
        let p = OptimizerParams { kappa_tau: 1e-4, kappa_v: 1e-4, ..OptimizerParams::default() };
        let lb_t = LogBarrierOptimizer.optimize(&robot, &path, robot.limits(), &p).unwrap();
        assert!((lb_t.duration - t.duration).abs() / t.duration < 0.03, "{id}: log-barrier {} vs reachability {}", lb_t.duration, t.duration);
    }
}

#[test]
fn a_greedy_profile_that_reaches_every_range_is_certified_optimal() {
    // A straight joint line with constant q' (no q' = 0 anywhere): the greedy
    // pass is the componentwise maximum and the bound equals the duration.
    let robot = load_robot("ur5", &repo_assets_root()).unwrap();
    let (qa, qb) = ([0.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.2, -0.6, 0.4, -0.8, -1.0, 0.8]);
    let path = joint_path_from_fns(
        200,
        |s| (0..6).map(|j| qa[j] + (qb[j] - qa[j]) * s).collect::<Vec<_>>(),
        |_| (0..6).map(|j| qb[j] - qa[j]).collect::<Vec<_>>(),
        |_| vec![0.0; 6],
    )
    .unwrap();
    let sol = solve_grid(&robot, &path, robot.limits(), 0.0, 0.0).unwrap();
    assert!(sol.is_optimal());
    assert!((sol.lower_bound() - sol.duration()).abs() <= 1e-12 * sol.duration());
    let exact = exact_duration(200, &grid_rows(&robot, &path), 0.0, 0.0);
    assert!((sol.duration() - exact).abs() / exact < 1e-9, "greedy {} exact {exact}", sol.duration());
    // The quintic of the same move is not certified: its greedy profile stops
    // at s_2 (b_2 = 0) where b_2 could reach more.
    let sol = solve_grid(&robot, &quintic(200, &qa, &qb), robot.limits(), 0.0, 0.0).unwrap();
    assert!(!sol.is_optimal() && sol.b[2] == 0.0 && sol.upper[2] > 1.0, "b {:?} upper {:?}", &sol.b[..4], &sol.upper[..4]);
    assert!(sol.lower_bound() < sol.duration());
}

