//! The `mode/path-following` workflow (Fig. 5.2) as an SDK [`InteractionMode`]:
//! trace → curve model → CFV → creation mode → frame → orientations →
//! modification mode, driven by probe events (headless or from the editor).
//!
//! Every control-point edit (creation and modification mode) is undoable.
//! After each orientation edit the ruled surface and its swept check are
//! regenerated ([`PathFollowMode::rebuild`]).

use std::sync::Arc;

use nalgebra::{Point3, Rotation3, UnitQuaternion, Vector3};
use rpar_sdk::mode::{IssueReason, ModeContext, ModePath, ModeResponse, ParamValue, Parameter, PathIssue, PathRequest, SampledPath, SectionError, StepInfo};
use rpar_sdk::overlay::{OverlayItem, Shape, Style};
use rpar_sdk::{FitOptions, Frame, GeometricPath, InteractionMode, Interpolator, ModeError, Overlay, Pose, ProbeAction, ProbeEvent, Rgba, RobotModel};
use serde::{Deserialize, Serialize};

use rpar_mode_kit::Cfv;
use crate::check::{Obstacle, SweepIssue, SweepModel, SweepReason, check_ruling, check_surface};
use crate::control_point::{ControlPoint, renumber};
use crate::error::PathFollowError;
use crate::frames::{first_frame, transport};
use crate::orientation::{ArmPlaneExt, OrientationProfile, WristModel, orientation_at};
use crate::ruled_surface::{Directrix, RuledSurface};
use crate::synth::GroundTruth;

/// The workflow steps (Fig. 5.2), in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Step {
    /// Trace the visible curve with the probe.
    Trace,
    /// Sweep the CFV along the curve.
    Cfv,
    /// Creation mode: pick control points on the curve.
    Create,
    /// Define the frame at the first control point.
    Frame,
    /// Set the EE orientation at each control point in turn.
    Orient,
    /// Modification mode: delete / insert control points, redefine orientations.
    Modify,
}

impl Step {
    const ALL: [Step; 6] = [Step::Trace, Step::Cfv, Step::Create, Step::Frame, Step::Orient, Step::Modify];

    /// Stable id.
    pub fn id(self) -> &'static str {
        match self {
            Step::Trace => "trace-curve",
            Step::Cfv => "sweep-cfv",
            Step::Create => "create-control-points",
            Step::Frame => "define-frame",
            Step::Orient => "orient-end-effector",
            Step::Modify => "modify",
        }
    }

    fn info(self) -> StepInfo {
        let (title, hint) = match self {
            Step::Trace => ("Trace the curve", "hold Primary and trace the visible curve with the probe tip; NextStep fits the curve model"),
            Step::Cfv => ("Sweep the free volume", "hold Primary and sweep the probe through the space the tool may use"),
            Step::Create => ("Pick control points", "Primary adds the highlighted curve point; Delete removes the nearest control point"),
            Step::Frame => ("Frame at the first control point", "hold the probe tip above the surface along its normal and press Primary"),
            Step::Orient => ("End-effector orientation", "place the probe at the highlighted control point with the tool's orientation; Primary sets it"),
            Step::Modify => ("Modify", "Secondary redefines the nearest orientation, Delete / Insert edit control points, Undo / Redo"),
        };
        StepInfo { id: self.id().into(), title: title.into(), hint: hint.into() }
    }
}

/// Tunable settings of the mode (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// CFV sphere radius (m).
    pub cfv_radius: f64,
    /// Minimum distance between recorded CFV spheres (m).
    pub cfv_spacing: f64,
    /// Number of re-parameterised segments N_s (eq. 5.4).
    pub n_s: usize,
    /// Default inclination range α of new control points (rad).
    pub alpha: f64,
    /// Ruling length ν (m); `None`: from the robot (tool tip to wrist centre).
    pub nu: Option<f64>,
    /// The swept EE model.
    pub sweep: SweepModel,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// IK seed for reachability checks (rad); empty: zeros.
    pub ik_seed: Vec<f64>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            cfv_radius: 0.06,
            cfv_spacing: 0.01,
            n_s: 200,
            alpha: 30f64.to_radians(),
            nu: None,
            sweep: SweepModel::default(),
            obstacles: Vec::new(),
            ik_seed: Vec::new(),
        }
    }
}

/// The editable plan: control points and their EE rotations.
#[derive(Clone, Debug, PartialEq, Default)]
struct Plan {
    cps: Vec<ControlPoint>,
    rotations: Vec<Option<UnitQuaternion<f64>>>,
}

/// Summary of the fitted curve model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveStats {
    /// Samples kept.
    pub samples: usize,
    /// Interior knots chosen.
    pub interior_knots: usize,
    /// Estimated tracking noise σ (m).
    pub noise_sigma: f64,
    /// Arc length (m).
    pub length: f64,
}

/// The path-following mode.
#[derive(Clone)]
pub struct PathFollowMode {
    settings: Settings,
    /// Read off the session's robot ([`Self::bind_robot`]).
    wrist: WristModel,
    step: Step,
    trace: Vec<Point3<f64>>,
    recording: bool,
    directrix: Option<Directrix>,
    curve_stats: Option<CurveStats>,
    cfv: Cfv,
    sweeping: bool,
    plan: Plan,
    undo: Vec<Plan>,
    redo: Vec<Plan>,
    frames: Option<Vec<Rotation3<f64>>>,
    next_orient: usize,
    profile: Option<OrientationProfile>,
    surface: Option<RuledSurface>,
    issues: Vec<SweepIssue>,
    tip: Option<Point3<f64>>,
    nu_robot: Option<f64>,
    ground_truth: Option<GroundTruth>,
}

fn tip_of(e: &ProbeEvent) -> Option<(Point3<f64>, UnitQuaternion<f64>)> {
    let t = e.tip.as_ref()?;
    if !t.is_finite() || t.parent != Frame::Base {
        return None;
    }
    Some((Point3::from(t.translation()), t.rotation()))
}

impl PathFollowMode {
    /// A mode with no robot bound yet: the session's robot is read from
    /// each event's [`ModeContext`] ([`Self::bind_robot`]).
    pub fn new(settings: Settings) -> Result<Self, PathFollowError> {
        Ok(Self {
            cfv: Cfv::empty(settings.cfv_radius)?,
            settings,
            wrist: WristModel::Full,
            step: Step::Trace,
            trace: Vec::new(),
            recording: false,
            directrix: None,
            curve_stats: None,
            sweeping: false,
            plan: Plan::default(),
            undo: Vec::new(),
            redo: Vec::new(),
            frames: None,
            next_orient: 0,
            profile: None,
            surface: None,
            issues: Vec::new(),
            tip: None,
            nu_robot: None,
            ground_truth: None,
        })
    }

    /// Takes the wrist model (§5.3.1: [`RobotModel::tool_reach`]) and the
    /// tool length ν ([`RobotModel::tool_length`]) from the session's robot.
    /// Called on every event, so a robot swapped in the session is followed.
    pub fn bind_robot(&mut self, robot: Option<&dyn RobotModel>) {
        self.wrist = WristModel::of(robot);
        self.nu_robot = robot.and_then(|r| r.tool_length());
    }

    /// Settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The current step.
    pub fn step(&self) -> Step {
        self.step
    }

    /// The wrist model in use.
    pub fn wrist(&self) -> &WristModel {
        &self.wrist
    }

    /// The recorded trace (m).
    pub fn trace(&self) -> &[Point3<f64>] {
        &self.trace
    }

    /// The curve model's arc-length samples, once fitted.
    pub fn directrix(&self) -> Option<&Directrix> {
        self.directrix.as_ref()
    }

    /// Curve model summary.
    pub fn curve_stats(&self) -> Option<CurveStats> {
        self.curve_stats
    }

    /// The CFV.
    pub fn cfv(&self) -> &Cfv {
        &self.cfv
    }

    /// The control points (eq. 5.5).
    pub fn control_points(&self) -> &[ControlPoint] {
        &self.plan.cps
    }

    /// The EE rotation at each control point, once set.
    pub fn control_rotations(&self) -> &[Option<UnitQuaternion<f64>>] {
        &self.plan.rotations
    }

    /// The ruled surface, once every orientation is set.
    pub fn surface(&self) -> Option<&RuledSurface> {
        self.surface.as_ref()
    }

    /// The orientation profile, once every orientation is set.
    pub fn profile(&self) -> Option<&OrientationProfile> {
        self.profile.as_ref()
    }

    /// Offending ranges of the last swept check.
    pub fn issues(&self) -> &[SweepIssue] {
        &self.issues
    }

    /// The ruling length ν in use (m).
    pub fn nu(&self) -> f64 {
        self.settings.nu.or(self.nu_robot).unwrap_or(0.15)
    }

    /// The ground truth of the traced curve (from a task section), if known.
    pub fn ground_truth(&self) -> Option<&GroundTruth> {
        self.ground_truth.as_ref()
    }

    /// Sets the ground truth the tracking accuracy is reported against.
    pub fn set_ground_truth(&mut self, gt: Option<GroundTruth>) {
        self.ground_truth = gt;
    }

    /// [`InteractionMode::handle`] with the mode's own error type.
    pub fn handle_event(&mut self, event: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<ModeResponse, PathFollowError> {
        self.bind_robot(ctx.robot);
        self.handle_inner(event, ctx)
    }

    fn snapshot(&mut self) {
        self.undo.push(self.plan.clone());
        self.redo.clear();
    }

    /// Fits the curve model to the trace with the session's interpolator
    /// (§5.3.2, [`Interpolator::fit_smoothing`]) and samples it (eq. 5.4).
    pub fn fit_curve(&mut self, interp: &dyn Interpolator) -> Result<(), PathFollowError> {
        let model = interp.fit_smoothing(&self.trace)?;
        let stats = CurveStats {
            samples: model.samples_used,
            interior_knots: model.interior_knots,
            noise_sigma: model.noise_sigma,
            length: model.path.arc_length(),
        };
        let d = Directrix::new(Arc::from(model.path), self.settings.n_s)?;
        // CP_1 and CP_Nk are the start and the end of the curve (§5.3.4.1).
        let alpha = self.settings.alpha;
        let (first, last) = (d.samples()[0].p, d.samples()[d.n_s()].p);
        self.plan = Plan { cps: vec![ControlPoint::new(1, 0.0, first, alpha), ControlPoint::new(2, 1.0, last, alpha)], rotations: vec![None, None] };
        self.undo.clear();
        self.redo.clear();
        self.frames = None;
        self.profile = None;
        self.surface = None;
        self.issues.clear();
        self.directrix = Some(d);
        self.curve_stats = Some(stats);
        Ok(())
    }

    /// Adds a control point at directrix sample `j` (creation mode,
    /// or insertion in modification mode); returns its index in the list.
    pub fn insert_control_point(&mut self, j: usize) -> Result<usize, PathFollowError> {
        let d = self.directrix.as_ref().ok_or(PathFollowError::NoCurve)?;
        let smp = *d.samples().get(j).ok_or_else(|| PathFollowError::InvalidInput(format!("no curve sample {j}")))?;
        if self.plan.cps.iter().any(|c| d.index_of(c.a) == j) {
            return Err(PathFollowError::InvalidInput(format!("a control point already sits at curve point {j}")));
        }
        let i = self.plan.cps.partition_point(|c| c.a < smp.a);
        self.snapshot();
        let mut cp = ControlPoint::new(0, smp.a, smp.p, self.settings.alpha);
        if let Some(frames) = &self.frames {
            cp.r = Some(frames[j]);
        }
        self.plan.cps.insert(i, cp);
        self.plan.rotations.insert(i, None);
        renumber(&mut self.plan.cps);
        Ok(i)
    }

    /// Deletes control point `i` (0-based); the curve's start and end stay.
    pub fn delete_control_point(&mut self, i: usize) -> Result<(), PathFollowError> {
        let n = self.plan.cps.len();
        if i >= n {
            return Err(PathFollowError::NoSuchControlPoint(i + 1));
        }
        if i == 0 || i == n - 1 {
            return Err(PathFollowError::InvalidInput("the start and end of the curve are always control points".into()));
        }
        self.snapshot();
        self.plan.cps.remove(i);
        self.plan.rotations.remove(i);
        renumber(&mut self.plan.cps);
        Ok(())
    }

    /// Defines the frame at the first control point from the probe tip and
    /// transports it to all curve samples and control points (Fig. 5.10).
    pub fn define_frame(&mut self, tip: &Point3<f64>) -> Result<(), PathFollowError> {
        let d = self.directrix.as_ref().ok_or(PathFollowError::NoCurve)?;
        let cp0 = self.plan.cps.first().ok_or(PathFollowError::TooFewControlPoints { needed: 1, got: 0 })?;
        let j0 = d.index_of(cp0.a);
        let s = d.samples()[j0];
        let r0 = first_frame(&s.p, &s.t, tip)?;
        let frames = transport(d, j0, &(r0 * Vector3::x()))?;
        let idx: Vec<usize> = self.plan.cps.iter().map(|c| d.index_of(c.a)).collect();
        self.snapshot();
        for (cp, j) in self.plan.cps.iter_mut().zip(idx) {
            cp.r = Some(frames[j]);
        }
        self.frames = Some(frames);
        Ok(())
    }

    /// The pose of control point `i` with rotation `q`.
    fn reachable(&self, i: usize, q: &UnitQuaternion<f64>, robot: Option<&dyn RobotModel>) -> Result<(), PathFollowError> {
        let cp = &self.plan.cps[i];
        if let Some(robot) = robot {
            let seed = if self.settings.ik_seed.len() == robot.dof() { self.settings.ik_seed.clone() } else { vec![0.0; robot.dof()] };
            let pose = Pose::from_parts(Frame::Base, Frame::EndEffector, cp.p.coords, *q);
            robot.ik(&pose, &seed).map_err(|source| PathFollowError::Unreachable { k: cp.k, source })?;
        }
        let w = -(q * Vector3::z());
        let cfv = (!self.cfv.is_empty()).then_some(&self.cfv);
        if let Some(reason) = check_ruling(&cp.p, &w, self.nu(), &self.settings.sweep, cfv, &self.settings.obstacles) {
            let why = match reason {
                SweepReason::OutsideVolume => "the end-effector leaves the CFV".to_owned(),
                SweepReason::Obstacle(i) => format!("the end-effector hits obstacle {i}"),
            };
            return Err(PathFollowError::Collides { k: cp.k, reason: why });
        }
        Ok(())
    }

    /// Sets (or redefines) the EE orientation of control point `i` from a
    /// probe rotation: 5-DOF mapping, inclination range, reachability and the
    /// swept check at the point; then regenerates the ruled surface if all
    /// orientations are set. An error leaves the plan unchanged.
    pub fn set_orientation(&mut self, i: usize, probe: &UnitQuaternion<f64>, ctx: &ModeContext<'_>) -> Result<(), PathFollowError> {
        self.bind_robot(ctx.robot);
        let cp = self.plan.cps.get(i).ok_or(PathFollowError::NoSuchControlPoint(i + 1))?;
        let ee = orientation_at(cp, probe, &self.wrist, ctx.robot)?;
        self.reachable(i, &ee.rotation, ctx.robot)?;
        let before = self.plan.clone();
        self.snapshot();
        let cp = &mut self.plan.cps[i];
        cp.o = Some(ee.o);
        cp.beta = Some(ee.beta);
        self.plan.rotations[i] = Some(ee.rotation);
        if let Err(e) = self.rebuild(ctx) {
            // An error leaves the plan unchanged.
            self.plan = before;
            self.undo.pop();
            self.rebuild(ctx).ok();
            return Err(e);
        }
        Ok(())
    }

    /// Refits the orientation profile with the session's interpolator and
    /// regenerates the ruled surface (eq. 5.6–5.7) and its swept check;
    /// clears them if some orientation is still unset.
    pub fn rebuild(&mut self, ctx: &ModeContext<'_>) -> Result<(), PathFollowError> {
        if self.directrix.is_none() {
            return Err(PathFollowError::NoCurve);
        }
        let rotations: Option<Vec<UnitQuaternion<f64>>> = self.plan.rotations.iter().copied().collect();
        let Some(rotations) = rotations else {
            self.profile = None;
            self.surface = None;
            self.issues.clear();
            return Ok(());
        };
        let interp = ctx.interpolator.ok_or(PathFollowError::NoInterpolator)?;
        let profile = OrientationProfile::fit(&self.wrist, &self.plan.cps, &rotations, interp)?;
        self.profile = Some(self.centred_roll(profile, ctx.robot));
        self.rebuild_surface()
    }

    /// Regenerates the ruled surface and its swept check from the present
    /// profile (after a change of ν, the tool radius or the CFV).
    fn rebuild_surface(&mut self) -> Result<(), PathFollowError> {
        let (Some(d), Some(profile)) = (self.directrix.as_ref(), self.profile.as_ref()) else {
            return Ok(());
        };
        let surface = RuledSurface::build(d, profile, self.nu())?;
        let cfv = (!self.cfv.is_empty()).then_some(&self.cfv);
        self.issues = check_surface(&surface, &self.settings.sweep, cfv, &self.settings.obstacles, &self.plan.cps);
        self.surface = Some(surface);
        Ok(())
    }

    /// The roll about the axis-symmetric tool is free (§5.3.1): of the two
    /// EE y-axis signs ±n̂ of a β profile keep the one whose IK at the first
    /// control point stays farthest inside the joint ranges (the probe's roll
    /// can put the roll joint at ±π, on its range limit).
    fn centred_roll(&self, profile: OrientationProfile, robot: Option<&dyn RobotModel>) -> OrientationProfile {
        let (OrientationProfile::Beta { beta, plane, sigma }, Some(robot), Some(cp)) = (&profile, robot, self.plan.cps.first()) else {
            return profile;
        };
        let seed = if self.settings.ik_seed.len() == robot.dof() { self.settings.ik_seed.clone() } else { vec![0.0; robot.dof()] };
        let limits = robot.limits().joints();
        let margin = |sg: f64| -> Option<f64> {
            let r = plane.rotation_at(&cp.p, beta.value(cp.a), sg).ok()?;
            let q = robot.ik(&Pose::from_parts(Frame::Base, Frame::EndEffector, cp.p.coords, r), &seed).ok()?.into_iter().next()?;
            Some(q.iter().zip(limits).map(|(v, l)| (v - l.position_min).min(l.position_max - v)).fold(f64::INFINITY, f64::min))
        };
        match (margin(*sigma), margin(-*sigma)) {
            (Some(keep), Some(flip)) if flip > keep + 1e-6 => OrientationProfile::Beta { beta: beta.clone(), plane: *plane, sigma: -*sigma },
            (None, Some(_)) => OrientationProfile::Beta { beta: beta.clone(), plane: *plane, sigma: -*sigma },
            _ => profile,
        }
    }

    /// Undo the last control-point edit.
    pub fn undo(&mut self, ctx: &ModeContext<'_>) -> Result<bool, PathFollowError> {
        let Some(prev) = self.undo.pop() else { return Ok(false) };
        self.redo.push(std::mem::replace(&mut self.plan, prev));
        self.after_restore(ctx)?;
        Ok(true)
    }

    /// Redo the last undone edit.
    pub fn redo(&mut self, ctx: &ModeContext<'_>) -> Result<bool, PathFollowError> {
        let Some(next) = self.redo.pop() else { return Ok(false) };
        self.undo.push(std::mem::replace(&mut self.plan, next));
        self.after_restore(ctx)?;
        Ok(true)
    }

    fn after_restore(&mut self, ctx: &ModeContext<'_>) -> Result<(), PathFollowError> {
        if self.plan.cps.iter().all(|c| c.r.is_none()) {
            self.frames = None;
        }
        if self.step == Step::Orient {
            self.next_orient = self.plan.rotations.iter().position(Option::is_none).unwrap_or(self.plan.rotations.len());
        }
        self.rebuild(ctx)
    }

    /// Adds a CFV sphere at `x` if it is at least the spacing from the last
    /// one; a point the CFV cannot hold (not finite, absurdly far) is an error.
    pub fn add_cfv_sample(&mut self, x: Point3<f64>) -> Result<(), PathFollowError> {
        let far = self.cfv.centres().last().is_none_or(|l| (l - x).norm() >= self.settings.cfv_spacing);
        if far {
            self.cfv.push(x)?;
        }
        Ok(())
    }

    fn nearest_cp(&self, x: &Point3<f64>) -> Option<usize> {
        self.plan.cps.iter().enumerate().min_by(|a, b| (a.1.p - x).norm_squared().total_cmp(&(b.1.p - x).norm_squared())).map(|(i, _)| i)
    }

    fn go(&mut self, to: Step) -> ModeResponse {
        self.step = to;
        if to == Step::Orient {
            self.next_orient = self.plan.rotations.iter().position(Option::is_none).unwrap_or(0);
        }
        ModeResponse::StepChanged { to: to.id().into() }
    }

    fn next_step(&mut self, ctx: &ModeContext<'_>) -> Result<ModeResponse, PathFollowError> {
        match self.step {
            Step::Trace => {
                self.recording = false;
                self.fit_curve(ctx.interpolator.ok_or(PathFollowError::NoInterpolator)?)?;
                Ok(self.go(Step::Cfv))
            }
            Step::Cfv => {
                self.sweeping = false;
                Ok(self.go(Step::Create))
            }
            Step::Create => Ok(self.go(Step::Frame)),
            Step::Frame => {
                if self.frames.is_none() {
                    return Err(PathFollowError::NoFrame { k: 1 });
                }
                Ok(self.go(Step::Orient))
            }
            Step::Orient => {
                if let Some(i) = self.plan.rotations.iter().position(Option::is_none) {
                    return Err(PathFollowError::NoOrientation { k: i + 1 });
                }
                Ok(self.go(Step::Modify))
            }
            Step::Modify => Ok(ModeResponse::Unchanged),
        }
    }

    fn handle_inner(&mut self, e: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<ModeResponse, PathFollowError> {
        let tip = tip_of(e);
        let mut moved = false;
        if let Some((p, _)) = tip {
            self.tip = Some(p);
            moved = true;
            if self.recording {
                self.trace.push(p);
            }
            if self.sweeping {
                self.add_cfv_sample(p)?;
            }
        }
        let not_allowed = |a: ProbeAction, s: Step| Err(PathFollowError::InvalidInput(format!("action {a} is not allowed in step {}", s.id())));
        let Some(action) = e.action else {
            return Ok(if moved && matches!(self.step, Step::Create | Step::Orient | Step::Modify) {
                ModeResponse::OverlayChanged
            } else {
                ModeResponse::Unchanged
            });
        };
        let need_tip = || tip.ok_or_else(|| PathFollowError::InvalidInput("the probe is not tracked".into()));
        match (self.step, action) {
            (_, ProbeAction::NextStep) | (_, ProbeAction::Confirm) => self.next_step(ctx),
            (_, ProbeAction::PreviousStep) => {
                let i = Step::ALL.iter().position(|s| *s == self.step).unwrap_or(0);
                Ok(if i == 0 { ModeResponse::Unchanged } else { self.go(Step::ALL[i - 1]) })
            }
            (_, ProbeAction::Cancel) => {
                self.recording = false;
                self.sweeping = false;
                Ok(ModeResponse::OverlayChanged)
            }
            (Step::Trace, ProbeAction::Primary) => {
                let (p, _) = need_tip()?;
                if !self.recording {
                    self.trace.clear();
                    self.trace.push(p);
                    self.recording = true;
                }
                Ok(ModeResponse::OverlayChanged)
            }
            (Step::Trace, ProbeAction::Release) => {
                self.recording = false;
                Ok(ModeResponse::OverlayChanged)
            }
            (Step::Cfv, ProbeAction::Primary) => {
                let (p, _) = need_tip()?;
                self.sweeping = true;
                self.add_cfv_sample(p)?;
                Ok(ModeResponse::OverlayChanged)
            }
            (Step::Cfv, ProbeAction::Release) => {
                self.sweeping = false;
                Ok(ModeResponse::OverlayChanged)
            }
            (Step::Create, ProbeAction::Primary) | (Step::Modify, ProbeAction::Insert) => {
                let (p, q) = need_tip()?;
                let j = self.directrix.as_ref().ok_or(PathFollowError::NoCurve)?.nearest(&p);
                let i = self.insert_control_point(j)?;
                if self.step == Step::Modify {
                    // A new point in modification mode takes the probe's orientation.
                    if let Err(err) = self.set_orientation(i, &q, ctx) {
                        self.undo(ctx)?;
                        self.redo.clear();
                        return Err(err);
                    }
                    // One undo step for insert + orient.
                    let merged = self.undo.len().saturating_sub(1);
                    self.undo.truncate(merged);
                }
                Ok(ModeResponse::PathChanged)
            }
            (Step::Create | Step::Modify, ProbeAction::Delete) => {
                let (p, _) = need_tip()?;
                let i = self.nearest_cp(&p).ok_or(PathFollowError::TooFewControlPoints { needed: 1, got: 0 })?;
                self.delete_control_point(i)?;
                self.rebuild(ctx)?;
                Ok(ModeResponse::PathChanged)
            }
            (Step::Create | Step::Modify | Step::Orient, ProbeAction::Undo) => {
                Ok(if self.undo(ctx)? { ModeResponse::PathChanged } else { ModeResponse::Unchanged })
            }
            (Step::Create | Step::Modify | Step::Orient, ProbeAction::Redo) => {
                Ok(if self.redo(ctx)? { ModeResponse::PathChanged } else { ModeResponse::Unchanged })
            }
            (Step::Frame, ProbeAction::Primary) => {
                let (p, _) = need_tip()?;
                self.define_frame(&p)?;
                Ok(self.go(Step::Orient))
            }
            (Step::Orient, ProbeAction::Primary) => {
                let (_, q) = need_tip()?;
                let i = self.next_orient;
                if i >= self.plan.cps.len() {
                    return Ok(self.go(Step::Modify));
                }
                self.set_orientation(i, &q, ctx)?;
                self.next_orient = self.plan.rotations.iter().position(Option::is_none).unwrap_or(self.plan.cps.len());
                if self.next_orient >= self.plan.cps.len() {
                    return Ok(self.go(Step::Modify));
                }
                Ok(ModeResponse::PathChanged)
            }
            (Step::Modify, ProbeAction::Secondary) => {
                let (p, q) = need_tip()?;
                let i = self.nearest_cp(&p).ok_or(PathFollowError::TooFewControlPoints { needed: 1, got: 0 })?;
                self.set_orientation(i, &q, ctx)?;
                Ok(ModeResponse::PathChanged)
            }
            (s, a) => not_allowed(a, s),
        }
    }
}

impl InteractionMode for PathFollowMode {
    fn snapshot(&self) -> Option<Box<dyn InteractionMode>> {
        Some(Box::new(self.clone()))
    }

    fn motion_is_input(&self) -> bool {
        self.recording || self.sweeping
    }

    fn steps(&self) -> Vec<StepInfo> {
        Step::ALL.iter().map(|s| s.info()).collect()
    }

    fn current_step(&self) -> usize {
        Step::ALL.iter().position(|s| *s == self.step).unwrap_or(0)
    }

    fn handle(&mut self, event: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
        match self.handle_event(event, ctx) {
            Ok(r) => Ok(r),
            Err(PathFollowError::InvalidInput(m)) if m.starts_with("action ") => Err(ModeError::NotAllowed {
                action: event.action.map(|a| a.to_string()).unwrap_or_default(),
                step: self.step.id().into(),
            }),
            Err(e) => Err(e.into()),
        }
    }

    /// Every control point (the curve's start and end included: the mode
    /// places them when creation begins) with its EE rotation, set or not.
    /// The setup is the trace, the fitted curve, the CFV and whether a
    /// demonstration is being recorded.
    fn edit_state(&self) -> rpar_sdk::mode::EditState {
        let flags = [self.recording, self.sweeping, self.directrix.is_some()].map(|b| f64::from(u8::from(b)));
        let counts = [self.trace.len(), self.cfv.len(), self.curve_stats.map_or(0, |c| c.samples)].map(|c| c as f64);
        let setup = rpar_sdk::mode::EditState::fingerprint(flags.into_iter().chain(counts));
        rpar_sdk::mode::EditState { control_points: self.plan.cps.iter().map(|c| c.p).collect(), orientations: self.plan.rotations.clone(), setup }
    }

    /// The control points (start, interior, end) and their EE rotations,
    /// once every orientation is set. The path itself is the curve model
    /// ([`own_path`](InteractionMode::own_path)), not a fit through these.
    fn path_request(&self) -> Option<PathRequest> {
        self.surface.as_ref()?;
        let rotations: Option<Vec<UnitQuaternion<f64>>> = self.plan.rotations.iter().copied().collect();
        Some(PathRequest { points: self.plan.cps.iter().map(|c| c.p).collect(), orientations: rotations, fit: FitOptions::default() })
    }

    fn own_path(&self, _ctx: &ModeContext<'_>) -> Option<ModePath> {
        crate::planning::own_path(self)
    }

    fn sample_path(&self, path: &dyn GeometricPath, s: &[f64], ctx: &ModeContext<'_>) -> Result<SampledPath, ModeError> {
        let robot = ctx.robot.ok_or_else(|| ModeError::Rejected("no active robot model".into()))?;
        crate::planning::sample(self, path, s, robot)
    }

    fn check_motion(&self, motion: &rpar_sdk::mode::Motion, ctx: &ModeContext<'_>) -> Result<rpar_sdk::mode::MotionCheck, ModeError> {
        let robot = ctx.robot.ok_or_else(|| ModeError::Rejected("no active robot model".into()))?;
        crate::planning::check_executed(self, motion, robot)
    }

    fn load_task_section(&mut self, ron_text: &str, ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
        crate::section::load_section(self, ron_text, ctx)
    }

    fn report_metrics(&self, _ctx: &ModeContext<'_>) -> std::collections::BTreeMap<String, f64> {
        crate::planning::metrics(self)
    }

    fn check_path(&self, _path: &dyn GeometricPath, _ctx: &ModeContext<'_>) -> Vec<PathIssue> {
        self.issues
            .iter()
            .map(|i| PathIssue {
                s_start: i.a_start,
                s_end: i.a_end,
                reason: match i.reason {
                    SweepReason::OutsideVolume => IssueReason::OutsideVolume,
                    SweepReason::Obstacle(index) => IssueReason::Obstacle { index },
                },
            })
            .collect()
    }

    fn overlay(&self) -> Overlay {
        crate::overlay::overlay(self)
    }

    fn parameters(&self) -> Vec<Parameter> {
        let p = |name: &str, label: &str, value: ParamValue| Parameter { name: name.into(), label: label.into(), value };
        vec![
            p("cfv_radius", "CFV sphere radius (mm)", ParamValue::Float(self.settings.cfv_radius * 1e3)),
            p("alpha", "Inclination range α of new control points (deg)", ParamValue::Float(self.settings.alpha.to_degrees())),
            p("tool_radius", "Tool radius (mm)", ParamValue::Float(self.settings.sweep.tool_radius * 1e3)),
            p("nu", "Ruling length ν (mm)", ParamValue::Float(self.nu() * 1e3)),
            p("n_s", "Curve samples N_s", ParamValue::Int(self.settings.n_s as i64)),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ModeError> {
        let bad = |reason: &str| ModeError::Parameter { name: name.into(), reason: reason.into() };
        let positive = |v: &ParamValue| match v {
            ParamValue::Float(x) if x.is_finite() && *x > 0.0 => Ok(*x),
            ParamValue::Int(i) if *i > 0 => Ok(*i as f64),
            _ => Err(bad("expected a positive number")),
        };
        match name {
            "cfv_radius" => {
                let r = positive(&value)? * 1e-3;
                self.cfv = Cfv::new(self.cfv.centres().to_vec(), r).map_err(|e| bad(&e.to_string()))?;
                self.settings.cfv_radius = r;
            }
            "alpha" => self.settings.alpha = positive(&value)?.to_radians(),
            "tool_radius" => self.settings.sweep.tool_radius = positive(&value)? * 1e-3,
            "nu" => self.settings.nu = Some(positive(&value)? * 1e-3),
            "n_s" => {
                let n = positive(&value)?;
                if n.fract() != 0.0 || n < 2.0 {
                    return Err(bad("expected an integer ≥ 2"));
                }
                if self.directrix.is_some() {
                    return Err(bad("N_s is fixed once the curve model exists"));
                }
                self.settings.n_s = n as usize;
            }
            _ => return Err(bad("no such parameter")),
        }
        if self.directrix.is_some() {
            self.rebuild_surface().map_err(ModeError::from)?;
        }
        Ok(())
    }
}

/// Colours of the overlay.
pub(crate) fn style(color: Rgba, width: f32) -> Style {
    Style { color, width }
}

pub(crate) fn item(id: &str, shape: Shape, style: Style, highlight: bool, tooltip: Option<String>) -> OverlayItem {
    OverlayItem { id: id.into(), shape, style, highlight, tooltip }
}

impl PathFollowMode {
    pub(crate) fn last_tip(&self) -> Option<Point3<f64>> {
        self.tip
    }

    pub(crate) fn highlighted_cp(&self) -> Option<usize> {
        match self.step {
            Step::Orient => Some(self.next_orient).filter(|i| *i < self.plan.cps.len()),
            Step::Modify | Step::Create => self.tip.and_then(|t| self.nearest_cp(&t)),
            _ => None,
        }
    }
}
