//! Path following checks the robot's links like pick-and-place (§4.4.3):
//! a link–obstacle collision and a link self-collision on purpose-built
//! variants of case study II are reported as path issues; the shipped task
//! has none.

use nalgebra::{DMatrix, Isometry3, Point3};
use rpar_interp_spline::{InterpScheme, SplineInterpolator};
use rpar_mode_path_follow::task::{PathFollowTask, replay};
use rpar_mode_path_follow::{Obstacle, PathFollowMode};
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::mode::{IssueReason, ModeContext, SampledPath};
use rpar_sdk::robot::{LinkGeometry, LinkShape};
use rpar_sdk::{
    DynamicsTerms, Friction, IkError, InteractionMode, JointVector, Limits, LinkPoses, Pose, RobotError, RobotModel, ToolReach,
};

const INTERP: SplineInterpolator = SplineInterpolator::new(InterpScheme::ClampedCubic);

fn scorbot() -> SerialRobot {
    load_robot("scorbot-er7", &repo_assets_root()).expect("preset")
}

fn case2() -> PathFollowTask {
    PathFollowTask::load(&repo_assets_root().join("tasks/case2-s-curve.ron")).expect("shipped task")
}

fn sample(mode: &PathFollowMode, ctx: &ModeContext<'_>) -> SampledPath {
    let own = mode.own_path(ctx).expect("a complete plan");
    let s = own.path.arc_length_samples(200);
    mode.sample_path(&*own.path, &s, ctx).expect("samples")
}

#[test]
fn a_link_hitting_an_obstacle_away_from_the_tool_is_an_issue() {
    let robot = scorbot();
    let ctx = ModeContext { robot: Some(&robot), interpolator: Some(&INTERP) };
    let (clean, _) = replay(&case2(), &ctx).expect("replays");
    let base = sample(&clean, &ctx);
    assert!(base.issues.is_empty(), "the shipped task is collision-free: {:?}", base.issues);
    // A small sphere on the upper arm (link 2) halfway along the path: far
    // from the tool capsule, so only the link check can see it.
    let q = base.q.as_ref().expect("reachable");
    let fk = robot.fk(q.row(q.rows() / 2)).expect("fk");
    let on_arm = Point3::from((fk.links[1].translation.vector + fk.links[2].translation.vector) * 0.5);
    let tip = Point3::from(fk.end_effector.translation.vector);
    assert!((on_arm - tip).norm() > 0.15, "the obstacle is away from the tool");
    let mut task = case2();
    task.mode_section.obstacles_si = vec![Obstacle::Sphere { centre: on_arm, radius: 0.02 }];
    let (mode, _) = replay(&task, &ctx).expect("the tool clears it: every orientation is accepted");
    assert!(mode.issues().is_empty(), "the swept tool does not touch it");
    let sampled = sample(&mode, &ctx);
    assert!(!sampled.issues.is_empty(), "the link check reports it");
    assert!(sampled.issues.iter().all(|i| i.reason == IssueReason::Obstacle { index: 0 }), "{:?}", sampled.issues);
    assert!(sampled.issues.iter().any(|i| i.covers(0.5)), "{:?}", sampled.issues);
}

/// The Scorbot with a 0.3 m ball on link 1: it meets links 3–5 (not
/// adjacent to it), a self-collision on every sample.
struct BulkyBase(SerialRobot);

impl RobotModel for BulkyBase {
    fn name(&self) -> &str {
        "bulky-base"
    }
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn limits(&self) -> &Limits {
        self.0.limits()
    }
    fn friction(&self) -> &[Friction] {
        self.0.friction()
    }
    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        self.0.fk(q)
    }
    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        self.0.ik(target, seed)
    }
    fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        self.0.jacobian(q)
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        self.0.rnea(q, qd, qdd, terms, tau)
    }
    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        let mut g = self.0.collision_geometry();
        g.push(LinkGeometry { link: 1, offset: Isometry3::identity(), shape: LinkShape::Sphere { radius: 0.3 } });
        g
    }
    fn tool_reach(&self) -> ToolReach {
        self.0.tool_reach()
    }
    fn reachable_tool_pose(&self, target: &Isometry3<f64>) -> Result<Isometry3<f64>, IkError> {
        self.0.reachable_tool_pose(target)
    }
}

#[test]
fn a_link_self_collision_is_an_issue() {
    let robot = BulkyBase(scorbot());
    let ctx = ModeContext { robot: Some(&robot), interpolator: Some(&INTERP) };
    let (mode, _) = replay(&case2(), &ctx).expect("replays");
    let sampled = sample(&mode, &ctx);
    let selfish: Vec<_> = sampled.issues.iter().filter(|i| matches!(i.reason, IssueReason::SelfCollision { link_a: 1, .. })).collect();
    assert!(!selfish.is_empty(), "{:?}", sampled.issues);
    assert!(selfish.iter().any(|i| i.s_start == 0.0 && i.s_end == 1.0), "the whole path: {selfish:?}");
    for i in &selfish {
        let IssueReason::SelfCollision { link_a, link_b } = i.reason else { unreachable!() };
        assert!(link_b > link_a + 1, "adjacent links are never checked: {link_a}–{link_b}");
    }
}

/// An obstacle written as pick-and-place writes it (mm, deg), through the
/// toolkit's shared section type: the same link check sees it.
#[test]
fn obstacles_in_mm_are_read_and_checked_like_the_si_ones() {
    use rpar_mode_kit::section::{ObstacleMm, ObstacleShape};
    let robot = scorbot();
    let ctx = ModeContext { robot: Some(&robot), interpolator: Some(&INTERP) };
    let (clean, _) = replay(&case2(), &ctx).expect("replays");
    let base = sample(&clean, &ctx);
    let q = base.q.as_ref().expect("reachable");
    let fk = robot.fk(q.row(q.rows() / 2)).expect("fk");
    let c = (fk.links[1].translation.vector + fk.links[2].translation.vector) * 0.5e3;
    let mut task = case2();
    task.mode_section.obstacles_mm = vec![ObstacleMm { name: "post".into(), shape: ObstacleShape::Cylinder { radius_mm: 20.0, height_mm: 40.0 }, xyz_mm: (c.x, c.y, c.z), rpy_deg: (0.0, 0.0, 0.0) }];
    let text = ron::to_string(&task.mode_section).expect("serialise");
    assert!(text.contains("obstacles_mm") && text.contains("radius_mm"), "{text:.300}");
    let (mode, _) = replay(&task, &ctx).expect("the tool clears it");
    let sampled = sample(&mode, &ctx);
    assert!(!sampled.issues.is_empty() && sampled.issues.iter().all(|i| i.reason == IssueReason::Obstacle { index: 0 }), "{:?}", sampled.issues);
    task.mode_section.obstacles_mm[0].shape = ObstacleShape::Sphere { radius_mm: -1.0 };
    let err = task.mode_section.validate(Some(5)).expect_err("a negative size is refused");
    assert_eq!(err.field.as_deref(), Some("obstacles_mm[0]"), "{err}");
}
