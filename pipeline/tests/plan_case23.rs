//! Case studies II and III (path following, thesis ch. 5, §6.4–6.5) end to end
//! through `run_plan` (issue 8): the mode's curve model, ruled surface and
//! swept checks, IK, log-barrier TOPP, the §4.5.3 simulation loop and the ACL
//! program, with the fitted curve's tracking accuracy in `report.json`.

use std::path::PathBuf;

use rpar_pipeline::plan::{Planner, repo_assets_root, run_planner};

fn task(name: &str) -> PathBuf {
    repo_assets_root().join("tasks").join(name)
}

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-plan-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn case(file: &str) {
    let dir = out(file);
    // The programs are written although the Scorbot's ACL calibration is the shipped placeholder.
    let mut planner = Planner::from_task_with(&task(file), &rpar_builtins::builtin_registry(&repo_assets_root()), &Default::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
    planner.task.plan.allow_placeholder_calibration = true;
    let report = run_planner(&planner, &dir).unwrap_or_else(|e| panic!("{file}: {e}"));
    assert!(report.programs_skipped.is_empty(), "{:?}", report.programs_skipped);
    assert!(report.providers.iter().any(|p| p == "mode/path-following"), "{:?}", report.providers);
    // Collision-free against the CFV and the obstacles, reachable on one IK branch.
    assert!(report.checks.passed, "{file}: {:?}", report.checks.issues);
    assert_eq!(report.checks.samples, 2 * report.segments + 1);
    let t = report.duration_s.expect("duration");
    let lb = report.lower_bound_s.expect("lower bound");
    assert!(t > 0.0 && t.is_finite(), "duration {t}");
    assert!(lb <= t + 1e-9, "lower bound {lb} above the duration {t}");
    let sim = report.simulation.as_ref().expect("simulation result");
    let tuning = report.tuning.as_ref().expect("tuning loop ran");
    for a in &tuning.attempts {
        eprintln!("  {file}: {}", a.description);
    }
    let m = &report.mode_metrics;
    let mean = m.get("tracking_mean_mm").copied().expect("tracking accuracy in the report");
    eprintln!(
        "{file}: T = {t:.3} s, lower bound {lb:.3} s, path {:.1} mm, {} control points, tracking mean {mean:.3} mm / max {:.3} mm (raw trace {:.3} mm), sim completed {} max m_u {:.3} at κ_τ {}, EE dev {:?} mm; {}",
        report.path_length_m * 1e3,
        report.points.len(),
        m.get("tracking_max_mm").copied().unwrap_or(f64::NAN),
        m.get("trace_mean_mm").copied().unwrap_or(f64::NAN),
        sim.completed,
        sim.max_mu,
        sim.kappa_tau,
        sim.max_ee_deviation_mm,
        tuning.result
    );
    assert!(mean < 2.0, "{file}: tracking accuracy {mean} mm");
    assert!(sim.steps > 0);
    assert!(sim.completed && sim.max_mu <= 1.0, "{file}: {}", tuning.result);
    assert_eq!(report.program_kappa_tau, tuning.kappa_tau, "the program is the validated trajectory");
    // Issue 18: the swept tool of the executed motion stays in the CFV.
    let e = report.execution.as_ref().expect("the executed motion is checked");
    eprintln!("{file}: execution: {}", e.summary);
    assert!(e.collision_free && e.states >= sim.steps && e.volume_margin_mm.is_some_and(|m| m > 0.0), "{file}: {}", e.summary);
    let acl = std::fs::read_to_string(dir.join("program.acl")).expect("ACL program written");
    assert!(acl.contains("MOVES"), "{acl:.200}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect("report")).expect("json");
    assert_eq!(json["checks"]["passed"], true);
    assert!(json["simulation"].is_object());
    let acc = json["mode_metrics"]["tracking_mean_mm"].as_f64().expect("tracking_mean_mm in report.json");
    assert!(acc < 2.0, "{file}: {acc} mm");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn case2_s_curve_plans_end_to_end() {
    case("case2-s-curve.ron");
}

#[test]
fn case3_circle_plans_end_to_end() {
    case("case3-circle.ron");
}
