//! Solve time (coefficient evaluation + start + Newton) on the Scorbot ER-VII.
#![allow(missing_docs, clippy::unwrap_used)]

use std::f64::consts::{FRAC_PI_2, PI};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rpar_optim_logbarrier::solve::{optimize, solve};
use rpar_optim_logbarrier::exact::{self, RELATIVE_GAP};
use rpar_optim_logbarrier::newton::Workspace;
use rpar_optim_logbarrier::primal_dual::{self, DualScratch};
use rpar_optim_logbarrier::start::feasible_start;
use rpar_optim_logbarrier::{LogBarrierOptimizer, Prepared, joint_path_from_fns, reachability::ReachabilityOptimizer};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::{JointLimit, JointPath, Limits, Optimizer, OptimizerParams, RobotModel};

fn path(n: usize) -> JointPath {
    joint_path_from_fns(
        n,
        |s| [0.8 * s, -FRAC_PI_2 + 0.15 * (PI * s).sin(), -0.6 + 1.2 * s, 0.5 * s, -0.4 + 0.8 * s],
        |s| [0.8, 0.15 * PI * (PI * s).cos(), 1.2, 0.5, 0.8],
        |s| [0.0, -0.15 * PI * PI * (PI * s).sin(), 0.0, 0.0, 0.0],
    )
    .unwrap()
}

fn limits(robot: &dyn RobotModel, vel: Option<f64>) -> Limits {
    let j = robot.limits().joints().iter().map(|l| JointLimit { velocity_max: vel.unwrap_or(l.velocity_max), ..*l }).collect();
    Limits::new(j).unwrap()
}

fn bench(c: &mut Criterion) {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let params = OptimizerParams { kappa_tau: 0.01, kappa_v: 0.04, ..OptimizerParams::default() };
    for (name, vel) in [("torque-bound", Some(5.0)), ("velocity-bound", None)] {
        let lim = limits(&robot, vel);
        let mut g = c.benchmark_group(format!("log-barrier/{name}"));
        for n in [100, 200, 400, 800] {
            let p = path(n);
            g.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| b.iter(|| optimize(&robot, p, &lim, &params).unwrap()));
        }
        g.finish();
        // The thesis' (and the editor's) κ = (0.631, 2.51): T* is furthest
        // from the barrier solution there.
        let thesis = OptimizerParams { kappa_tau: 0.631, kappa_v: 2.51, ..OptimizerParams::default() };
        let p = path(200);
        c.benchmark_group(format!("log-barrier-thesis-kappa/{name}")).bench_function("200", |b| b.iter(|| optimize(&robot, &p, &lim, &thesis).unwrap()));
        let mut g = c.benchmark_group(format!("reachability/{name}"));
        g.bench_function("200", |b| b.iter(|| ReachabilityOptimizer.optimize(&robot, &p, &lim, &params).unwrap()));
        g.finish();
    }
    // Per-part breakdown at N = 200: the feasible start alone, and Newton +
    // certificate + trajectory from a prepared problem.
    for (name, vel) in [("torque-bound", Some(5.0)), ("velocity-bound", None)] {
        let lim = limits(&robot, vel);
        let p = path(200);
        let prep = Prepared::new(&robot, &p, &lim, params.b_start, params.b_end).unwrap();
        let mut g = c.benchmark_group(format!("parts/{name}"));
        g.bench_function("start/200", |b| b.iter(|| feasible_start(&prep.problem).unwrap()));
        g.bench_function("newton/200", |b| b.iter(|| solve(&prep, &p, &params).unwrap()));
        // T* alone from the barrier solution: the primal–dual method and the
        // barrier continuation it replaced (now its fallback).
        for (label, kt, kv) in [("", params.kappa_tau, params.kappa_v), ("-thesis-kappa", 0.631, 2.51)] {
            let (_, sol) = solve(&prep, &p, &OptimizerParams { kappa_tau: kt, kappa_v: kv, ..params }).unwrap();
            let w = prep.problem.weights(kt, kv);
            let mut scratch = DualScratch::default();
            g.bench_function(format!("t-star-primal-dual{label}/200"), |b| {
                b.iter(|| primal_dual::to_optimum(&prep.problem, &sol.b, w, &prep.start.upper, RELATIVE_GAP, &mut scratch).unwrap())
            });
            let mut work = Vec::new();
            g.bench_function(format!("t-star-continuation{label}/200"), |b| {
                b.iter(|| exact::barrier_continuation(&prep.problem, &sol.b, &prep.start.upper, kt, kv, &mut Workspace::default(), &mut work).unwrap())
            });
        }
        g.finish();
    }
    // The κ_τ ladder (5 values, κ_v = 2.51) at N = 200: one `optimize` per κ
    // against one prepared context solved five times (Optimizer::prepare).
    for (name, vel) in [("torque-bound", Some(5.0)), ("velocity-bound", None)] {
        let lim = limits(&robot, vel);
        let p = path(200);
        let ladder = rpar_sdk::optimizer::KAPPA_TAU_LADDER;
        let at = |kappa_tau: f64| OptimizerParams { kappa_tau, kappa_v: 2.51, ..OptimizerParams::default() };
        let mut g = c.benchmark_group(format!("ladder/{name}"));
        g.bench_function("optimize-per-kappa/200", |b| b.iter(|| ladder.iter().map(|&k| LogBarrierOptimizer.optimize(&robot, &p, &lim, &at(k)).unwrap().duration).sum::<f64>()));
        g.bench_function("prepared-context/200", |b| {
            b.iter(|| {
                let mut ctx = LogBarrierOptimizer.prepare(&robot, &p, &lim).unwrap();
                ladder.iter().map(|&k| ctx.solve(&at(k)).unwrap().duration).sum::<f64>()
            })
        });
        g.finish();
    }
    let mut g = c.benchmark_group("coefficients");
    let p = path(200);
    let lim = limits(&robot, None);
    g.bench_function("200", |b| {
        b.iter(|| rpar_optim_logbarrier::coefficients::PathCoefficients::evaluate(&robot, &p, &lim, rpar_optim_logbarrier::coefficients::Sampling::Midpoints).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
