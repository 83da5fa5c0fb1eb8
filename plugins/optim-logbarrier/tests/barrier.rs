//! The log-barrier optimiser against an exact SOCP solver of the same
//! discretised problem, and its qualitative behaviour (thesis Fig. 4.8).
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

mod common;

use common::{PlanarArm, exact_duration, midpoint_rows};
use rpar_optim_logbarrier::exact::RELATIVE_GAP;
use rpar_optim_logbarrier::barrier::BarrierProblem;
use rpar_optim_logbarrier::coefficients::{PathCoefficients, Sampling};
use rpar_optim_logbarrier::output::midpoint_velocities;
use rpar_optim_logbarrier::solve::{self, Prepared};
use rpar_optim_logbarrier::{joint_path_from_fns, smallest_kappa_for_duration, solve_ladder};
use rpar_sdk::{JointPath, OptimizerParams, RobotModel, Trajectory};

/// q(s) = q0 + Δ s + A sin(π s): a curved swing in joint space.
pub fn swing(n: usize) -> JointPath {
    let (q0, dl, amp) = ([-0.3, 0.2], [1.5, -0.8], [0.3, 0.4]);
    let pi = std::f64::consts::PI;
    joint_path_from_fns(
        n,
        |s| [q0[0] + dl[0] * s + amp[0] * (pi * s).sin(), q0[1] + dl[1] * s + amp[1] * (pi * s).sin()],
        |s| [dl[0] + amp[0] * pi * (pi * s).cos(), dl[1] + amp[1] * pi * (pi * s).cos()],
        |s| [-amp[0] * pi * pi * (pi * s).sin(), -amp[1] * pi * pi * (pi * s).sin()],
    )
    .unwrap()
}

/// A longer swing against tighter torque limits (T ≈ 1.3 s, so κ_τ = 0.01 is
/// a small fraction of the duration, as on the thesis' paths).
pub fn long_swing(n: usize) -> JointPath {
    let (q0, dl, amp) = ([-1.2, 0.6], [2.6, -1.2], [0.3, 0.4]);
    let pi = std::f64::consts::PI;
    joint_path_from_fns(
        n,
        |s| [q0[0] + dl[0] * s + amp[0] * (pi * s).sin(), q0[1] + dl[1] * s + amp[1] * (pi * s).sin()],
        |s| [dl[0] + amp[0] * pi * (pi * s).cos(), dl[1] + amp[1] * pi * (pi * s).cos()],
        |s| [-amp[0] * pi * pi * (pi * s).sin(), -amp[1] * pi * pi * (pi * s).sin()],
    )
    .unwrap()
}

fn torque_bound() -> PlanarArm {
    PlanarArm::new([25.0, 12.0], [50.0, 50.0])
}

fn velocity_bound() -> PlanarArm {
    PlanarArm::new([60.0, 30.0], [1.2, 1.5])
}

fn params(kt: f64, kv: f64) -> OptimizerParams {
    OptimizerParams { kappa_tau: kt, kappa_v: kv, ..OptimizerParams::default() }
}

fn solve_one(robot: &dyn RobotModel, path: &JointPath, kt: f64, kv: f64) -> Trajectory {
    solve::optimize(robot, path, robot.limits(), &params(kt, kv)).unwrap()
}

fn assert_strictly_inside(robot: &dyn RobotModel, path: &JointPath, t: &Trajectory) {
    let lim = robot.limits().joints();
    let n = path.n_segments();
    let qd_mid = midpoint_velocities(path, &t.b);
    for i in 0..n {
        // Independent torque: RNE at the midpoint with q̇ = q'√b̄, q̈ = q' a + q'' b̄.
        let r = 2 * i + 1;
        let bb = 0.5 * (t.b[i] + t.b[i + 1]);
        let a = (t.b[i + 1] - t.b[i]) * n as f64 / 2.0;
        let (dq, ddq) = (path.dq().row(r), path.ddq().row(r));
        let qd: Vec<f64> = dq.iter().map(|d| d * bb.sqrt()).collect();
        let qdd: Vec<f64> = dq.iter().zip(ddq).map(|(d, dd)| d * a + dd * bb).collect();
        let tau = robot.inverse_dynamics(path.q().row(r), &qd, &qdd).unwrap();
        for j in 0..robot.dof() {
            let tj = t.tau.row(i)[j];
            assert!((tj - tau[j]).abs() < 1e-9 * (1.0 + tau[j].abs()), "segment {i} joint {j}: {tj} vs RNE {}", tau[j]);
            assert!(tj < lim[j].torque_max && tj > lim[j].torque_min, "segment {i} joint {j}: τ = {tj}");
            let v = qd_mid.row(i)[j];
            assert!((v - qd[j]).abs() < 1e-12);
            assert!(v.abs() < lim[j].velocity_max, "segment {i} joint {j}: q̇ = {v}");
        }
    }
}

#[test]
fn barrier_solutions_are_certified_against_the_exact_optimum() {
    let n = 60;
    let path = swing(n);
    for robot in [torque_bound(), velocity_bound()] {
        let t_star = exact_duration(n, &midpoint_rows(&robot, &path), 0.0, 0.0);
        for (kt, kv) in [(2.51, 2.51), (0.631, 0.158), (0.158, 0.04), (0.01, 0.04), (1e-3, 1e-3)] {
            let t = solve_one(&robot, &path, kt, kv);
            let lb = t.lower_bound.expect("certified");
            let gap = t.duration - lb;
            assert!(t.duration >= t_star * (1.0 - 1e-8), "κ=({kt},{kv}): T = {} < T* = {t_star}", t.duration);
            assert!(lb <= t_star * (1.0 + 1e-8), "κ=({kt},{kv}): bound {lb} above T* = {t_star}");
            assert!(t.duration - t_star <= gap + 1e-8 * t_star, "κ=({kt},{kv}): T − T* = {} > gap {gap}", t.duration - t_star);
            assert!(gap <= kt + kv / 2.0 + 1e-6, "κ=({kt},{kv}): gap {gap} above κ_τ + κ_v/2 + ε");
            assert_strictly_inside(&robot, &path, &t);
        }
    }
}

#[test]
fn every_solve_reports_the_exact_optimum_t_star() {
    // T* from the κ → 0 continuation equals the independent SOCP optimum to
    // its certificate (RELATIVE_GAP = 1e-5), whatever κ was asked.
    let n = 60;
    let path = swing(n);
    for robot in [torque_bound(), velocity_bound()] {
        let exact = exact_duration(n, &midpoint_rows(&robot, &path), 0.0, 0.0);
        for (kt, kv) in [(2.51, 2.51), (0.631, 2.51), (0.04, 0.158), (1e-3, 1e-3)] {
            let t = solve_one(&robot, &path, kt, kv);
            let ts = t.t_star.expect("T* on a certified problem");
            assert!(ts >= exact * (1.0 - 1e-9) && ts - exact <= RELATIVE_GAP * exact, "κ=({kt},{kv}): T* = {ts}, exact {exact}");
            let gap = t.gap_to_t_star().unwrap();
            assert!(gap >= 0.0 && (t.duration - ts) / ts == gap);
            // Tighter than the certified bound of the κ solution.
            assert!(ts >= t.lower_bound.unwrap());
        }
    }
    // Viscous friction: no certificate, so no T* either.
    let mut robot = torque_bound();
    robot.friction = [rpar_sdk::Friction { coulomb: 0.8, viscous: 0.5 }; 2];
    assert!(solve_one(&robot, &path, 0.04, 0.04).t_star.is_none());
}

#[test]
fn the_primal_dual_t_star_takes_a_few_steps_and_agrees_with_the_continuation() {
    // Both ways to T* from a barrier solution — the primal–dual
    // predictor–corrector and the barrier continuation — end within their
    // certificates (RELATIVE_GAP) of the independent SOCP optimum; the first
    // in a handful of steps where the continuation takes tens.
    use rpar_optim_logbarrier::exact;
    use rpar_optim_logbarrier::newton::Workspace;
    use rpar_optim_logbarrier::primal_dual::{self, DualScratch};
    let n = 60;
    let path = swing(n);
    let mut scratch = DualScratch::default();
    for robot in [torque_bound(), velocity_bound()] {
        let exact_t = exact_duration(n, &midpoint_rows(&robot, &path), 0.0, 0.0);
        let prep = Prepared::new(&robot, &path, robot.limits(), 0.0, 0.0).unwrap();
        for (kt, kv) in [(2.51, 2.51), (0.631, 2.51), (0.04, 0.158), (1e-3, 1e-3)] {
            let (_, sol) = solve::solve(&prep, &path, &params(kt, kv)).unwrap();
            let w = prep.problem.weights(kt, kv);
            let pd = primal_dual::to_optimum(&prep.problem, &sol.b, w, &prep.start.upper, RELATIVE_GAP, &mut scratch).expect("primal–dual reaches the target");
            let within = |t: f64| t >= exact_t * (1.0 - 1e-9) && t - exact_t <= RELATIVE_GAP * exact_t;
            assert!(within(pd.duration), "κ=({kt},{kv}): primal–dual T* = {}, exact {exact_t}", pd.duration);
            assert!(pd.lower_bound <= exact_t * (1.0 + 1e-9) && pd.duration - pd.lower_bound <= RELATIVE_GAP * pd.duration);
            let cont = exact::barrier_continuation(&prep.problem, &sol.b, &prep.start.upper, kt, kv, &mut Workspace::default(), &mut Vec::new()).expect("continuation");
            assert!(within(cont.t_star), "κ=({kt},{kv}): continuation T* = {}, exact {exact_t}", cont.t_star);
            assert!(pd.iterations <= 12 && pd.iterations < cont.iterations, "κ=({kt},{kv}): {} primal–dual steps, {} continuation steps", pd.iterations, cont.iterations);
            eprintln!("κ=({kt},{kv}): primal–dual {} steps, continuation {} Newton steps", pd.iterations, cont.iterations);
        }
    }
}

#[test]
fn the_ladder_shares_one_t_star() {
    let path = swing(40);
    let robot = torque_bound();
    let ladder = solve_ladder(&robot, &path, robot.limits(), &rpar_sdk::optimizer::KAPPA_TAU_LADDER, &rpar_sdk::optimizer::KAPPA_V_LADDER, &OptimizerParams::default()).unwrap();
    let exact = exact_duration(40, &midpoint_rows(&robot, &path), 0.0, 0.0);
    for e in &ladder {
        let ts = e.trajectory.t_star.unwrap();
        assert_eq!(ts, ladder[0].trajectory.t_star.unwrap(), "κ ({}, {})", e.kappa_tau, e.kappa_v);
        assert!(ts >= exact * (1.0 - 1e-9) && ts - exact <= RELATIVE_GAP * exact);
        assert!(e.trajectory.duration >= ts);
    }
}

#[test]
fn duration_decreases_with_kappa_and_reaches_the_optimum() {
    let n = 60;
    let path = swing(n);
    for robot in [torque_bound(), velocity_bound()] {
        let t_star = exact_duration(n, &midpoint_rows(&robot, &path), 0.0, 0.0);
        let mut last = f64::INFINITY;
        for k in [2.51, 0.631, 0.158, 0.04, 0.01, 1e-3, 1e-4] {
            let t = solve_one(&robot, &path, k, k);
            assert!(t.duration < last, "κ = {k}: T = {} not below {last}", t.duration);
            last = t.duration;
        }
        let rel = (last - t_star) / t_star;
        assert!((0.0..5e-4).contains(&(rel + 1e-9)), "κ = 1e-4: T = {last}, T* = {t_star}, rel {rel}");
    }
}

#[test]
fn newton_converges_to_a_tiny_gradient() {
    let path = swing(80);
    let robot = torque_bound();
    let prep = Prepared::new(&robot, &path, robot.limits(), 0.0, 0.0).unwrap();
    for (kt, kv) in [(0.01, 0.04), (2.51, 2.51)] {
        let (_, sol) = solve::solve(&prep, &path, &params(kt, kv)).unwrap();
        assert!(sol.grad_norm < 1e-9, "‖∇‖ = {}", sol.grad_norm);
        // Recompute ‖∇‖ at the returned b.
        let w = prep.problem.weights(kt, kv);
        let m = prep.problem.n_free();
        let (mut g, mut d, mut o) = (vec![0.0; m], vec![0.0; m], vec![0.0; m - 1]);
        prep.problem.evaluate(&sol.b, w, Some((&mut g, &mut d, &mut o))).unwrap();
        let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(gn < 1e-9, "recomputed ‖∇‖ = {gn}");
        assert!(sol.iterations < 100, "{} iterations", sol.iterations);
    }
}

#[test]
fn gradient_and_hessian_match_finite_differences() {
    let path = swing(12);
    let mut robot = torque_bound();
    robot.friction = [rpar_sdk::Friction { coulomb: 0.5, viscous: 0.3 }; 2];
    for viscous in [false, true] {
        if !viscous {
            robot.friction = [rpar_sdk::Friction { coulomb: 0.5, viscous: 0.0 }; 2];
        } else {
            robot.friction = [rpar_sdk::Friction { coulomb: 0.5, viscous: -0.3 }; 2];
        }
        let coef = PathCoefficients::evaluate(&robot, &path, robot.limits(), Sampling::Midpoints).unwrap();
        let p = BarrierProblem::new(&coef, 0.0, 0.0);
        let start = rpar_optim_logbarrier::start::feasible_start(&p).unwrap();
        let b = start.b.clone();
        let w = p.weights(0.3, 0.2);
        let m = p.n_free();
        let (mut g, mut d, mut o) = (vec![0.0; m], vec![0.0; m], vec![0.0; m - 1]);
        let f0 = p.evaluate(&b, w, Some((&mut g, &mut d, &mut o))).unwrap();
        assert!(f0.is_finite());
        for k in 0..m {
            let h = 1e-6 * b[k + 1];
            let mut bp = b.clone();
            bp[k + 1] += h;
            let mut bm = b.clone();
            bm[k + 1] -= h;
            let (mut gp, mut dp, mut op) = (vec![0.0; m], vec![0.0; m], vec![0.0; m - 1]);
            let fp = p.evaluate(&bp, w, Some((&mut gp, &mut dp, &mut op))).unwrap();
            let fm = p.evaluate(&bm, w, None).unwrap();
            let fd = (fp - fm) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()), "∂Ω/∂b_{}: {fd} vs {}", k + 1, g[k]);
            // Hessian column k by forward differences of the gradient.
            let hd = (gp[k] - g[k]) / h;
            // The viscous curvature safeguard drops one sign of term, so only
            // the exact (v = 0) Hessian must match.
            if !viscous {
                assert!((hd - d[k]).abs() < 1e-3 * (1.0 + d[k].abs()), "H[{k},{k}]: {hd} vs {}", d[k]);
                if k + 1 < m {
                    let ho = (gp[k + 1] - g[k + 1]) / h;
                    assert!((ho - o[k]).abs() < 1e-3 * (1.0 + o[k].abs()), "H[{k},{}]: {ho} vs {}", k + 1, o[k]);
                }
            }
        }
    }
}

#[test]
fn bang_bang_at_small_kappa_and_smoother_at_large_kappa() {
    let path = long_swing(100);
    let robot = PlanarArm::new([17.0, 6.0], [50.0, 50.0]);
    let lim = robot.limits().joints().to_vec();
    let ratio = |t: &Trajectory, i: usize| {
        (0..2)
            .map(|j| {
                let tj = t.tau.row(i)[j];
                tj / if tj >= 0.0 { lim[j].torque_max } else { lim[j].torque_min }
            })
            .fold(0.0f64, f64::max)
    };
    let ladder = solve_ladder(&robot, &path, robot.limits(), &[0.01, 0.04, 0.158, 0.631, 2.51], &[0.04], &OptimizerParams::default()).unwrap();
    assert_eq!(ladder.len(), 5);
    let t01 = &ladder[0].trajectory;
    let saturated: f64 = (0..100).filter(|&i| ratio(t01, i) >= 0.99).map(|i| t01.t[i + 1] - t01.t[i]).sum();
    assert!(saturated / t01.duration >= 0.8, "saturated {:.1} % of the time", 100.0 * saturated / t01.duration);
    let peak = |t: &Trajectory| (0..100).map(|i| ratio(t, i)).fold(0.0, f64::max);
    for w in ladder.windows(2) {
        let (a, b) = (&w[0].trajectory, &w[1].trajectory);
        assert!(b.duration > a.duration, "κ {} → {}: duration {} → {}", w[0].kappa_tau, w[1].kappa_tau, a.duration, b.duration);
        assert!(peak(b) < peak(a), "κ {} → {}: peak {} → {}", w[0].kappa_tau, w[1].kappa_tau, peak(a), peak(b));
        assert!(b.energy < a.energy * 1.5);
    }
}

#[test]
fn ladder_is_warm_started_consistently_and_picks_the_smallest_kappa() {
    let path = swing(40);
    let robot = velocity_bound();
    let p = OptimizerParams::default();
    let ladder = solve_ladder(&robot, &path, robot.limits(), &rpar_sdk::optimizer::KAPPA_TAU_LADDER, &rpar_sdk::optimizer::KAPPA_V_LADDER, &p).unwrap();
    assert_eq!(ladder.len(), 20);
    for e in &ladder {
        let cold = solve_one(&robot, &path, e.kappa_tau, e.kappa_v);
        assert!((cold.duration - e.trajectory.duration).abs() < 1e-9 * cold.duration, "κ ({}, {})", e.kappa_tau, e.kappa_v);
        assert_eq!(e.trajectory.b.len(), 41);
    }
    // The smallest κ_τ whose duration still meets T_required.
    let kv = 0.158;
    let row: Vec<_> = ladder.iter().filter(|e| e.kappa_v == kv).collect();
    let t_req = 0.5 * (row[1].trajectory.duration + row[2].trajectory.duration); // between κ_τ = 0.04 and 0.158
    let pick = smallest_kappa_for_duration(&robot, &path, robot.limits(), &rpar_sdk::optimizer::KAPPA_TAU_LADDER, kv, t_req, &p).unwrap().unwrap();
    assert_eq!(pick.kappa_tau, 0.158);
    assert!(pick.trajectory.duration >= t_req);
    let none = smallest_kappa_for_duration(&robot, &path, robot.limits(), &[0.01, 0.04], kv, 1e3, &p).unwrap();
    assert!(none.is_none());
}

#[test]
fn viscous_friction_is_handled_without_a_certificate() {
    let path = swing(40);
    let mut robot = torque_bound();
    robot.friction = [rpar_sdk::Friction { coulomb: 0.8, viscous: 0.5 }; 2];
    let t = solve_one(&robot, &path, 0.04, 0.04);
    assert!(t.lower_bound.is_none());
    assert!(t.duration.is_finite() && t.duration > 0.0);
    assert_strictly_inside(&robot, &path, &t);
}
