//! The pipeline seam of [`PathFollowMode`] (`rpar plan`): the mode's own path
//! (the curve model by normalised arc length, eq. 5.4), sampling it into EE
//! poses on the ruled surface (eq. 5.6–5.7) with IK on one continuous branch
//! and the swept checks as [`PathIssue`]s, and the report figures (tracking
//! accuracy against the task's ground truth).

use std::collections::BTreeMap;

use std::sync::Arc;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rpar_mode_kit::{BranchIk, Collider, IssueRuns, MotionWalk, Violation};
use rpar_sdk::mode::{IssueReason, ModePath, Motion, MotionCheck, SampledPath};
use rpar_sdk::{Frame, GeometricPath, JointTable, ModeError, Pose, RobotModel};

use crate::check::{SweepReason, check_ruling, ruling_margins};
use crate::indicatrix::indicatrix;
use crate::task::tracking_accuracy;
use crate::workflow::PathFollowMode;

/// The curve model re-parameterised by normalised arc length `a ∈ [0, 1]`
/// (eq. 5.4): `p(a) = c(u(a))` with `|dp/da| = L`, the curve length.
#[derive(Clone)]
pub struct ArcLengthPath {
    curve: Arc<dyn GeometricPath>,
    length: f64,
}

impl ArcLengthPath {
    /// Wraps a curve model of length > 0.
    pub fn new(curve: Arc<dyn GeometricPath>) -> Self {
        let length = curve.arc_length();
        Self { curve, length }
    }

    fn u(&self, a: f64) -> f64 {
        self.curve.param_at_length(a.clamp(0.0, 1.0) * self.length)
    }
}

impl GeometricPath for ArcLengthPath {
    fn position(&self, a: f64) -> Point3<f64> {
        self.curve.position(self.u(a))
    }

    /// dp/da = L t̂.
    fn d1(&self, a: f64) -> Vector3<f64> {
        let c1 = self.curve.d1(self.u(a));
        let speed = c1.norm();
        if speed > 1e-15 { c1 * (self.length / speed) } else { Vector3::zeros() }
    }

    /// d²p/da² = (L/|c'|)² (c'' − (c''·t̂) t̂): the normal part only.
    fn d2(&self, a: f64) -> Vector3<f64> {
        let u = self.u(a);
        let (c1, c2) = (self.curve.d1(u), self.curve.d2(u));
        let speed = c1.norm();
        if speed <= 1e-15 {
            return Vector3::zeros();
        }
        let t = c1 / speed;
        (c2 - t * c2.dot(&t)) * (self.length / speed).powi(2)
    }

    fn arc_length(&self) -> f64 {
        self.length
    }

    /// Equal steps in `a` are equal arc lengths by construction.
    fn arc_length_samples(&self, n: usize) -> Vec<f64> {
        let n = n.max(1);
        (0..=n).map(|k| k as f64 / n as f64).collect()
    }
}

/// The mode's path once every orientation is set: the curve model in `a`,
/// stamps = the control points' `a` (segment i runs from CP_{i+1} to CP_{i+2}).
pub fn own_path(mode: &PathFollowMode) -> Option<ModePath> {
    mode.surface()?;
    let d = mode.directrix()?;
    Some(ModePath { path: Box::new(ArcLengthPath::new(d.path().clone())), stamps: mode.control_points().iter().map(|c| c.a).collect() })
}

/// The robot's links with the task's obstacles. The swept tool capsule is
/// the model of the end-effector: the link that carries the tool (the last)
/// is checked against the other links, and against the obstacles through
/// the capsule only.
fn link_collider(mode: &PathFollowMode, robot: &dyn RobotModel) -> Result<Collider, ModeError> {
    let nd = robot.dof();
    let obstacles = &mode.settings().obstacles;
    Ok(Collider::new(nd, &robot.collision_geometry(), obstacles.iter().map(|o| o.to_parry()).collect(), &[])
        .map_err(|e| ModeError::Rejected(format!("robot collision model: {e}")))?
        .skip_obstacles_for(nd))
}

/// [`InteractionMode::sample_path`](rpar_sdk::InteractionMode::sample_path):
/// `s` is taken as the normalised arc length `a` (exact for [`own_path`]).
/// Pose = curve point + the interpolated EE rotation at `a`; IK on one
/// continuous branch ([`BranchIk`], the task's seed first); at every sample
/// the tool capsule along the ruling against the CFV and the obstacles, and
/// the robot's links against each other and the obstacles (the mode
/// toolkit's [`Collider`], §4.4.3 as in pick-and-place; the last link, which
/// carries the tool, meets the obstacles through the tool capsule: its
/// radius is the task's model of the real tool).
pub fn sample(mode: &PathFollowMode, path: &dyn GeometricPath, s: &[f64], robot: &dyn RobotModel) -> Result<SampledPath, ModeError> {
    let profile = mode.profile().ok_or_else(|| ModeError::Rejected("set every control point's orientation first".into()))?;
    let nd = robot.dof();
    let cfv = (!mode.cfv().is_empty()).then_some(mode.cfv());
    let (nu, sweep, obstacles) = (mode.nu(), &mode.settings().sweep, &mode.settings().obstacles);
    let collider = link_collider(mode, robot)?;
    let mut branch = BranchIk::new(robot, &mode.settings().ik_seed);
    let mut q = JointTable::zeros(s.len(), nd);
    let mut all_ok = true;
    let mut poses = Vec::with_capacity(s.len());
    let mut issues = IssueRuns::new();
    let mut hits = Vec::new();
    for (k, &a) in s.iter().enumerate() {
        let p = path.position(a);
        let Ok(rotation) = profile.rotation(a, &p) else {
            issues.push(IssueReason::Unreachable, k, a, 1);
            all_ok = false;
            poses.push(Pose::from_parts(Frame::Base, Frame::EndEffector, p.coords, UnitQuaternion::identity()));
            continue;
        };
        let pose = Pose::from_parts(Frame::Base, Frame::EndEffector, p.coords, rotation);
        let (qk, problem) = branch.next(&pose);
        if let Some(reason) = problem {
            issues.push(reason, k, a, 1);
            all_ok = false;
        }
        if let Some(v) = qk {
            q.row_mut(k).copy_from_slice(v.as_slice());
            let fk = robot.fk(v.as_slice()).map_err(|e| ModeError::Rejected(format!("fk at a = {a:.4}: {e}")))?;
            collider.hits(&fk.links, &mut hits);
            for h in &hits {
                issues.push(h.reason(), k, a, 1);
            }
        }
        // eq. 5.7: the ruling W = −z_E from the tool tip P towards the flange.
        let w = -(rotation * Vector3::z());
        if let Some(why) = check_ruling(&p, &w, nu, sweep, cfv, obstacles) {
            let reason = match why {
                SweepReason::OutsideVolume => IssueReason::OutsideVolume,
                SweepReason::Obstacle(index) => IssueReason::Obstacle { index },
            };
            issues.push(reason, k, a, 1);
        }
        poses.push(pose);
    }
    Ok(SampledPath { s: s.to_vec(), poses, q: all_ok.then_some(q), issues: issues.into_issues() })
}

/// Checks an executed motion (see `InteractionMode::check_motion`): the
/// swept tool capsule along the ruling of the end-effector pose the robot
/// reaches (W = −z_E, eq. 5.7) against the CFV and the obstacles, and the
/// links against each other and the obstacles (the last link through the
/// capsule only, as in [`sample`]). Walked in steps of at most half the
/// tool radius at any capsule point.
pub fn check_executed(mode: &PathFollowMode, motion: &Motion, robot: &dyn RobotModel) -> Result<MotionCheck, ModeError> {
    let nd = robot.dof();
    let cfv = (!mode.cfv().is_empty()).then_some(mode.cfv());
    let (nu, sweep, obstacles) = (mode.nu(), &mode.settings().sweep, &mode.settings().obstacles);
    let collider = link_collider(mode, robot)?;
    let step = cfv.map_or(sweep.tool_radius, |c| c.radius().min(sweep.tool_radius)) * 0.5;
    let walk = MotionWalk { max_step: step.max(1e-4), tool_reach: nu };
    let mut contacts = Vec::new();
    rpar_mode_kit::check_motion(robot, motion, walk, |poses, state| {
        let e = &poses.end_effector;
        let tip = Point3::from(e.translation.vector);
        let w = -(e.rotation * Vector3::z());
        let (volume, clearance) = ruling_margins(&tip, &w, nu, sweep, cfv, obstacles);
        state.volume_margin = volume;
        if let Some(m) = volume.filter(|m| *m < 0.0) {
            state.violations.push(Violation { reason: IssueReason::OutsideVolume, link: nd, depth: -m });
        }
        if let Some((gap, index)) = clearance.filter(|(g, _)| *g < 0.0) {
            state.violations.push(Violation { reason: IssueReason::Obstacle { index }, link: nd, depth: -gap });
        }
        let links = collider.contacts(&poses.links, &mut contacts);
        state.obstacle_clearance = rpar_mode_kit::motion::min_of(links, clearance.map(|(g, _)| g.max(0.0)));
        state.violations.extend(contacts.iter().map(|c| Violation { reason: c.hit.reason(), link: c.link, depth: c.depth }));
        Ok(())
    })
}

/// Report figures: tracking accuracy of the fitted curve against the
/// task's ground truth (when the section gives one), curve and surface data.
pub fn metrics(mode: &PathFollowMode) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    if let Some(gt) = mode.ground_truth()
        && let Ok(t) = tracking_accuracy(mode, gt)
    {
        m.insert("tracking_mean_mm".into(), t.mean * 1e3);
        m.insert("tracking_max_mm".into(), t.max * 1e3);
        m.insert("trace_mean_mm".into(), t.trace_mean * 1e3);
    }
    if let Some(c) = mode.curve_stats() {
        m.insert("curve_length_mm".into(), c.length * 1e3);
        m.insert("curve_noise_sigma_mm".into(), c.noise_sigma * 1e3);
    }
    m.insert("control_points".into(), mode.control_points().len() as f64);
    let inclination = mode.control_points().iter().filter_map(|c| c.inclination()).fold(None, |b: Option<f64>, v| Some(b.map_or(v, |b| b.max(v))));
    if let Some(i) = inclination {
        m.insert("max_inclination_deg".into(), i.to_degrees());
    }
    if let Some(s) = mode.surface() {
        m.insert("indicatrix_turning_rad".into(), indicatrix(s).total_turning);
        m.insert("ruling_length_mm".into(), s.nu() * 1e3);
    }
    m
}
