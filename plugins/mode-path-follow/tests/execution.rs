//! Path following checks an executed motion like its path (issue 18): the
//! planned motion of case study II passes with the swept tool inside the
//! CFV; the same motion with the wrist pitched off the plan swings the
//! tool capsule out of it, on the tool's link, by more than a millimetre.

use rpar_interp_spline::{InterpScheme, SplineInterpolator};
use rpar_mode_path_follow::task::{PathFollowTask, replay};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::mode::{IssueReason, ModeContext, Motion};
use rpar_sdk::{InteractionMode, RobotModel};

const INTERP: SplineInterpolator = SplineInterpolator::new(InterpScheme::ClampedCubic);

#[test]
fn a_wrist_pitched_off_the_plan_swings_the_tool_out_of_the_cfv() {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).expect("preset");
    let ctx = ModeContext { robot: Some(&robot), interpolator: Some(&INTERP) };
    let task = PathFollowTask::load(&repo_assets_root().join("tasks/case2-s-curve.ron")).expect("shipped task");
    let (mode, _) = replay(&task, &ctx).expect("replays");
    let own = mode.own_path(&ctx).expect("a complete plan");
    let s = own.path.arc_length_samples(100);
    let sampled = mode.sample_path(&*own.path, &s, &ctx).expect("samples");
    assert!(sampled.issues.is_empty(), "{:?}", sampled.issues);
    let q = sampled.q.expect("reachable");
    let planned = Motion { t: (0..s.len()).map(|k| k as f64 * 0.01).collect(), s: s.clone(), q: q.clone() };
    let check = mode.check_motion(&planned, &ctx).expect("checks");
    assert!(check.issues.is_empty(), "{:?}", check.issues);
    assert!(check.states >= s.len() && check.volume_margin.is_some_and(|m| m > 0.0), "{check:?}");

    let mut pitched = planned.clone();
    for k in 40..60 {
        pitched.q.row_mut(k)[3] += 0.6;
    }
    let check = mode.check_motion(&pitched, &ctx).expect("checks");
    let out = check.issues.iter().find(|i| i.reason == IssueReason::OutsideVolume).expect("the tool leaves the CFV");
    assert_eq!(out.link, robot.dof());
    assert!(out.depth > 1e-3, "depth {} m", out.depth);
    assert!(out.t_start >= 0.39 - 1e-12 && out.t_end <= 0.60 + 1e-12, "{out:?}");
    assert!(check.volume_margin.is_some_and(|m| (m + out.depth).abs() < 1e-12 || m < 0.0));
}
