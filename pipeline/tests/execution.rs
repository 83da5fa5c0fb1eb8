//! Issue 18 end to end: a case I variant whose wrist gains are too soft
//! for the plan carries the gripper out of the CFV before the simulation
//! halts; the re-plan, `report.json` and `rpar plan`'s summary say which
//! link leaves it, when, where on the path and by how much, next to the
//! planned margin.
#![allow(missing_docs, clippy::unwrap_used)]

use rpar_pipeline::plan::{Planner, repo_assets_root, run_planner};
use rpar_sdk::mode::IssueReason;

/// Case study I with soft wrist gains (Kp 5, Kd 0.05 on joints 4–5), the
/// loop off and a slow κ_τ.
fn soft_wrist_task() -> String {
    let text = std::fs::read_to_string(repo_assets_root().join("tasks/case1-pick-and-place.ron")).unwrap();
    let soft = text
        .replace(
            "simulation: (law: PdGravity),",
            "simulation: (law: PdGravity, kp: Some([150.0, 100.0, 50.0, 5.0, 5.0]), kd: Some([100.0, 100.0, 50.0, 0.05, 0.05]), tuning: (enabled: false)),",
        )
        .replace("kappa_tau: 0.631", "kappa_tau: 10.0");
    assert_ne!(soft, text);
    soft
}

#[test]
fn soft_wrist_gains_carry_the_gripper_out_of_the_cfv_and_the_report_says_where() {
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let planner = Planner::from_task_str(&soft_wrist_task(), "soft-wrist.ron", &registry).unwrap();
    let r = planner.replan().unwrap();
    assert!(r.samples.issues.is_empty(), "the planned path passes its checks");
    let (_, traj, sim) = r.plan.as_ref().expect("planned");
    let sim = sim.as_ref().expect("simulated");
    let check = r.execution.as_ref().expect("the executed motion is checked");
    let out = check.issues.iter().find(|i| i.reason == IssueReason::OutsideVolume).expect("the gripper leaves the CFV");
    assert_eq!(out.link, planner.robot.dof(), "the link that carries the gripper");
    let t_end = (sim.steps() - 1) as f64 * sim.period;
    assert!(out.t_start >= 0.0 && out.t_end <= t_end + 1e-12 && out.t_start <= out.t_deepest && out.t_deepest <= out.t_end, "{out:?}");
    assert!(out.s_start >= 0.0 && out.s_end <= 1.0 && out.s_start <= out.s_end);
    // The path parameter is the plan's at those times.
    let s_at = rpar_pipeline::simulate::execution::path_parameter_at(traj, out.t_start);
    assert!((s_at - out.s_start).abs() < 1e-12);
    assert!(out.depth > 1e-3 && out.depth < 0.1, "depth {} m", out.depth);
    assert!(check.volume_margin.is_some_and(|m| m < 0.0));

    let dir = std::env::temp_dir().join(format!("rpar-execution-test-{}", std::process::id()));
    let report = run_planner(&planner, &dir).unwrap();
    let e = report.execution.as_ref().expect("execution in the report");
    assert!(!e.collision_free && !e.issues.is_empty());
    assert!(e.volume_margin_mm.is_some_and(|m| m < -1.0), "{:?}", e.volume_margin_mm);
    assert!(e.planned_volume_margin_mm.is_some_and(|m| m > 0.0), "the plan itself stays inside: {:?}", e.planned_volume_margin_mm);
    let first = &e.issues[0];
    assert!(first.description.contains("link 5") && first.description.contains("mm deep"), "{}", first.description);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["execution"]["collision_free"], false);
    assert_eq!(json["execution"]["issues"][0]["reason"], "OutsideVolume");
    assert!(json["execution"]["issues"][0]["depth_mm"].as_f64().is_some_and(|d| d > 1.0));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 18: when no trajectory exists (the shoulder's static gravity torque
/// exceeds its bound), the failure names the path-parameter stretch, the
/// joint, the constraint and by how much, and `report.json` holds it.
#[test]
fn an_infeasible_path_names_the_stretch_joint_and_excess() {
    let dir = std::env::temp_dir().join(format!("rpar-infeasible-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The Scorbot with a 1 N·m shoulder: gravity alone needs more.
    let preset = std::fs::read_to_string(repo_assets_root().join("robots/scorbot-er7/robot.ron")).unwrap();
    let weak = preset.replacen("range_deg_or_mm: (-130.0, 35.0), velocity_max_si: 1.0, effort_max_si: 10.0", "range_deg_or_mm: (-130.0, 35.0), velocity_max_si: 1.0, effort_max_si: 1.0", 1);
    assert_ne!(weak, preset, "the shoulder's limits line");
    let robot_file = dir.join("weak-shoulder.ron");
    std::fs::write(&robot_file, weak).unwrap();
    let text = std::fs::read_to_string(repo_assets_root().join("tasks/case1-pick-and-place.ron")).unwrap();
    let task = text.replace(
        "robot: \"robot/scorbot-er7\",",
        &format!("robot: \"robot/serial-chain\",\n    robot_options: {{\"path\": \"{}\"}},", robot_file.display()),
    );
    assert_ne!(task, text);
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let planner = Planner::from_task_str(&task, "weak.ron", &registry).unwrap();
    let r = planner.replan().unwrap();
    assert!(r.samples.issues.is_empty() && r.plan.is_none());
    let stretch = r.infeasible.as_ref().expect("no trajectory exists");
    assert_eq!(stretch.joint, 1, "the shoulder");
    assert_eq!(stretch.constraint, "torque");
    assert!(stretch.excess > 0.5, "gravity needs well over 1 N·m: {}", stretch.excess);
    assert!(stretch.s_start >= 0.0 && stretch.s_start <= stretch.s_end && stretch.s_end <= 1.0, "{stretch:?}");
    let text = stretch.to_string();
    assert!(text.contains("joint 2 torque") && text.contains("s = "), "{text}");
    let err = run_planner(&planner, &dir.join("out")).expect_err("infeasible");
    assert!(matches!(&err, rpar_pipeline::plan::PlanFailure::Infeasible { .. }), "{err}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(json["infeasible"]["joint"], 1);
    assert!(json["infeasible"]["s_end"].as_f64().is_some_and(|s| s > 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}
