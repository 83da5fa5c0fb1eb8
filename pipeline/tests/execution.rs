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
