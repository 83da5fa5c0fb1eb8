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

/// An execution check that reports a violation whenever the run's largest
/// end-effector deviation exceeds `limit_mm` (a stand-in for a CFV whose
/// margin is `limit_mm`), at the time of that deviation.
fn deviation_check(limit_mm: f64) -> impl Fn(&rpar_sdk::Trajectory, &rpar_pipeline::simulate::SimReport) -> Result<rpar_sdk::mode::MotionCheck, String> {
    move |_traj, report| {
        let (k, dev) = report.ee_deviation.iter().enumerate().fold((0, 0.0), |b, (i, &d)| if d > b.1 { (i, d) } else { b });
        let t = k as f64 * report.period;
        let issues = if dev * 1e3 > limit_mm {
            vec![rpar_sdk::mode::MotionIssue {
                t_start: t,
                t_end: t,
                s_start: 0.5,
                s_end: 0.5,
                reason: rpar_sdk::mode::IssueReason::OutsideVolume,
                link: 5,
                depth: dev - limit_mm * 1e-3,
                t_deepest: t,
            }]
        } else {
            Vec::new()
        };
        Ok(rpar_sdk::mode::MotionCheck { issues, states: report.steps(), volume_margin: Some(limit_mm * 1e-3 - dev), obstacle_clearance: None })
    }
}

#[test]
fn an_execution_violation_stiffens_the_lagging_joint_and_counts_as_a_failed_try() {
    let robot = scorbot();
    let path = torque_bound_path(100);
    let limits = limits_with_velocity(&robot, 5.0);
    let config = TuningConfig { sim: sim(), ..TuningConfig::default() };
    let plain = tune(&robot, &LogBarrierOptimizer, &path, &limits, &config, None).unwrap();
    let free = plain.tuned.as_ref().expect("completes without the check");
    let ee = free.report.max_ee_deviation_mm();
    // A margin just below what that run deviates: it now violates, and the
    // loop must find a stiffer or slower setting (or say there is none).
    let check = deviation_check(0.9 * ee);
    let report = tune(&robot, &LogBarrierOptimizer, &path, &limits, &config, Some(&check)).unwrap();
    let collided: Vec<_> = report.attempts.iter().enumerate().filter(|(_, a)| matches!(a.outcome, Outcome::Collides { .. })).collect();
    assert!(!collided.is_empty(), "the run that completed before now collides");
    for (i, a) in &collided {
        let Outcome::Collides { issue, count, max_mu, .. } = &a.outcome else { unreachable!() };
        assert!(*max_mu <= 1.0 && *count == 1 && issue.depth > 0.0);
        if let Some(next) = report.attempts.get(i + 1).filter(|n| n.kappa_tau == a.kappa_tau) {
            // Exactly one joint stiffened: Kp × 1.5, Kd × √1.5.
            let changed: Vec<usize> = (0..a.gains.kp.len()).filter(|&j| next.gains.kp[j] != a.gains.kp[j]).collect();
            assert_eq!(changed.len(), 1, "{:?} → {:?}", a.gains.kp, next.gains.kp);
            let j = changed[0];
            assert!((next.gains.kp[j] / a.gains.kp[j] - 1.5).abs() < 1e-12);
            assert!((next.gains.kd[j] / a.gains.kd[j] - 1.5f64.sqrt()).abs() < 1e-12);
        }
    }
    match &report.tuned {
        Some(t) => {
            let e = t.execution.as_ref().expect("the accepted run was checked");
            assert!(e.issues.is_empty() && t.report.max_ee_deviation_mm() <= 0.9 * ee + 1e-9);
            assert!(report.last_violation.is_some());
        }
        None => assert!(report.last_violation.as_ref().is_some_and(|v| !v.issues.is_empty())),
    }
    // A check that no run can pass: the loop says so, with the last violation.
    let never = deviation_check(-1.0);
    let report = tune(&robot, &LogBarrierOptimizer, &path, &limits, &config, Some(&never)).unwrap();
    assert!(report.tuned.is_none(), "nothing executes collision-free");
    assert!(report.attempts.iter().any(|a| matches!(a.outcome, Outcome::Collides { .. })));
    assert!(report.last_violation.is_some());
}

/// An optimiser context that cancels `progress` once it has solved `after`
/// times: a user pressing Cancel while the work runs.
struct CancelAfter<'a> {
    inner: Box<dyn rpar_sdk::OptimizerContext + 'a>,
    progress: &'a rpar_pipeline::Progress,
    after: usize,
    solves: usize,
}

impl rpar_sdk::OptimizerContext for CancelAfter<'_> {
    fn solve(&mut self, params: &OptimizerParams) -> Result<rpar_sdk::Trajectory, rpar_sdk::PlanError> {
        self.solves += 1;
        if self.solves == self.after {
            self.progress.cancel();
        }
        self.inner.solve(params)
    }
}

#[test]
fn a_cancelled_loop_stops_after_the_running_attempt_and_keeps_its_attempts() {
    let robot = scorbot();
    let path = torque_bound_path(100);
    let limits = limits_with_velocity(&robot, 5.0);
    let config = TuningConfig { sim: sim(), ..TuningConfig::default() };
    let full = tune(&robot, &LogBarrierOptimizer, &path, &limits, &config, None).unwrap();
    assert!(!full.cancelled && full.tuned.is_some());
    let solved_kappas = full.attempts.iter().map(|a| a.kappa_tau.to_bits()).collect::<std::collections::BTreeSet<_>>().len();
    assert!(solved_kappas >= 2, "the uncancelled loop needs more than one κ ({solved_kappas})");

    let progress = rpar_pipeline::Progress::new();
    let mut context = CancelAfter { inner: LogBarrierOptimizer.prepare(&robot, &path, &limits).unwrap(), progress: &progress, after: 1, solves: 0 };
    let report = rpar_pipeline::tune_prepared(&robot, &mut context, &limits, &config, None, Some(&progress)).unwrap();
    assert!(report.cancelled && report.tuned.is_none());
    // Cancelled during the first κ's plan: its first simulation is not run,
    // the attempts so far (none) are kept, no further κ is solved.
    assert_eq!(context.solves, 1);
    assert!(report.attempts.is_empty(), "{:?}", report.attempts);
    let s = progress.snapshot();
    assert_eq!((s.what.as_str(), s.total), ("tuning loop (§4.5.3)", config.kappa_ladder.len() * config.tries_per_kappa));

    // Uncancelled with progress: the same report as without, and progress
    // counts every attempt.
    let progress = rpar_pipeline::Progress::new();
    let mut prepared = LogBarrierOptimizer.prepare(&robot, &path, &limits).unwrap();
    let observed = rpar_pipeline::tune_prepared(&robot, &mut *prepared, &limits, &config, None, Some(&progress)).unwrap();
    assert_eq!(observed, full);
    assert!(progress.snapshot().done >= full.attempts.len());
}
