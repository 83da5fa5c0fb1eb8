//! Runs the `plan_replan` bench's edit + re-plan N times (default 1), for
//! callgrind: `replan_count 5` minus `replan_count 1`, over 4, is one re-plan.
#![allow(missing_docs, clippy::unwrap_used)]
use std::sync::Arc;
use rpar_pipeline::plan::{Planner, repo_assets_root};
use rpar_sdk::mode::ModeContext;
use rpar_sdk::{Frame, Pose, ProbeAction, ProbeEvent};

fn moved_to(x: f64, y: f64, z: f64) -> ProbeEvent {
    ProbeEvent { time: 0.0, tip: Some(Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(x, y, z))), action: Some(ProbeAction::Primary) }
}

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let task = repo_assets_root().join("tasks/case1-pick-and-place.ron");
    let mut planner = Planner::from_task(&task, &rpar_builtins::builtin_registry(&repo_assets_root())).unwrap();
    let robot = Arc::clone(&planner.robot);
    let interp = Arc::clone(&planner.interpolator);
    let ctx = ModeContext { robot: Some(&*robot), interpolator: Some(&*interp) };
    let (x, y) = (0.2608, -0.0699);
    let mut up = false;
    for _ in 0..runs {
        up = !up;
        let z = if up { 0.427 } else { 0.425 };
        planner.mode.handle(&moved_to(x, y, z), &ctx).unwrap();
        let r = planner.replan().unwrap();
        assert!(r.plan.as_ref().is_some_and(|p| p.2.is_some()));
    }
}
