//! The [`InteractionMode`] plugin kind: a task workflow driven by probe events.

use std::collections::BTreeMap;

use nalgebra::{Point3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::error::ModeError;
use crate::frame::Pose;
use crate::interp::{FitOptions, Interpolator};
use crate::joint::JointTable;
use crate::overlay::Overlay;
use crate::path::GeometricPath;
use crate::robot::RobotModel;

/// A semantic user action. The editor maps buttons and keys to these, so
/// modes never see device details.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ProbeAction {
    /// Main probe button pressed (record, place, select).
    Primary,
    /// Secondary button pressed.
    Secondary,
    /// Release of a held button (ends a demonstration stroke).
    Release,
    /// Confirm the current step.
    Confirm,
    /// Cancel the current operation.
    Cancel,
    /// Delete the selected item.
    Delete,
    /// Insert an item at the selected gap.
    Insert,
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Go to the next workflow step.
    NextStep,
    /// Go back to the previous workflow step.
    PreviousStep,
}

impl std::fmt::Display for ProbeAction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

/// One input sample: where the probe is and what the user did, at a time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeEvent {
    /// Session time (s).
    pub time: f64,
    /// The probe tip pose in B, if tracked.
    pub tip: Option<Pose>,
    /// The action, if any.
    pub action: Option<ProbeAction>,
}

/// A workflow step as the editor lists it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Stable id (e.g. `demonstrate-cfv`).
    pub id: String,
    /// Title shown in the workflow panel.
    pub title: String,
    /// One-line instruction for the user.
    pub hint: String,
}

/// What handling an event changed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModeResponse {
    /// Nothing the rest of the pipeline needs to know about.
    Unchanged,
    /// The overlay changed (e.g. a new highlight) but not the path.
    OverlayChanged,
    /// The path request changed: re-plan.
    PathChanged,
    /// The workflow moved to another step.
    StepChanged {
        /// Id of the new step.
        to: String,
    },
}

/// What a mode asks the interpolator and the planner for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathRequest {
    /// Positions to pass through, in order (start, control points, goal), in B.
    pub points: Vec<Point3<f64>>,
    /// End-effector orientations at those points, when the mode sets them.
    pub orientations: Option<Vec<UnitQuaternion<f64>>>,
    /// Fit options.
    pub fit: FitOptions,
}

/// Why part of a path failed a check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum IssueReason {
    /// The swept model leaves the collision-free volume.
    OutsideVolume,
    /// Two robot links collide.
    SelfCollision {
        /// First link (0 = base).
        link_a: usize,
        /// Second link.
        link_b: usize,
    },
    /// The robot hits obstacle `index`.
    Obstacle {
        /// Obstacle index in the task.
        index: usize,
    },
    /// No IK solution.
    Unreachable,
    /// A joint range is exceeded.
    JointLimit {
        /// Joint index.
        joint: usize,
    },
}

/// The one wording of a reason, for every host and mode.
impl std::fmt::Display for IssueReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IssueReason::OutsideVolume => f.write_str("the swept model leaves the collision-free volume"),
            IssueReason::SelfCollision { link_a, link_b } => write!(f, "self-collision of links {link_a}–{link_b}"),
            IssueReason::Obstacle { index } => write!(f, "collision with obstacle {index}"),
            IssueReason::Unreachable => f.write_str("unreachable (no IK solution on a continuous branch)"),
            IssueReason::JointLimit { joint } => write!(f, "joint {joint} range exceeded"),
        }
    }
}

/// A failed check over a parameter range of the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathIssue {
    /// First path parameter of the range.
    pub s_start: f64,
    /// Last path parameter of the range.
    pub s_end: f64,
    /// Why.
    pub reason: IssueReason,
}

impl PathIssue {
    /// Whether path parameter `s` lies on the failed range (ends included,
    /// with 1e-12 of slack for samples computed from the same grid).
    pub fn covers(&self, s: f64) -> bool {
        s >= self.s_start - 1e-12 && s <= self.s_end + 1e-12
    }
}

/// An executed motion (a simulation's control steps) for
/// [`InteractionMode::check_motion`]: joint configurations at increasing
/// times, each with the planned path parameter its reference was at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// Times (s), increasing.
    pub t: Vec<f64>,
    /// Planned path parameter at each time, in [0, 1].
    pub s: Vec<f64>,
    /// The executed configuration at each time (rows).
    pub q: JointTable,
}

/// A violation of an executed motion over a time range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionIssue {
    /// First time of the range (s).
    pub t_start: f64,
    /// Last time of the range (s).
    pub t_end: f64,
    /// Planned path parameter at `t_start`.
    pub s_start: f64,
    /// Planned path parameter at `t_end`.
    pub s_end: f64,
    /// Why.
    pub reason: IssueReason,
    /// The offending link (0 = base, dof = the last link, which carries the
    /// tool and the mode's tool model).
    pub link: usize,
    /// The largest depth over the range (m): how far the checked volume
    /// left the CFV, or how deep it went into the obstacle or the other link
    /// (0 when the shapes only touch or the depth is not computable).
    pub depth: f64,
    /// The time of the largest depth (s).
    pub t_deepest: f64,
}

/// What [`InteractionMode::check_motion`] found.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotionCheck {
    /// Every violation (empty: the motion executes collision-free).
    pub issues: Vec<MotionIssue>,
    /// Configurations checked: the control steps and the ones interpolated
    /// between them (0: the mode checks no motion).
    pub states: usize,
    /// The smallest margin by which the checked volume stayed inside the
    /// CFV over the motion (m; negative: it left it), when the mode has one.
    pub volume_margin: Option<f64>,
    /// The smallest distance of the robot (and tool model) to an obstacle
    /// over the motion (m; 0 when they touched), when there are obstacles.
    pub obstacle_clearance: Option<f64>,
}

/// The active providers a mode may use while handling an event.
#[derive(Clone, Copy, Default)]
pub struct ModeContext<'a> {
    /// The active robot model.
    pub robot: Option<&'a dyn RobotModel>,
    /// The active interpolator.
    pub interpolator: Option<&'a dyn Interpolator>,
}

/// A typed value of a mode parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ParamValue {
    /// A real number in SI units.
    Float(f64),
    /// An integer.
    Int(i64),
    /// A flag.
    Bool(bool),
    /// One of a fixed set of choices.
    Choice(String),
}

/// A parameter the editor shows in the mode's panel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Stable name.
    pub name: String,
    /// Label with unit, e.g. `CFV sphere radius (mm)`.
    pub label: String,
    /// Current value.
    pub value: ParamValue,
}

/// What the user has edited so far, as a host that logs or restricts
/// edits sees it (a user study: thesis §6.6). A host compares the state
/// before and after an event to tell a created point from a moved one, or a
/// defined orientation from a modified one, without knowing the mode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EditState {
    /// The control points the user placed, in path order (a mode's fixed
    /// start and goal are not among them).
    pub control_points: Vec<Point3<f64>>,
    /// The end-effector orientation set at each control point, if any
    /// (same length as `control_points`).
    pub orientations: Vec<Option<UnitQuaternion<f64>>>,
    /// A fingerprint of what the task prepares besides the control points
    /// (free space, a traced curve, start and goal, a demonstration in
    /// progress): when it changes, the user changed the task's setup. 0 when
    /// the mode reports none.
    pub setup: u64,
}

impl EditState {
    /// A [`setup`](Self::setup) fingerprint of values a mode hashes (their
    /// bits: equal inputs give equal fingerprints within a build).
    pub fn fingerprint(values: impl IntoIterator<Item = f64>) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in values {
            v.to_bits().hash(&mut h);
        }
        h.finish()
    }

    /// The state a [`PathRequest`] implies: every requested point counts as
    /// a control point, with the request's orientations.
    pub fn from_request(request: Option<&PathRequest>) -> Self {
        let Some(r) = request else { return Self::default() };
        let orientations = match &r.orientations {
            Some(o) if o.len() == r.points.len() => o.iter().copied().map(Some).collect(),
            _ => vec![None; r.points.len()],
        };
        Self { control_points: r.points.clone(), orientations, setup: 0 }
    }
}

/// Why a mode refused a task section (see [`InteractionMode::load_task_section`]).
///
/// Plain data so that a host can point at the place in the task file: the
/// position is relative to the section text (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("{}{}{message}", .position.map(|(l, c)| format!("{l}:{c}: ")).unwrap_or_default(), .field.as_ref().map(|f| format!("{f}: ")).unwrap_or_default())]
pub struct SectionError {
    /// (line, column) in the section text, 1-based, when the error has one.
    pub position: Option<(usize, usize)>,
    /// The offending field, e.g. `control_points_mm[2]`, when known.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// A fitted path sampled by a mode for planning: the end-effector pose and
/// (when every sample is reachable) the joint configuration at each sample,
/// plus every failed check (see [`InteractionMode::sample_path`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampledPath {
    /// Path parameters of the samples, increasing, as requested.
    pub s: Vec<f64>,
    /// `T_B_E` at each sample.
    pub poses: Vec<Pose>,
    /// Joint configuration at each sample on one continuous IK branch;
    /// `None` when some sample has no solution (see `issues`).
    pub q: Option<JointTable>,
    /// Every failed check, as parameter ranges with a reason (empty: all passed).
    pub issues: Vec<PathIssue>,
}

/// A task workflow (pick-and-place, path following, …).
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::mode::{ModeContext, ModeResponse, PathRequest, StepInfo};
/// use rpar_sdk::ModeError;
///
/// /// Records the tip position on every Primary press; one step.
/// #[derive(Default)]
/// struct Recorder { points: Vec<Point3<f64>> }
/// impl InteractionMode for Recorder {
///     fn steps(&self) -> Vec<StepInfo> {
///         vec![StepInfo { id: "record".into(), title: "Record".into(), hint: "press to add".into() }]
///     }
///     fn current_step(&self) -> usize { 0 }
///     fn handle(&mut self, e: &ProbeEvent, _ctx: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
///         match (&e.tip, e.action) {
///             (Some(tip), Some(ProbeAction::Primary)) => {
///                 self.points.push(Point3::from(tip.translation()));
///                 Ok(ModeResponse::PathChanged)
///             }
///             (_, Some(a)) => Err(ModeError::NotAllowed { action: a.to_string(), step: "record".into() }),
///             _ => Ok(ModeResponse::Unchanged),
///         }
///     }
///     fn path_request(&self) -> Option<PathRequest> {
///         (self.points.len() >= 2).then(|| PathRequest {
///             points: self.points.clone(), orientations: None, fit: FitOptions::default() })
///     }
///     fn overlay(&self) -> Overlay { Overlay::default() }
/// }
///
/// let mut m = Recorder::default();
/// let tip = Pose::identity(Frame::Base);
/// let press = ProbeEvent { time: 0.0, tip: Some(tip), action: Some(ProbeAction::Primary) };
/// assert_eq!(m.handle(&press, &ModeContext::default()).unwrap(), ModeResponse::PathChanged);
/// ```
pub trait InteractionMode: Send {
    /// The workflow's steps, in order.
    fn steps(&self) -> Vec<StepInfo>;
    /// Index into [`steps`](Self::steps) of the current step.
    fn current_step(&self) -> usize;
    /// Reacts to one probe event. An error leaves the mode unchanged.
    fn handle(
        &mut self,
        event: &ProbeEvent,
        ctx: &ModeContext<'_>,
    ) -> Result<ModeResponse, ModeError>;
    /// What the mode currently asks to be planned, if it has enough input.
    fn path_request(&self) -> Option<PathRequest>;
    /// Checks a fitted path against the mode's volumes and obstacles.
    fn check_path(&self, _path: &dyn GeometricPath, _ctx: &ModeContext<'_>) -> Vec<PathIssue> {
        Vec::new()
    }
    /// What should be drawn.
    fn overlay(&self) -> Overlay;
    /// Parameters for the mode's panel.
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    /// Sets a parameter; an unknown name or bad value is an error.
    fn set_parameter(&mut self, name: &str, _value: ParamValue) -> Result<(), ModeError> {
        Err(ModeError::Parameter {
            name: name.to_owned(),
            reason: "no such parameter".into(),
        })
    }

    /// Loads the mode's section of a task file (its RON text, as written in
    /// the file's `mode_section` field): volumes, start/goal, control points,
    /// obstacles, … in the mode's own documented format. Used by headless
    /// runs (`rpar plan`) and to restore a session. Like [`handle`](Self::handle),
    /// an error leaves the mode unchanged. Default: the mode has no task format.
    fn load_task_section(&mut self, _ron_text: &str, _ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
        Err(SectionError {
            position: None,
            field: None,
            message: "this mode does not read task sections".into(),
        })
    }

    /// Samples a fitted path at the parameters `s` for planning: the
    /// end-effector pose the mode wants at each sample (positions from the
    /// path, orientations by the mode's rule), the joint configurations on one
    /// continuous IK branch, and every check of [`check_path`](Self::check_path)
    /// evaluated on those samples — one pass, so a host need not repeat IK.
    /// Default: the mode cannot drive a planner.
    fn sample_path(
        &self,
        _path: &dyn GeometricPath,
        _s: &[f64],
        _ctx: &ModeContext<'_>,
    ) -> Result<SampledPath, ModeError> {
        Err(ModeError::Rejected("this mode does not sample paths for planning".into()))
    }

    /// Checks an executed motion (e.g. the simulated trajectory) like a
    /// planned path: the mode's volumes, obstacles and self-collision at
    /// every configuration, and between configurations finely enough that no
    /// checked point moves more than a fraction of the mode's tolerance.
    /// Default: nothing checked (`states == 0`).
    fn check_motion(&self, _motion: &Motion, _ctx: &ModeContext<'_>) -> Result<MotionCheck, ModeError> {
        Ok(MotionCheck::default())
    }

    /// The path the mode fits itself, when the interpolator's fit through
    /// [`PathRequest::points`] is not the path (e.g. the curve model of a
    /// traced curve, thesis §5.3.2, parameterised by normalised arc length).
    /// A host that gets `Some` plans this path instead of fitting the request
    /// points, and passes it to [`sample_path`](Self::sample_path). Default:
    /// `None` (the host fits the request points).
    fn own_path(&self, _ctx: &ModeContext<'_>) -> Option<ModePath> {
        None
    }

    /// Named figures of the mode for a host's report (e.g. the tracking
    /// accuracy of a fitted curve against a task's ground truth), keyed
    /// `name_unit` (`tracking_mean_mm`). Default: none.
    fn report_metrics(&self, _ctx: &ModeContext<'_>) -> BTreeMap<String, f64> {
        BTreeMap::new()
    }

    /// A copy of the mode's present state, so a host can plan off its main
    /// thread ([`path_request`](Self::path_request),
    /// [`own_path`](Self::own_path), [`sample_path`](Self::sample_path) on
    /// the copy) while the user keeps editing the original. Default: `None`
    /// (the host samples on its main thread).
    fn snapshot(&self) -> Option<Box<dyn InteractionMode>> {
        None
    }

    /// The user's edits (control points, orientations), for hosts that log
    /// or restrict them. Default: read off [`path_request`](Self::path_request)
    /// (a mode with fixed start and goal points should override it).
    fn edit_state(&self) -> EditState {
        EditState::from_request(self.path_request().as_ref())
    }

    /// Whether probe motion without an action changes the mode's state now
    /// (e.g. while a stroke is being recorded), so a host must keep such
    /// events in a session to replay it; motion that only moves a
    /// highlight need not be kept. Default: `true` (keep every change).
    fn motion_is_input(&self) -> bool {
        true
    }
}

/// A path a mode supplies itself (see [`InteractionMode::own_path`]).
pub struct ModePath {
    /// p(s), s ∈ [0, 1].
    pub path: Box<dyn GeometricPath>,
    /// The path parameter of each [`PathRequest::points`] entry, increasing:
    /// the segment boundaries a host uses to locate issues.
    pub stamps: Vec<f64>,
}

impl std::fmt::Debug for ModePath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModePath").field("length_m", &self.path.arc_length()).field("stamps", &self.stamps).finish()
    }
}
