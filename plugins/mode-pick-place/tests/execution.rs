//! The executed motion is checked like the planned path (issue 18): on a
//! purpose-built task (a straight carry through a tube of spheres past a
//! sphere obstacle), the planned motion passes, a motion that swings off it
//! leaves the CFV by the depth a brute-force computation gives, a link
//! meets an obstacle placed on the swung arm, an obstacle met only between
//! two far-apart control steps is found by the interpolation, and an arm
//! folded onto its base collides with itself.

use nalgebra::Point3;
use rpar_interp_spline::{InterpScheme, SplineInterpolator};
use rpar_mode_pick_place::PickPlaceMode;
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::mode::{IssueReason, ModeContext, Motion};
use rpar_sdk::{FitOptions, InteractionMode, Interpolator, JointTable, RobotModel};

const INTERP: SplineInterpolator = SplineInterpolator::new(InterpScheme::ClampedCubic);
const PERIOD: f64 = 0.01;

fn scorbot() -> SerialRobot {
    load_robot("scorbot-er7", &repo_assets_root()).expect("preset")
}

/// A straight carry 200 mm across at 350 mm height through a 45 mm tube,
/// with `obstacles` (RON list) beside it.
fn section(obstacles: &str) -> String {
    format!(
        "PickPlaceSection(start_mm: (250.0, -100.0, 350.0), goal_mm: (250.0, 100.0, 350.0), \
         cfv: Sweep(radius_mm: 45.0, step_mm: 5.0, strokes_mm: [[(250.0, -130.0, 340.0), (250.0, 130.0, 340.0)], [(250.0, -130.0, 380.0), (250.0, 130.0, 380.0)], [(250.0, -130.0, 420.0), (250.0, 130.0, 420.0)]]), \
         cylinder: (radius_mm: 20.0, height_mm: 60.0, origin_offset_mm: 30.0), obstacles: [{obstacles}], ik_seed_deg: Some([0.0, -90.0, 40.0, 50.0, 0.0]))"
    )
}

fn mode(robot: &SerialRobot, obstacles: &str) -> PickPlaceMode {
    let ctx = ModeContext { robot: Some(robot), interpolator: Some(&INTERP) };
    let mut m = PickPlaceMode::new();
    m.load_task_section(&section(obstacles), &ctx).expect("the section loads");
    m
}

/// The planned motion: the path sampled at 101 parameters, one control step each.
fn planned(m: &PickPlaceMode, robot: &SerialRobot) -> Motion {
    let ctx = ModeContext { robot: Some(robot), interpolator: Some(&INTERP) };
    let req = m.path_request().expect("start and goal");
    let path = INTERP.fit(&req.points, &FitOptions::default()).expect("fit");
    let s = path.arc_length_samples(100);
    let sampled = m.sample_path(&*path, &s, &ctx).expect("samples");
    assert!(sampled.issues.is_empty(), "the planned path passes: {:?}", sampled.issues);
    let q = sampled.q.expect("reachable");
    Motion { t: (0..s.len()).map(|k| k as f64 * PERIOD).collect(), s, q }
}

/// The motion with `joint` turned by `delta` on steps `from..to`.
fn swung(motion: &Motion, joint: usize, from: usize, to: usize, delta: f64) -> Motion {
    let mut q = motion.q.clone();
    for k in from..to {
        q.row_mut(k)[joint] += delta;
    }
    Motion { q, ..motion.clone() }
}

fn ctx(robot: &SerialRobot) -> ModeContext<'_> {
    ModeContext { robot: Some(robot), interpolator: Some(&INTERP) }
}

#[test]
fn the_planned_motion_passes_with_positive_margins() {
    let robot = scorbot();
    let m = mode(&robot, "Obstacle(name: \"post\", shape: Sphere(radius_mm: 30.0), xyz_mm: (420.0, 0.0, 350.0))");
    let motion = planned(&m, &robot);
    let check = m.check_motion(&motion, &ctx(&robot)).expect("checks");
    assert!(check.issues.is_empty(), "{:?}", check.issues);
    assert!(check.states >= motion.t.len(), "every step checked, {} states", check.states);
    let margin = check.volume_margin.expect("a CFV");
    assert!(margin > 0.0 && margin < 0.045, "inside the tube: {margin}");
    let clearance = check.obstacle_clearance.expect("an obstacle");
    assert!(clearance > 0.01, "clear of the post: {clearance}");
}

#[test]
fn a_swing_off_the_path_leaves_the_cfv_by_the_brute_force_depth() {
    let robot = scorbot();
    let m = mode(&robot, "");
    // The shoulder: the tool swings radially, across the tube.
    let motion = swung(&planned(&m, &robot), 1, 40, 60, 0.2);
    let check = m.check_motion(&motion, &ctx(&robot)).expect("checks");
    let out: Vec<_> = check.issues.iter().filter(|i| i.reason == IssueReason::OutsideVolume).collect();
    assert_eq!(out.len(), 1, "one run: {:?}", check.issues);
    let issue = out[0];
    assert_eq!(issue.link, robot.dof(), "the tool's link");
    // The run lies inside the swung steps (interpolated states reach one step before).
    assert!(issue.t_start >= 39.0 * PERIOD - 1e-12 && issue.t_end <= 60.0 * PERIOD + 1e-12, "{issue:?}");
    assert!(issue.s_start >= motion.s[39] - 1e-12 && issue.s_end <= motion.s[60] + 1e-12, "{issue:?}");
    assert!(issue.t_deepest >= issue.t_start && issue.t_deepest <= issue.t_end);
    assert!(check.volume_margin.is_some_and(|v| (v + issue.depth).abs() < 1e-12), "the margin is minus the depth");
    // Brute force at every swung step: the farthest cylinder point's distance
    // to its nearest centre, minus r0.
    let cfv = m.cfv().expect("cfv");
    let mut pts = Vec::new();
    let brute = (40..60)
        .map(|k| {
            let ee = robot.fk(motion.q.row(k)).expect("fk").end_effector;
            m.cylinder().points_into(&ee, &mut pts);
            pts.iter().map(|p| cfv.centres().iter().map(|c| (c - p).norm()).fold(f64::INFINITY, f64::min) - cfv.radius()).fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(brute > 0.005, "the swing leaves the tube: {brute}");
    assert!((issue.depth - brute).abs() < 1e-9, "depth {} vs brute force {brute}", issue.depth);
}

#[test]
fn a_link_meets_an_obstacle_on_the_swung_arm() {
    let robot = scorbot();
    let clean = mode(&robot, "");
    let plan = planned(&clean, &robot);
    let motion = swung(&plan, 2, 40, 60, -0.3);
    // A 20 mm ball 30 mm beyond the swung wrist (link 3's origin) at the
    // middle step, away from the planned arm.
    let at = |m: &Motion| robot.fk(m.q.row(50)).expect("fk").links[2].translation.vector;
    let (swung_wrist, planned_wrist) = (at(&motion), at(&plan));
    let away = (swung_wrist - planned_wrist).normalize();
    let centre = (swung_wrist + away * 0.03) * 1e3;
    let obstacle = format!("Obstacle(name: \"ball\", shape: Sphere(radius_mm: 20.0), xyz_mm: ({:.3}, {:.3}, {:.3}))", centre.x, centre.y, centre.z);
    let m = mode(&robot, &obstacle);
    let plan = planned(&m, &robot);
    assert!(m.check_motion(&plan, &ctx(&robot)).expect("checks").issues.is_empty(), "the planned motion clears the ball");
    let check = m.check_motion(&motion, &ctx(&robot)).expect("checks");
    let hit = check.issues.iter().find(|i| i.reason == IssueReason::Obstacle { index: 0 }).expect("the swung arm hits it");
    assert!(hit.depth > 0.0 && hit.t_start <= 50.0 * PERIOD && hit.t_end >= 50.0 * PERIOD, "{hit:?}");
    assert!((3..=5).contains(&hit.link), "a link at the wrist: {}", hit.link);
    assert_eq!(check.obstacle_clearance, Some(0.0));
}

#[test]
fn an_obstacle_between_two_far_control_steps_is_found_by_interpolation() {
    let robot = scorbot();
    let clean = mode(&robot, "");
    let plan = planned(&clean, &robot);
    let (a, b) = (plan.q.row(10).to_vec(), plan.q.row(90).to_vec());
    let mid: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    // A 5 mm pin inside the wrist's shape (a cylinder 40 mm along z of
    // link 4) at the joint-space midpoint of the two steps.
    let pin = (robot.fk(&mid).expect("fk").links[3] * Point3::new(0.0, 0.0, 0.04)).coords * 1e3;
    let obstacle = format!("Obstacle(name: \"pin\", shape: Sphere(radius_mm: 5.0), xyz_mm: ({:.3}, {:.3}, {:.3}))", pin.x, pin.y, pin.z);
    let m = mode(&robot, &obstacle);
    let jump = Motion { t: vec![0.0, PERIOD], s: vec![0.1, 0.9], q: JointTable::from_rows(&[a.clone(), b.clone()]).expect("rows") };
    for (k, q) in [a, b].into_iter().enumerate() {
        let alone = Motion { t: vec![0.0], s: vec![0.1], q: JointTable::from_rows(&[q]).expect("row") };
        let c = m.check_motion(&alone, &ctx(&robot)).expect("checks");
        assert!(!c.issues.iter().any(|i| matches!(i.reason, IssueReason::Obstacle { .. })), "end {k} alone is clear: {:?}", c.issues);
    }
    let check = m.check_motion(&jump, &ctx(&robot)).expect("checks");
    assert!(check.states > 5, "the jump is walked in small steps: {}", check.states);
    let hit = check.issues.iter().find(|i| i.reason == IssueReason::Obstacle { index: 0 }).expect("found between the steps");
    assert!(hit.t_start > 0.0 && hit.t_end < PERIOD, "strictly between: {hit:?}");
    assert!(hit.s_start > 0.1 && hit.s_end < 0.9);
}

#[test]
fn a_malformed_motion_is_a_typed_error() {
    let robot = scorbot();
    let m = mode(&robot, "");
    let mut motion = planned(&m, &robot);
    motion.s.pop();
    assert!(m.check_motion(&motion, &ctx(&robot)).is_err(), "sizes disagree");
    let mut motion = planned(&m, &robot);
    motion.q.row_mut(3)[1] = f64::NAN;
    let e = m.check_motion(&motion, &ctx(&robot)).expect_err("NaN");
    assert!(e.to_string().contains("q[3][1]"), "{e}");
    let mut motion = planned(&m, &robot);
    motion.t[5] = -1.0;
    assert!(m.check_motion(&motion, &ctx(&robot)).is_err(), "time going back");
}

/// Folding shoulder, elbow and wrist to their lower limits brings the
/// gripper down onto the base: a self-collision of non-adjacent links.
#[test]
fn folding_the_arm_onto_its_base_is_a_self_collision() {
    let robot = scorbot();
    let m = mode(&robot, "");
    let plan = planned(&m, &robot);
    let mid = plan.q.row(50).to_vec();
    let lim = robot.limits().joints().to_vec();
    let target = [mid[0], lim[1].position_min, lim[2].position_min, lim[3].position_min, mid[4]];
    let rows: Vec<Vec<f64>> = (0..=20).map(|k| mid.iter().zip(&target).map(|(a, b)| a + (b - a) * f64::from(k) / 20.0).collect()).collect();
    let motion = Motion { t: (0..rows.len()).map(|k| k as f64 * PERIOD).collect(), s: vec![0.5; rows.len()], q: JointTable::from_rows(&rows).expect("rows") };
    let check = m.check_motion(&motion, &ctx(&robot)).expect("checks");
    let folded = check.issues.iter().find(|i| matches!(i.reason, IssueReason::SelfCollision { .. })).unwrap_or_else(|| panic!("folding collides: {:?}", check.issues));
    let IssueReason::SelfCollision { link_a, link_b } = folded.reason else { unreachable!() };
    assert!(link_b >= link_a + 2, "never adjacent links: {link_a}–{link_b}");
    assert_eq!(folded.link, link_b);
    assert!(folded.t_start > 0.0, "the unfolded start is free");
    assert!(folded.depth > 0.0 && folded.t_deepest >= folded.t_start && folded.t_deepest <= folded.t_end);
}
