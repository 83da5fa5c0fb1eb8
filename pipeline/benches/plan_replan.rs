//! Full re-plan after one control-point move (issue 7 done-when): spline →
//! IK → checks → TOPP → simulation for N = 200 with `Planner::replan`
//! (target < 5 ms), on Case I (`assets/tasks/case1-pick-and-place.ron`).
#![allow(missing_docs, clippy::unwrap_used)]

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_pipeline::plan::{Planner, repo_assets_root};
use rpar_sdk::mode::ModeContext;
use rpar_sdk::{Frame, Pose, ProbeAction, ProbeEvent};

fn moved_to(x: f64, y: f64, z: f64) -> ProbeEvent {
    ProbeEvent {
        time: 0.0,
        tip: Some(Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(x, y, z))),
        action: Some(ProbeAction::Primary),
    }
}

fn bench(c: &mut Criterion) {
    let task = repo_assets_root().join("tasks/case1-pick-and-place.ron");
    let mut planner = Planner::from_task(&task, &rpar_builtins::builtin_registry(&repo_assets_root())).unwrap();
    assert_eq!(planner.task.plan.segments, 200);
    let robot = Arc::clone(&planner.robot);
    let interp = Arc::clone(&planner.interpolator);
    let ctx = ModeContext { robot: Some(&*robot), interpolator: Some(&*interp) };
    // Control point 2 (θ = −15°, z = 425 mm), moved 2 mm up and back.
    let (x, y) = (0.2608, -0.0699);
    let mut up = false;
    c.bench_function("replan_after_one_move_n200", |b| {
        b.iter(|| {
            up = !up;
            let z = if up { 0.427 } else { 0.425 };
            planner.mode.handle(&moved_to(x, y, z), &ctx).unwrap();
            let r = planner.replan().unwrap();
            assert!(r.plan.as_ref().is_some_and(|p| p.2.is_some()), "checks, plan and simulation");
            r
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
