//! Case study I end to end through `run_plan` (issue 7).

use std::path::PathBuf;

use rpar_pipeline::plan::{PlanFailure, repo_assets_root, run_plan};
use rpar_sdk::mode::IssueReason;

fn task(name: &str) -> PathBuf {
    repo_assets_root().join("tasks").join(name)
}

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-plan-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn case1_six_points_plans_checks_optimises_and_simulates() {
    let dir = out("case1");
    let report = match run_plan(&task("case1-pick-and-place.ron"), &dir, &rpar_builtins::builtin_registry(&repo_assets_root())) {
        Ok(r) => r,
        Err(e) => panic!("case1 failed: {e}"),
    };
    assert!(report.checks.passed, "{:?}", report.checks.issues);
    let t = report.duration_s.expect("duration");
    assert!(t > 0.5 && t < 20.0, "duration {t}");
    let lb = report.lower_bound_s.expect("lower bound");
    assert!(lb <= t + 1e-9, "lower bound {lb} above {t}");
    // §4.5.3: the tuning loop starts at the smallest κ of the thesis ladder,
    // halts (PD without feed-forward on a time-optimal plan), adjusts gains,
    // re-plans with larger κ and ends with a completed simulation.
    let tuning = report.tuning.as_ref().expect("tuning loop ran");
    for a in &tuning.attempts {
        eprintln!("  {}", a.description);
    }
    eprintln!("tuning: {}", tuning.result);
    assert_eq!(tuning.attempts[0].kappa_tau, 0.01);
    assert_eq!(tuning.attempts[0].outcome, "halted");
    let h = tuning.attempts[0].halt.as_ref().expect("halt");
    assert!(h.mu > 1.0 && (1..=5).contains(&h.joint) && h.time_s > 0.0);
    assert!(tuning.attempts.iter().all(|a| a.try_index <= 5));
    assert!(tuning.completed, "{}", tuning.result);
    let last = tuning.attempts.last().expect("attempts");
    assert_eq!(last.outcome, "completed");
    assert_eq!(tuning.kappa_tau, Some(last.kappa_tau));
    let sim = report.simulation.as_ref().expect("simulated");
    eprintln!("simulation: steps {}, completed {}, max m_u {:.3}, halt {:?}", sim.steps, sim.completed, sim.max_mu, sim.halt);
    assert!(sim.completed && sim.max_mu <= 1.0 && sim.halt.is_none());
    assert_eq!(sim.kappa_tau, last.kappa_tau);
    let ee = sim.max_ee_deviation_mm.expect("EE deviation");
    assert!(ee > 0.0 && ee < 50.0, "max EE deviation {ee} mm");
    assert_eq!(report.program_kappa_tau, Some(last.kappa_tau), "the program is the validated trajectory");
    // The simulated run covers the whole validated plan.
    let t_ok = tuning.duration_s.expect("duration");
    assert!(sim.steps as f64 * 0.01 >= t_ok - 0.011, "{} steps for {t_ok} s", sim.steps);
    assert_eq!(report.kappa_table.len(), 5);
    for f in ["report.json", "joint_path.json", "trajectory.csv", "program.src", "b.svg", "tau.svg", "qd.svg", "path_xy.svg"] {
        assert!(dir.join(f).exists(), "{f} missing; files: {:?}", report.files);
    }
    // The Scorbot's ACL encoder calibration is the shipped placeholder: no program.acl, and the report says why.
    assert!(!dir.join("program.acl").exists());
    assert!(
        report.programs_skipped.len() == 1 && report.programs_skipped[0].starts_with("program.acl: cannot export acl: the encoder calibration"),
        "{:?}",
        report.programs_skipped
    );
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect("read")).expect("json");
    assert_eq!(json["checks"]["passed"], true);
    assert_eq!(json["simulation"]["completed"], true);
    assert!(json["tuning"]["attempts"].as_array().is_some_and(|a| a.len() == tuning.attempts.len()));
    // Issue 18: the validated run's executed motion is checked like the
    // path and keeps the gripper's cylinder inside the CFV (with its margin).
    let e = report.execution.as_ref().expect("the executed motion is checked");
    eprintln!("execution: {}", e.summary);
    assert!(e.collision_free && e.issues.is_empty(), "{}", e.summary);
    assert!(e.states >= sim.steps, "{} states for {} steps", e.states, sim.steps);
    let (exec, planned) = (e.volume_margin_mm.expect("margin"), e.planned_volume_margin_mm.expect("planned margin"));
    assert!(exec > 0.0 && exec < 45.0 && planned > 0.0, "margins {exec} / {planned} mm");
    assert!(e.obstacle_clearance_mm.is_some_and(|c| c > 0.0));
    assert_eq!(json["execution"]["collision_free"], true);
    eprintln!("case1: T = {t:.3} s, lb = {lb:.3}, max m_u = {:.3}, sim {:?}", sim.max_mu, sim.halt);
}

#[test]
fn three_points_leave_the_cfv_and_the_scripted_insertion_fixes_it() {
    let dir = out("three");
    match run_plan(&task("case1-three-points.ron"), &dir, &rpar_builtins::builtin_registry(&repo_assets_root())) {
        Err(PlanFailure::Checks { issues, .. }) => {
            assert!(issues.iter().any(|i| i.reason == IssueReason::OutsideVolume), "{issues:?}");
            for i in &issues {
                eprintln!("three points: {}", i.description);
            }
            // Only the span from the first to the second control point (segment 1:
            // segment 0 is start → first control point) cuts the corner.
            assert!(
                issues.iter().all(|i| i.reason == IssueReason::OutsideVolume && i.segment == 1 && i.segment_end == 1),
                "{issues:?}"
            );
            assert!(issues.iter().all(|i| i.description.starts_with("segment 1 ")), "{issues:?}");
            assert!(dir.join("report.json").exists());
            let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect("read")).expect("json");
            assert_eq!(json["checks"]["passed"], false);
            assert_eq!(json["checks"]["issues"][0]["segment"], 1);
        }
        Err(e) => panic!("expected failed checks, got {e}"),
        Ok(_) => panic!("three-point path should leave the CFV"),
    }
    let dir = out("insert");
    let report = run_plan(&task("case1-three-points-insert.ron"), &dir, &rpar_builtins::builtin_registry(&repo_assets_root())).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.checks.passed);
    assert_eq!(report.points.len(), 2 + 4, "one control point inserted");
    // Inserted into the offending gap, between the first and second control points,
    // at the probe tip (218.4, −158.7, 418.0) mm.
    let p = report.points[2];
    let d = ((p[0] - 0.2184).powi(2) + (p[1] + 0.1587).powi(2) + (p[2] - 0.418).powi(2)).sqrt();
    assert!(d < 1e-9, "points {:?}", report.points);
}

/// The κ_τ ladder cancelled mid-way returns the rungs it solved, equal to
/// the uncancelled ladder's first rungs; progress names the work and counts.
#[test]
fn a_cancelled_ladder_keeps_the_rungs_solved_so_far() {
    use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let planner = rpar_pipeline::plan::Planner::from_task(&task("case1-pick-and-place.ron"), &registry).expect("planner");
    let replan = planner.replan().expect("replan");
    let (jp, _, _) = replan.plan.as_ref().expect("case I plans");
    let context = planner.plan_context();
    let mut prepared = context.optimizer.prepare(&*context.robot, jp, context.robot.limits()).expect("prepare");
    let full = context.ladder(&mut *prepared, &KAPPA_TAU_LADDER);
    assert_eq!(full.len(), KAPPA_TAU_LADDER.len());

    struct CancelAfter<'a> {
        inner: &'a mut dyn rpar_sdk::OptimizerContext,
        progress: &'a rpar_pipeline::Progress,
        solves: usize,
    }
    impl rpar_sdk::OptimizerContext for CancelAfter<'_> {
        fn solve(&mut self, params: &rpar_sdk::OptimizerParams) -> Result<rpar_sdk::Trajectory, rpar_sdk::PlanError> {
            self.solves += 1;
            if self.solves == 3 {
                self.progress.cancel();
            }
            self.inner.solve(params)
        }
    }
    let progress = rpar_pipeline::Progress::new();
    let mut cancelling = CancelAfter { inner: &mut *prepared, progress: &progress, solves: 0 };
    let partial = context.ladder_observed(&mut cancelling, &KAPPA_TAU_LADDER, Some(&progress));
    assert_eq!(partial.len(), 3, "the rung running at the cancel finishes, no other starts");
    for (k, (a, b)) in KAPPA_TAU_LADDER.iter().zip(partial.iter().zip(&full)) {
        let (a, b) = (a.as_ref().expect("solved"), b.as_ref().expect("solved"));
        assert!((a.duration - b.duration).abs() <= 1e-9 * b.duration, "κ_τ {k}: {} vs {}", a.duration, b.duration);
    }
    let s = progress.snapshot();
    assert_eq!((s.what.as_str(), s.done, s.total), ("κ_τ ladder", 3, KAPPA_TAU_LADDER.len()));
}

/// After an edit, `Planner::replan` warm-starts the optimiser from the
/// previous plan: the trajectory of a fresh planner's cold solve (duration
/// to 1e-9, T* to 1e-9, relative) in fewer Newton steps.
#[test]
fn a_replan_after_an_edit_is_warm_and_gives_the_cold_trajectory() {
    use rpar_sdk::mode::ModeContext;
    use rpar_sdk::{Frame, Pose, ProbeAction, ProbeEvent};
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    // Control point 2, moved 2 mm up (as the plan_replan bench does).
    let edit = |planner: &mut rpar_pipeline::plan::Planner| {
        let (robot, interp) = (planner.robot.clone(), planner.interpolator.clone());
        let ctx = ModeContext { robot: Some(&*robot), interpolator: Some(&*interp) };
        let tip = Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(0.2608, -0.0699, 0.427));
        planner.mode.handle(&ProbeEvent { time: 0.0, tip: Some(tip), action: Some(ProbeAction::Primary) }, &ctx).expect("edit");
    };
    let trajectory = |r: &rpar_pipeline::plan::Replan| r.plan.as_ref().expect("case I plans").1.clone();
    let mut warm_planner = rpar_pipeline::plan::Planner::from_task(&task("case1-pick-and-place.ron"), &registry).expect("planner");
    let first = trajectory(&warm_planner.replan().expect("replan"));
    edit(&mut warm_planner);
    let warm = trajectory(&warm_planner.replan().expect("warm replan"));
    let mut cold_planner = rpar_pipeline::plan::Planner::from_task(&task("case1-pick-and-place.ron"), &registry).expect("planner");
    edit(&mut cold_planner);
    let cold = trajectory(&cold_planner.replan().expect("cold replan"));
    assert!((warm.duration - first.duration).abs() > 1e-9, "the edit changed the trajectory");
    assert!(((warm.duration - cold.duration) / cold.duration).abs() < 1e-9, "T warm {} cold {}", warm.duration, cold.duration);
    let (ws, cs) = (warm.t_star.expect("T*"), cold.t_star.expect("T*"));
    assert!(((ws - cs) / cs).abs() < 1e-9, "T* warm {ws} cold {cs}");
    assert!(warm.iterations < cold.iterations, "warm {} vs cold {} Newton steps", warm.iterations, cold.iterations);
}
