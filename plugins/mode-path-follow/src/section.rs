//! The mode's section of a pipeline task file (`mode_section:
//! PathFollowSection(...)` in `Task(...)`, read by
//! [`InteractionMode::load_task_section`](rpar_sdk::InteractionMode::load_task_section)):
//! the mode settings, the ground-truth curve, obstacles and a recorded
//! session — the trace, the CFV sweep and the probe script of the creation /
//! frame / orientation / modification steps — which loading replays through
//! [`PathFollowMode`]'s own event handler.
//!
//! The session lives in the section rather than in the task's `events`
//! because the pipeline's scripted events carry only a tip position, while
//! the orientation steps need the probe's rotation (§5.3.4.1). File edges
//! use mm and deg, named in the fields; obstacles are SI (`_si`).

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rpar_sdk::mode::{ModeContext, ModeResponse, SectionError};
use rpar_sdk::{Frame, Pose, ProbeAction, ProbeEvent};
use serde::{Deserialize, Serialize};

use crate::check::{Obstacle, SweepModel};
use crate::error::PathFollowError;
use crate::synth::GroundTruth;
use crate::workflow::{PathFollowMode, Settings};

/// One scripted user action after the trace and the CFV sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ScriptStep {
    /// Creation mode: Primary with the tip at `tip_mm` (adds the nearest curve point).
    Pick {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
    },
    /// Creation / modification mode: Delete the control point nearest `tip_mm`.
    Delete {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
    },
    /// Go to the next step.
    Next,
    /// Frame step: Primary with the tip at `tip_mm` (above the first control point).
    Frame {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
    },
    /// Orientation step: Primary with the probe at `tip_mm`, its axis (towards the tip) `axis`.
    Orient {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
        /// Probe axis, unit, pointing to the tip.
        axis: [f64; 3],
    },
    /// Modification mode: Secondary (redefine the nearest control point's orientation).
    Redefine {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
        /// Probe axis.
        axis: [f64; 3],
    },
    /// Modification mode: Insert a control point at the nearest curve point with this orientation.
    Insert {
        /// Probe tip (mm).
        tip_mm: [f64; 3],
        /// Probe axis.
        axis: [f64; 3],
    },
    /// Undo.
    Undo,
    /// Redo.
    Redo,
}

/// `mode_section` of a path-following task file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "PathFollowSection")]
pub struct PathFollowSection {
    /// What the task shows.
    #[serde(default)]
    pub description: String,
    /// CFV sphere radius (mm).
    pub cfv_radius_mm: f64,
    /// Tool (capsule) radius (mm).
    pub tool_radius_mm: f64,
    /// Inclination range α of every control point (deg).
    pub alpha_deg: f64,
    /// Curve samples N_s (eq. 5.4).
    pub n_s: usize,
    /// IK seed (deg) choosing the arm branch; empty: zeros.
    #[serde(default)]
    pub ik_seed_deg: Vec<f64>,
    /// Ground truth of the traced curve, for the tracking-accuracy report.
    #[serde(default)]
    pub ground_truth: Option<GroundTruth>,
    /// Obstacles (SI).
    #[serde(default)]
    pub obstacles_si: Vec<Obstacle>,
    /// More obstacles as pick-and-place writes them (mm, deg; after `obstacles_si`
    /// in the obstacle numbering).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles_mm: Vec<rpar_mode_kit::section::ObstacleMm>,
    /// How the synthetic recording was generated (generator, seed, noise).
    #[serde(default)]
    pub generator: String,
    /// The traced samples (mm), one per camera frame.
    pub trace_mm: Vec<[f64; 3]>,
    /// The CFV sweep samples (mm).
    pub cfv_sweep_mm: Vec<[f64; 3]>,
    /// The rest of the session.
    pub script: Vec<ScriptStep>,
}

fn mm(p: &[f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2]) * 1e-3
}

fn event(time: f64, tip: Point3<f64>, rot: UnitQuaternion<f64>, action: Option<ProbeAction>) -> ProbeEvent {
    ProbeEvent { time, tip: Some(Pose::from_parts(Frame::Base, Frame::Tip, tip.coords, rot)), action }
}

/// A probe rotation whose z-axis is `axis`.
pub fn axis_rotation(axis: &[f64; 3]) -> UnitQuaternion<f64> {
    let a = Vector3::new(axis[0], axis[1], axis[2]);
    UnitQuaternion::rotation_between(&Vector3::z(), &a).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

fn field_error(field: &str, message: String) -> SectionError {
    SectionError { position: None, field: Some(field.to_owned()), message }
}

impl PathFollowSection {
    /// Parses the section's RON text; a syntax error carries its position.
    pub fn from_ron(text: &str) -> Result<Self, SectionError> {
        ron::from_str(text).map_err(|e| SectionError { position: Some((e.span.start.line, e.span.start.col)), field: None, message: e.code.to_string() })
    }

    /// Checks the values the types do not (finite, positive, in range).
    pub fn validate(&self, dof: Option<usize>) -> Result<(), SectionError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(field_error(name, format!("{v} must be a positive number"))) }
        };
        positive("cfv_radius_mm", self.cfv_radius_mm)?;
        positive("tool_radius_mm", self.tool_radius_mm)?;
        if !(self.alpha_deg.is_finite() && self.alpha_deg > 0.0 && self.alpha_deg <= 90.0) {
            return Err(field_error("alpha_deg", format!("{} must be in (0, 90]", self.alpha_deg)));
        }
        if !(2..=100_000).contains(&self.n_s) {
            return Err(field_error("n_s", format!("{} must be in 2 ..= 100000", self.n_s)));
        }
        if let Some(d) = dof
            && !self.ik_seed_deg.is_empty()
            && self.ik_seed_deg.len() != d
        {
            return Err(field_error("ik_seed_deg", format!("{} values for a robot with {d} joints", self.ik_seed_deg.len())));
        }
        let finite = |name: &str, pts: &[[f64; 3]]| match pts.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            Some(i) => Err(field_error(&format!("{name}[{i}]"), "not a finite point".into())),
            None => Ok(()),
        };
        finite("trace_mm", &self.trace_mm)?;
        finite("cfv_sweep_mm", &self.cfv_sweep_mm)?;
        if self.trace_mm.len() < 4 {
            return Err(field_error("trace_mm", format!("{} samples: a trace needs at least 4", self.trace_mm.len())));
        }
        if let Some(i) = self.obstacles_si.iter().position(|o| !o.is_valid()) {
            return Err(field_error(&format!("obstacles_si[{i}]"), "sizes must be positive and every value finite".into()));
        }
        if let Some(i) = self.obstacles_mm.iter().position(|o| !o.to_obstacle().is_valid()) {
            return Err(field_error(&format!("obstacles_mm[{i}]"), "sizes must be positive and every value finite".into()));
        }
        Ok(())
    }

    /// The mode settings of the section (SI).
    pub fn settings(&self) -> Settings {
        Settings {
            cfv_radius: self.cfv_radius_mm * 1e-3,
            n_s: self.n_s,
            alpha: self.alpha_deg.to_radians(),
            sweep: SweepModel { tool_radius: self.tool_radius_mm * 1e-3, ..SweepModel::default() },
            obstacles: self.obstacles_si.iter().cloned().chain(self.obstacles_mm.iter().map(|o| o.to_obstacle())).collect(),
            ik_seed: self.ik_seed_deg.iter().map(|d| d.to_radians()).collect(),
            ..Settings::default()
        }
    }

    /// The session as probe events, grouped per script step (index 0: the
    /// trace and the CFV sweep; then one group per [`ScriptStep`]), 30 Hz.
    pub fn event_groups(&self) -> Vec<Vec<ProbeEvent>> {
        let id = UnitQuaternion::identity();
        let dt = 1.0 / 30.0;
        let mut t = 0.0;
        let mut next = || {
            t += dt;
            t
        };
        let mut head = Vec::new();
        for (i, p) in self.trace_mm.iter().enumerate() {
            let action = if i == 0 { Some(ProbeAction::Primary) } else { None };
            head.push(event(next(), mm(p), id, action));
        }
        if let Some(p) = self.trace_mm.last() {
            head.push(event(next(), mm(p), id, Some(ProbeAction::Release)));
        }
        head.push(ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::NextStep) });
        for (i, p) in self.cfv_sweep_mm.iter().enumerate() {
            let action = if i == 0 { Some(ProbeAction::Primary) } else { None };
            head.push(event(next(), mm(p), id, action));
        }
        head.push(ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::Release) });
        head.push(ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::NextStep) });
        let mut groups = vec![head];
        for s in &self.script {
            let e = match s {
                ScriptStep::Pick { tip_mm } => vec![event(next(), mm(tip_mm), id, None), event(next(), mm(tip_mm), id, Some(ProbeAction::Primary))],
                ScriptStep::Delete { tip_mm } => vec![event(next(), mm(tip_mm), id, Some(ProbeAction::Delete))],
                ScriptStep::Next => vec![ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::NextStep) }],
                ScriptStep::Frame { tip_mm } => vec![event(next(), mm(tip_mm), id, Some(ProbeAction::Primary))],
                ScriptStep::Orient { tip_mm, axis } => vec![event(next(), mm(tip_mm), axis_rotation(axis), Some(ProbeAction::Primary))],
                ScriptStep::Redefine { tip_mm, axis } => vec![event(next(), mm(tip_mm), axis_rotation(axis), Some(ProbeAction::Secondary))],
                ScriptStep::Insert { tip_mm, axis } => vec![event(next(), mm(tip_mm), axis_rotation(axis), Some(ProbeAction::Insert))],
                ScriptStep::Undo => vec![ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::Undo) }],
                ScriptStep::Redo => vec![ProbeEvent { time: next(), tip: None, action: Some(ProbeAction::Redo) }],
            };
            groups.push(e);
        }
        groups
    }
}

/// A replay failure: the event group (0: trace and sweep, i ≥ 1: script step
/// i − 1) and the mode's error.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayError {
    /// Event group index.
    pub group: usize,
    /// What the mode said.
    pub error: PathFollowError,
}

/// Replays the section's session through a fresh [`PathFollowMode`] for
/// the session's robot and interpolator in `ctx` (the §5.3.1 mapping, the
/// curve model and the orientation profile); returns the mode and the
/// number of swept issues after each event group.
pub fn replay_section(section: &PathFollowSection, ctx: &ModeContext<'_>) -> Result<(PathFollowMode, Vec<usize>), ReplayError> {
    let mut mode = PathFollowMode::new(section.settings()).map_err(|error| ReplayError { group: 0, error })?;
    mode.set_ground_truth(section.ground_truth.clone());
    let mut log = Vec::new();
    for (group, events) in section.event_groups().iter().enumerate() {
        for e in events {
            mode.handle_event(e, ctx).map_err(|error| ReplayError { group, error })?;
        }
        log.push(mode.issues().len());
    }
    Ok((mode, log))
}

/// [`InteractionMode::load_task_section`](rpar_sdk::InteractionMode::load_task_section) of [`PathFollowMode`]: parse,
/// validate, replay into a fresh mode and swap it in only on success.
pub fn load_section(mode: &mut PathFollowMode, ron_text: &str, ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
    let section = PathFollowSection::from_ron(ron_text)?;
    section.validate(ctx.robot.map(|r| r.dof()))?;
    let (m, _) = replay_section(&section, ctx).map_err(|e| {
        let field = if e.group == 0 { "trace_mm".to_owned() } else { format!("script[{}]", e.group - 1) };
        field_error(&field, e.error.to_string())
    })?;
    *mode = m;
    Ok(ModeResponse::StepChanged { to: mode.step().id().into() })
}
