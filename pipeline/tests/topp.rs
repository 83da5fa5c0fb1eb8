//! `rpar topp`'s report (`rpar_pipeline::topp`) for any optimiser.
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use common::{limits_with_velocity, scorbot, torque_bound_path};
use rpar_optim_logbarrier::{LogBarrierOptimizer, ReachabilityOptimizer};
use rpar_pipeline::topp::{ToppRequest, topp_reports};
use rpar_sdk::{Optimizer, OptimizerParams};

#[test]
fn reports_have_the_cli_fields_and_match_the_one_shot_solves() {
    let robot = scorbot();
    let path = torque_bound_path(40);
    let limits = limits_with_velocity(&robot, 5.0);
    let params = OptimizerParams { kappa_tau: 0.04, kappa_v: 0.158, ..OptimizerParams::default() };
    let req = ToppRequest { ladder: false, params, dt: Some(0.01), repeat: 0 };
    let r = topp_reports(&robot, &LogBarrierOptimizer, "optimizer/log-barrier", &path, &limits, &req).unwrap();
    assert_eq!(r.len(), 1);
    let v = serde_json::to_value(&r[0]).unwrap();
    for key in ["optimizer", "kappa_tau", "kappa_v", "duration", "lower_bound", "t_star", "gap_to_t_star", "energy", "iterations", "solve_us", "b", "tau", "qd", "qd_mid", "resampled"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["b"].as_array().unwrap().len(), 41);
    assert_eq!(v["tau"].as_array().unwrap().len(), 40);
    let direct = LogBarrierOptimizer.optimize(&robot, &path, &limits, &params).unwrap();
    assert_eq!(r[0].duration, direct.duration);
    assert!(r[0].lower_bound.unwrap() <= r[0].duration);
    // T* lies between the certified bound and the duration, much closer to
    // the duration than the bound is at this κ.
    let (ts, gap) = (r[0].t_star.unwrap(), r[0].gap_to_t_star.unwrap());
    assert!(r[0].lower_bound.unwrap() <= ts && ts <= r[0].duration, "T* {ts}");
    assert_eq!(gap, (r[0].duration - ts) / ts);
    assert!(r[0].duration - ts < 0.5 * (r[0].duration - r[0].lower_bound.unwrap()));
    let resampled = r[0].resampled.as_ref().unwrap();
    assert!((resampled.t.last().unwrap() - direct.duration).abs() <= 0.01 + 1e-12, "the samples cover the duration");
    assert_eq!(resampled.tau.len(), resampled.t.len());

    let ladder = topp_reports(&robot, &LogBarrierOptimizer, "optimizer/log-barrier", &path, &limits, &ToppRequest { ladder: true, ..req }).unwrap();
    assert_eq!(ladder.len(), 20);
    for e in &ladder {
        let one = LogBarrierOptimizer.optimize(&robot, &path, &limits, &OptimizerParams { kappa_tau: e.kappa_tau, kappa_v: e.kappa_v, ..params }).unwrap();
        assert_eq!(e.duration, one.duration, "κ = ({}, {})", e.kappa_tau, e.kappa_v);
        // One T* for the whole ladder (one prepared path), equal to the
        // single call's to the continuation's certified accuracy.
        assert_eq!(e.t_star, ladder[0].t_star);
        assert!((e.t_star.unwrap() - ts).abs() <= rpar_optim_logbarrier::exact::RELATIVE_GAP * ts);
    }
    let reach = topp_reports(&robot, &ReachabilityOptimizer, "optimizer/reachability", &path, &limits, &req).unwrap();
    assert!(reach[0].lower_bound.unwrap() <= reach[0].duration && reach[0].optimizer == "optimizer/reachability");
    assert!(r[0].repeat.is_none() && v.get("repeat").is_none(), "no repeat unless asked");
}

#[test]
fn repeated_calls_are_timed_in_one_process() {
    let robot = scorbot();
    let path = torque_bound_path(40);
    let limits = limits_with_velocity(&robot, 5.0);
    let req = ToppRequest { ladder: false, params: OptimizerParams::default(), dt: None, repeat: 7 };
    for (id, opt) in [("optimizer/log-barrier", &LogBarrierOptimizer as &dyn Optimizer), ("optimizer/reachability", &ReachabilityOptimizer)] {
        let r = topp_reports(&robot, opt, id, &path, &limits, &req).unwrap();
        let t = r[0].repeat.expect("timed");
        assert_eq!(t.calls, 7);
        assert!(t.min_us > 0.0 && t.min_us <= t.median_us && t.median_us.is_finite(), "{id}: {t:?}");
    }
}
