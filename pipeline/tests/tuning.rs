//! The done-when test of the simulation: on a torque-bound Scorbot path the
//! feed-forward-free PD with the thesis gains halts (m_u > 1) at κ_τ = 0.01,
//! and the §4.5.3 loop finds a κ where it completes with m_u ≤ 1.
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use common::{limits_with_velocity, scorbot, torque_bound_path};
use rpar_optim_logbarrier::LogBarrierOptimizer;
use rpar_pipeline::tuning::{Outcome, TuningConfig, tune};
use rpar_pipeline::{SimConfig, simulate_trajectory};
use rpar_sdk::error::Constraint;
use rpar_sdk::{Optimizer, OptimizerParams};

/// 1 ms control period: at the 10 ms default the thesis' base gains
/// (Kd = 100 on ≈ 0.3 kg·m² with the arm upright) make the discrete PD ring
/// and it halts at every κ (see pipeline/README.md).
fn sim() -> SimConfig {
    SimConfig { control_period: 1e-3, ..SimConfig::for_robot(&scorbot()) }
}

#[test]
fn pd_halts_at_kappa_0_01_and_the_loop_finds_a_kappa_that_completes() {
    let robot = scorbot();
    let path = torque_bound_path(100);
    let limits = limits_with_velocity(&robot, 5.0);

    let params = OptimizerParams { kappa_tau: 0.01, ..OptimizerParams::default() };
    let plan = LogBarrierOptimizer.optimize(&robot, &path, &limits, &params).unwrap();
    let r = simulate_trajectory(&robot, &plan, &limits, &sim()).unwrap();
    let halt = r.halt.clone().expect("PD without feed-forward cannot keep up at κ_τ = 0.01");
    println!("κ_τ = 0.01 (T = {:.3} s): {halt}", plan.duration);
    assert!(halt.mu > 1.0 && halt.constraint == Constraint::Torque);
    assert!(halt.time < plan.duration);

    let config = TuningConfig { sim: sim(), ..TuningConfig::default() };
    let report = tune(&robot, &LogBarrierOptimizer, &path, &limits, &config, None).unwrap();
    for a in &report.attempts {
        println!("κ_τ {:<6} try {} Kd {:?}: {:?}", a.kappa_tau, a.try_index, a.gains.kd, a.outcome);
    }
    let first = &report.attempts[0];
    assert!(first.kappa_tau == 0.01 && matches!(first.outcome, Outcome::Halted(_)));
    let tuned = report.tuned.as_ref().expect("the loop finds a κ that completes");
    assert!(tuned.kappa_tau > 0.01);
    assert!(tuned.report.completed() && tuned.report.max_mu() <= 1.0, "m_u {}", tuned.report.max_mu());
    let ee = tuned.report.max_ee_deviation_mm();
    println!("completed at κ_τ = {} with max m_u {:.3}, max EE deviation {ee:.2} mm", tuned.kappa_tau, tuned.report.max_mu());
    assert!(ee.is_finite() && ee > 0.0 && ee < 50.0, "max EE deviation {ee} mm");
    match &report.attempts.last().unwrap().outcome {
        Outcome::Completed { max_mu, max_ee_deviation_mm } => {
            assert!(*max_mu <= 1.0 && (*max_ee_deviation_mm - ee).abs() < 1e-12);
        }
        other => panic!("last attempt {other:?}"),
    }
    // At most k = 5 tries per κ.
    assert!(report.attempts.iter().all(|a| a.try_index <= 5));
}
