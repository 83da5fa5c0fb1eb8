//! [`PickPlaceMode`]: the pick-and-place workflow (Fig. 4.1) as an
//! [`InteractionMode`].
//!
//! Steps: `set-start-goal` → `demonstrate-cfv` → `create-control-points` →
//! `modify` → `plan` → `simulate` → `export`. What each action does:
//!
//! | step | Primary | other |
//! |---|---|---|
//! | set-start-goal | set start, then goal (IK-reachable) | Undo/Redo |
//! | demonstrate-cfv | start a stroke (tip samples become spheres until Release) | Release, Cancel (drop stroke) |
//! | create-control-points | add a control point at the tip (reachable, BC in CFV) | Undo/Redo |
//! | modify | move the highlighted point to the tip | Delete, Insert (eq. 4.4 selection), Undo/Redo |
//! | plan, simulate, export | — (the host plans) | — |
//!
//! `NextStep`/`Confirm` and `PreviousStep` move between steps. Every error
//! leaves the mode unchanged.

use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use rpar_sdk::mode::{
    ModeContext, ModeResponse, Motion, MotionCheck, ParamValue, Parameter, PathIssue, PathRequest, SampledPath, SectionError,
    StepInfo,
};
use rpar_sdk::{
    FitOptions, Frame, GeometricPath, IkError, InteractionMode, JointVector, ModeError, Overlay, Pose,
    ProbeAction, ProbeEvent, RobotModel,
};

use rpar_mode_kit::Cfv;
use rpar_mode_kit::Collider;
use crate::cylinder::BoundingCylinder;
use crate::section::{Operations, PickPlaceSection, point_mm};

mod overlay;
mod planning;
mod section_load;

/// Workflow steps, in order.
pub const STEPS: [(&str, &str, &str); 7] = [
    ("set-start-goal", "Start and goal", "Primary at the pick point, then at the place point"),
    ("demonstrate-cfv", "Demonstrate the free space", "Hold Primary and sweep the probe through the free space"),
    ("create-control-points", "Create control points", "Primary places a control point at the probe tip"),
    ("modify", "Modify control points", "Delete/Insert at the highlighted point or gap; Primary moves it"),
    ("plan", "Plan", "The path is optimised; NextStep to simulate"),
    ("simulate", "Simulate", "Run the trajectory on the dynamics model"),
    ("export", "Export", "Write the robot program"),
];
const SET: usize = 0;
const DEMO: usize = 1;
const CREATE: usize = 2;
const MODIFY: usize = 3;


/// The part of the mode that undo/redo restores.
#[derive(Clone, Debug, PartialEq, Default)]
struct Edit {
    start: Option<Point3<f64>>,
    goal: Option<Point3<f64>>,
    control_points: Vec<Point3<f64>>,
}

/// What the probe currently highlights in `modify` (eq. 4.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// Control point i (0-based among the control points).
    Point(usize),
    /// The gap before control point i (i = 0: between start and the first).
    Gap(usize),
}

/// The pick-and-place interaction mode.
#[derive(Clone)]
pub struct PickPlaceMode {
    step: usize,
    edit: Edit,
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    cfv: Option<Arc<Cfv>>,
    r0: f64,
    stroke: Option<Vec<Point3<f64>>>,
    recorded: Vec<Point3<f64>>,
    cylinder: BoundingCylinder,
    collider: Option<Arc<Collider>>,
    seed: Option<Vec<f64>>,
    ops: Operations,
    tip: Option<Point3<f64>>,
    /// Stride between samples that get CFV/collision checks (IK runs on all).
    check_stride: usize,
    /// The obstacles as drawable meshes.
    obstacle_meshes: Vec<ObstacleMesh>,
}

/// An obstacle's name, vertices in B and triangles, for the overlay.
type ObstacleMesh = (String, Vec<Point3<f64>>, Vec<[u32; 3]>);

impl Default for PickPlaceMode {
    fn default() -> Self {
        Self::new()
    }
}

/// The EE pose the mode uses at a path point: gripper axis z_E straight
/// down (−z_B), x_E radial, so the roll joint stays put while the base turns.
pub fn tool_down_pose(p: &Point3<f64>) -> Isometry3<f64> {
    let psi = p.y.atan2(p.x);
    let (s, c) = psi.sin_cos();
    let m = Matrix3::new(c, s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0);
    let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Isometry3::from_parts(Translation3::from(p.coords), r)
}

fn rejected(msg: impl Into<String>) -> ModeError {
    ModeError::Rejected(msg.into())
}

fn mm(p: &Point3<f64>) -> String {
    format!("({:.1}, {:.1}, {:.1}) mm", p.x * 1e3, p.y * 1e3, p.z * 1e3)
}

impl PickPlaceMode {
    /// An empty mode in the first step, with the thesis' default cylinder.
    pub fn new() -> Self {
        Self {
            step: SET,
            edit: Edit::default(),
            undo: Vec::new(),
            redo: Vec::new(),
            cfv: None,
            r0: 0.03,
            stroke: None,
            recorded: Vec::new(),
            cylinder: BoundingCylinder::thesis_default(),
            collider: None,
            seed: None,
            ops: Operations::default(),
            tip: None,
            check_stride: 2,
            obstacle_meshes: Vec::new(),
        }
    }

    /// Sets the allowed operations (e.g. from a study profile).
    pub fn set_operations(&mut self, ops: Operations) {
        self.ops = ops;
    }

    /// The control points (m, in B).
    pub fn control_points(&self) -> &[Point3<f64>] {
        &self.edit.control_points
    }

    /// The CFV, once demonstrated or loaded.
    pub fn cfv(&self) -> Option<&Cfv> {
        self.cfv.as_deref()
    }

    /// The swept model.
    pub fn cylinder(&self) -> &BoundingCylinder {
        &self.cylinder
    }

    /// The collision model, once a robot is known.
    pub fn collider(&self) -> Option<&Collider> {
        self.collider.as_deref()
    }

    /// What the probe highlights (eq. 4.4): the nearest control point, or
    /// the gap whose chord is nearest, whichever is closer to the tip.
    pub fn selection(&self) -> Option<Selection> {
        self.tip.and_then(|t| self.select(&t))
    }

    /// eq. 4.4: v_poi minimises S(V_k, O₀) over the control points; for
    /// insertion the candidates are the chords V_j–V_{j+1} of the point list
    /// (start and goal included).
    pub fn select(&self, tip: &Point3<f64>) -> Option<Selection> {
        let nearest = self
            .edit
            .control_points
            .iter()
            .enumerate()
            .map(|(i, v)| (i, (v - tip).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let all = self.all_points();
        let gap = all
            .windows(2)
            .enumerate()
            .map(|(i, w)| (i, segment_distance(tip, &w[0], &w[1])))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match (nearest, gap) {
            (Some((i, d)), Some((g, dg))) => Some(if d <= dg * 1.5 { Selection::Point(i) } else { Selection::Gap(g) }),
            (Some((i, _)), None) => Some(Selection::Point(i)),
            (None, Some((g, _))) => Some(Selection::Gap(g)),
            (None, None) => None,
        }
    }

    fn all_points(&self) -> Vec<Point3<f64>> {
        let mut v = Vec::with_capacity(self.edit.control_points.len() + 2);
        v.extend(self.edit.start);
        v.extend(self.edit.control_points.iter().copied());
        v.extend(self.edit.goal);
        v
    }

    fn robot<'a>(ctx: &ModeContext<'a>) -> Result<&'a dyn RobotModel, ModeError> {
        ctx.robot.ok_or_else(|| rejected("no active robot model"))
    }

    fn default_seed(robot: &dyn RobotModel) -> Vec<f64> {
        robot.limits().joints().iter().map(|l| 0.5 * (l.position_min + l.position_max)).collect()
    }

    fn solve(&self, robot: &dyn RobotModel, p: &Point3<f64>, seed: &[f64]) -> Result<JointVector, IkError> {
        let pose = Pose::new(Frame::Base, Frame::EndEffector, tool_down_pose(p));
        let sols = robot.ik(&pose, seed)?;
        sols.into_iter().next().ok_or(IkError::Unreachable { distance_m: 0.0 })
    }

    /// Checks a point for use as start, goal or control point: reachable,
    /// swept model inside the CFV (when one exists), no collision.
    fn validate_point(&self, robot: &dyn RobotModel, p: &Point3<f64>, what: &str) -> Result<(), ModeError> {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(rejected(format!("{what}: position is not finite")));
        }
        let seed = self.seed.clone().unwrap_or_else(|| Self::default_seed(robot));
        let q = self
            .solve(robot, p, &seed)
            .map_err(|e| rejected(format!("{what} at {} is unreachable: {e}", mm(p))))?;
        if let Some(cfv) = &self.cfv
            && !self.cylinder.inside(cfv, &tool_down_pose(p))
        {
            return Err(rejected(format!("{what} at {}: the bounding cylinder leaves the CFV", mm(p))));
        }
        if let Some(col) = &self.collider {
            let fk = robot.fk(q.as_slice()).map_err(|e| rejected(e.to_string()))?;
            let mut hits = Vec::new();
            col.hits(&fk.links, &mut hits);
            if let Some(h) = hits.first() {
                return Err(rejected(format!("{what} at {}: {}", mm(p), h)));
            }
        }
        Ok(())
    }

    fn push_edit(&mut self, next: Edit) {
        let prev = std::mem::replace(&mut self.edit, next);
        self.undo.push(prev);
        self.redo.clear();
    }

    fn ensure_collider(&mut self, robot: &dyn RobotModel) -> Result<(), ModeError> {
        if self.collider.is_none() {
            let c = Collider::new(robot.dof(), &robot.collision_geometry(), Vec::new(), &[])
                .map_err(|e| rejected(e.to_string()))?;
            self.collider = Some(Arc::new(c));
        }
        Ok(())
    }

    fn not_allowed(&self, a: ProbeAction) -> ModeError {
        ModeError::NotAllowed { action: a.to_string(), step: STEPS[self.step].0.to_owned() }
    }

    fn undo_redo(&mut self, a: ProbeAction) -> Result<ModeResponse, ModeError> {
        if !self.ops.undo {
            return Err(self.not_allowed(a));
        }
        let (from, to) = if a == ProbeAction::Undo { (&mut self.undo, &mut self.redo) } else { (&mut self.redo, &mut self.undo) };
        let e = from.pop().ok_or_else(|| rejected(format!("nothing to {}", a.to_string().to_lowercase())))?;
        to.push(std::mem::replace(&mut self.edit, e));
        Ok(ModeResponse::PathChanged)
    }

    fn next_step(&mut self) -> Result<ModeResponse, ModeError> {
        match self.step {
            SET if self.edit.start.is_none() || self.edit.goal.is_none() => {
                return Err(rejected("set both start and goal first"));
            }
            DEMO => {
                let mut centres = self.cfv.as_ref().map(|c| c.centres().to_vec()).unwrap_or_default();
                centres.extend(self.recorded.iter().copied());
                centres.extend(self.stroke.iter().flatten().copied());
                if centres.is_empty() {
                    return Err(rejected("the CFV is empty: demonstrate the free space first"));
                }
                let cfv = Cfv::new(centres, self.r0).map_err(|e| rejected(e.to_string()))?;
                self.cfv = Some(Arc::new(cfv));
                self.recorded.clear();
                self.stroke = None;
            }
            MODIFY | CREATE if self.path_request().is_none() => return Err(rejected("no path yet")),
            s if s + 1 >= STEPS.len() => return Err(rejected("already at the last step")),
            _ => {}
        }
        self.step += 1;
        Ok(ModeResponse::StepChanged { to: STEPS[self.step].0.to_owned() })
    }

}

/// Distance from x to the segment a–b.
fn segment_distance(x: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let u = if l2 > 0.0 { ((x - a).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * u - x).norm()
}

impl InteractionMode for PickPlaceMode {
    fn snapshot(&self) -> Option<Box<dyn InteractionMode>> {
        Some(Box::new(self.clone()))
    }

    fn motion_is_input(&self) -> bool {
        self.stroke.is_some()
    }

    fn steps(&self) -> Vec<StepInfo> {
        STEPS.iter().map(|(id, title, hint)| StepInfo { id: (*id).into(), title: (*title).into(), hint: (*hint).into() }).collect()
    }

    fn current_step(&self) -> usize {
        self.step
    }

    fn handle(&mut self, e: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
        let tip = e.tip.as_ref().map(|p| Point3::from(p.translation()));
        if let (Some(t), Some(pose)) = (tip, e.tip.as_ref()) {
            if pose.parent != Frame::Base {
                return Err(rejected(format!("probe tip must be in frame B, got {}", pose.parent)));
            }
            if !(t.x.is_finite() && t.y.is_finite() && t.z.is_finite()) {
                return Err(rejected("probe tip is not finite"));
            }
        }
        let need_tip = || tip.ok_or_else(|| rejected("the probe is not tracked"));
        let Some(a) = e.action else {
            // Movement only.
            if let (Some(t), Some(stroke)) = (tip, self.stroke.as_mut()) {
                stroke.push(t);
                self.tip = Some(t);
                return Ok(ModeResponse::OverlayChanged);
            }
            let before = self.selection();
            self.tip = tip.or(self.tip);
            return Ok(if self.step == MODIFY && self.selection() != before { ModeResponse::OverlayChanged } else { ModeResponse::Unchanged });
        };
        let resp = match (self.step, a) {
            (_, ProbeAction::NextStep | ProbeAction::Confirm) => self.next_step(),
            (s, ProbeAction::PreviousStep) => {
                if s == 0 {
                    return Err(rejected("already at the first step"));
                }
                self.stroke = None;
                self.step -= 1;
                Ok(ModeResponse::StepChanged { to: STEPS[self.step].0.to_owned() })
            }
            (SET | CREATE | MODIFY, ProbeAction::Undo | ProbeAction::Redo) => self.undo_redo(a),
            (SET, ProbeAction::Primary) => {
                let t = need_tip()?;
                let robot = Self::robot(ctx)?;
                self.ensure_collider(robot)?;
                let mut next = self.edit.clone();
                if next.start.is_none() {
                    self.validate_point(robot, &t, "start")?;
                    next.start = Some(t);
                } else if next.goal.is_none() {
                    self.validate_point(robot, &t, "goal")?;
                    next.goal = Some(t);
                } else {
                    return Err(rejected("start and goal are set (Undo to change them)"));
                }
                self.push_edit(next);
                Ok(ModeResponse::PathChanged)
            }
            (DEMO, ProbeAction::Primary) => {
                let t = need_tip()?;
                if let Some(s) = self.stroke.take() {
                    self.recorded.extend(s);
                }
                self.stroke = Some(vec![t]);
                Ok(ModeResponse::OverlayChanged)
            }
            (DEMO, ProbeAction::Release) => {
                let s = self.stroke.take().ok_or_else(|| rejected("no stroke is being recorded"))?;
                self.recorded.extend(s);
                Ok(ModeResponse::OverlayChanged)
            }
            (DEMO, ProbeAction::Cancel) => {
                self.stroke.take().ok_or_else(|| rejected("no stroke is being recorded"))?;
                Ok(ModeResponse::OverlayChanged)
            }
            (CREATE, ProbeAction::Primary) => {
                let t = need_tip()?;
                let robot = Self::robot(ctx)?;
                self.ensure_collider(robot)?;
                self.validate_point(robot, &t, "control point")?;
                let mut next = self.edit.clone();
                next.control_points.push(t);
                self.push_edit(next);
                Ok(ModeResponse::PathChanged)
            }
            (MODIFY, ProbeAction::Delete | ProbeAction::Insert | ProbeAction::Primary) => {
                if !self.ops.modify {
                    return Err(self.not_allowed(a));
                }
                let t = need_tip()?;
                let sel = self.select(&t).ok_or_else(|| rejected("nothing to select"))?;
                let mut next = self.edit.clone();
                match (a, sel) {
                    (ProbeAction::Delete, Selection::Point(i)) => {
                        next.control_points.remove(i);
                    }
                    (ProbeAction::Delete, Selection::Gap(_)) => {
                        // eq. 4.4 over the control points only.
                        let i = next
                            .control_points
                            .iter()
                            .enumerate()
                            .min_by(|x, y| (x.1 - t).norm().total_cmp(&(y.1 - t).norm()))
                            .map(|(i, _)| i)
                            .ok_or_else(|| rejected("no control point to delete"))?;
                        next.control_points.remove(i);
                    }
                    (ProbeAction::Insert, sel) => {
                        let robot = Self::robot(ctx)?;
                        self.validate_point(robot, &t, "inserted point")?;
                        let gap = match sel {
                            Selection::Gap(g) => g,
                            Selection::Point(i) => {
                                // Insert next to the nearest point, on the side nearer the tip.
                                let all = self.all_points();
                                let j = i + usize::from(self.edit.start.is_some());
                                let before = j.checked_sub(1).map(|b| segment_distance(&t, &all[b], &all[j]));
                                let after = all.get(j + 1).map(|n| segment_distance(&t, &all[j], n));
                                match (before, after) {
                                    (Some(b), Some(a2)) if b <= a2 => i,
                                    (Some(_), None) => i,
                                    _ => i + 1,
                                }
                            }
                        };
                        next.control_points.insert(gap.min(next.control_points.len()), t);
                    }
                    (_, Selection::Point(i)) => {
                        let robot = Self::robot(ctx)?;
                        self.validate_point(robot, &t, "moved point")?;
                        next.control_points[i] = t;
                    }
                    (_, Selection::Gap(_)) => return Err(rejected("no control point highlighted to move")),
                }
                self.push_edit(next);
                Ok(ModeResponse::PathChanged)
            }
            _ => Err(self.not_allowed(a)),
        }?;
        if tip.is_some() {
            self.tip = tip;
        }
        Ok(resp)
    }

    /// The control points; the setup is start, goal, the demonstrated
    /// samples (a stroke in progress included) and the CFV.
    fn edit_state(&self) -> rpar_sdk::mode::EditState {
        let n = self.edit.control_points.len();
        let xyz = |p: &Point3<f64>| [p.x, p.y, p.z];
        let anchors = [self.edit.start, self.edit.goal].into_iter().flat_map(|p| p.map_or([f64::NAN; 3], |p| xyz(&p)));
        let counts = [self.recorded.len(), self.stroke.as_ref().map_or(0, |s| s.len() + 1), self.cfv.as_ref().map_or(0, |c| c.len())].map(|c| c as f64);
        let setup = rpar_sdk::mode::EditState::fingerprint(anchors.chain(counts).chain([self.r0]));
        rpar_sdk::mode::EditState { control_points: self.edit.control_points.clone(), orientations: vec![None; n], setup }
    }

    fn path_request(&self) -> Option<PathRequest> {
        let (start, goal) = (self.edit.start?, self.edit.goal?);
        let mut points = vec![start];
        points.extend(self.edit.control_points.iter().copied());
        points.push(goal);
        Some(PathRequest { points, orientations: None, fit: FitOptions::default() })
    }

    fn check_path(&self, path: &dyn GeometricPath, ctx: &ModeContext<'_>) -> Vec<PathIssue> {
        let s: Vec<f64> = (0..=200).map(|k| k as f64 / 200.0).collect();
        match ctx.robot {
            Some(robot) => self.sample(path, &s, robot).map(|p| p.issues).unwrap_or_default(),
            None => Vec::new(),
        }
    }

    fn sample_path(&self, path: &dyn GeometricPath, s: &[f64], ctx: &ModeContext<'_>) -> Result<SampledPath, ModeError> {
        self.sample(path, s, Self::robot(ctx)?)
    }

    fn check_motion(&self, motion: &Motion, ctx: &ModeContext<'_>) -> Result<MotionCheck, ModeError> {
        self.check_executed(motion, Self::robot(ctx)?)
    }

    fn load_task_section(&mut self, ron_text: &str, ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
        let sec: PickPlaceSection = ron::from_str(ron_text).map_err(|e| SectionError {
            position: Some((e.span.start.line, e.span.start.col)),
            field: None,
            message: e.code.to_string(),
        })?;
        let robot = ctx.robot.ok_or_else(|| SectionError { position: None, field: None, message: "no active robot model".into() })?;
        let m = self.build_from_section(&sec, robot)?;
        *self = m;
        Ok(ModeResponse::StepChanged { to: STEPS[self.step].0.to_owned() })
    }

    fn overlay(&self) -> Overlay {
        self.overlay_items()
    }

    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter { name: "cfv_radius".into(), label: "CFV sphere radius r0 (mm)".into(), value: ParamValue::Float(self.r0 * 1e3) },
            Parameter { name: "cylinder_radius".into(), label: "Bounding cylinder r (mm)".into(), value: ParamValue::Float(self.cylinder.radius * 1e3) },
            Parameter { name: "cylinder_height".into(), label: "Bounding cylinder h (mm)".into(), value: ParamValue::Float(self.cylinder.height * 1e3) },
            Parameter { name: "allow_modification".into(), label: "Allow modification".into(), value: ParamValue::Bool(self.ops.modify) },
        ]
    }

    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ModeError> {
        let bad = |reason: &str| ModeError::Parameter { name: name.to_owned(), reason: reason.to_owned() };
        match (name, value) {
            ("cfv_radius", ParamValue::Float(v)) if v > 0.0 && v.is_finite() => {
                if let Some(c) = &self.cfv {
                    self.cfv = Some(Arc::new(Cfv::new(c.centres().to_vec(), v * 1e-3).map_err(|e| bad(&e.to_string()))?));
                }
                self.r0 = v * 1e-3;
            }
            ("cylinder_radius", ParamValue::Float(v)) if v > 0.0 && v.is_finite() => {
                let c = &self.cylinder;
                self.cylinder = BoundingCylinder::new(v * 1e-3, c.height, c.origin_offset, c.rings, c.around);
            }
            ("cylinder_height", ParamValue::Float(v)) if v > 0.0 && v.is_finite() => {
                let c = &self.cylinder;
                self.cylinder = BoundingCylinder::new(c.radius, v * 1e-3, c.origin_offset, c.rings, c.around);
            }
            ("allow_modification", ParamValue::Bool(b)) => self.ops.modify = b,
            ("cfv_radius" | "cylinder_radius" | "cylinder_height", _) => return Err(bad("must be a positive length in mm")),
            ("allow_modification", _) => return Err(bad("must be a flag")),
            _ => return Err(bad("no such parameter")),
        }
        Ok(())
    }
}
