//! The task file (`*.ron`) of `rpar plan`: providers, the mode's own
//! section (passed through verbatim), a scripted probe-event log, and the
//! planning, simulation and export settings. mm/deg only in fields named so.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use ron::value::RawValue;
use rpar_sdk::mode::ParamValue;
use rpar_sdk::{Frame, Pose, ProbeAction, ProbeEvent};
use serde::{Deserialize, Serialize};

use crate::simulate::ControlLaw;

/// A probe event as written in a task file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptedEvent {
    /// Session time (s).
    pub time_s: f64,
    /// Probe tip position in B (mm); `None`: not tracked.
    #[serde(default)]
    pub tip_mm: Option<(f64, f64, f64)>,
    /// The action, if any.
    #[serde(default)]
    pub action: Option<ProbeAction>,
    /// Tip orientation in B as a unit quaternion (w, x, y, z); absent: identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat_wxyz: Option<(f64, f64, f64, f64)>,
    /// A mode parameter set at this time (name, value) instead of a probe
    /// event ([`InteractionMode::set_parameter`](rpar_sdk::InteractionMode::set_parameter)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set_parameter: Option<(String, ParamValue)>,
}

impl ScriptedEvent {
    /// The SDK event (tip orientation: `quat_wxyz`, else identity in B).
    pub fn to_event(&self) -> ProbeEvent {
        let rotation = self
            .quat_wxyz
            .map(|(w, x, y, z)| UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
            .unwrap_or_else(UnitQuaternion::identity);
        ProbeEvent {
            time: self.time_s,
            tip: self.tip_mm.map(|(x, y, z)| {
                Pose::new(Frame::Base, Frame::Tip, Isometry3::from_parts(Translation3::new(x * 1e-3, y * 1e-3, z * 1e-3), rotation))
            }),
            action: self.action,
        }
    }

    /// The event as written in a task or session file (tip in B, mm; the
    /// orientation kept unless it is the identity).
    pub fn from_event(e: &ProbeEvent) -> Self {
        let tip = e.tip.as_ref();
        let q = tip.map(|p| p.iso.rotation);
        Self {
            time_s: e.time,
            tip_mm: tip.map(|p| {
                let t = p.translation();
                (t.x * 1e3, t.y * 1e3, t.z * 1e3)
            }),
            action: e.action,
            quat_wxyz: q.filter(|q| q.angle() != 0.0).map(|q| (q.w, q.i, q.j, q.k)),
            set_parameter: None,
        }
    }

    /// A parameter change as written in a session.
    pub fn parameter(time_s: f64, name: &str, value: ParamValue) -> Self {
        Self { time_s, tip_mm: None, action: None, quat_wxyz: None, set_parameter: Some((name.to_owned(), value)) }
    }
}

/// Planning settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanSettings {
    /// N, segments of the joint path.
    pub segments: usize,
    /// κ_τ of the reported trajectory.
    pub kappa_tau: f64,
    /// κ_v of the reported trajectory.
    pub kappa_v: f64,
    /// Also solve the κ_τ ladder {0.01 … 2.51} (per-κ table).
    pub ladder: bool,
    /// Export / control period (s).
    pub period_s: f64,
    /// Also write programs whose controller calibration is a shipped
    /// placeholder (e.g. the Scorbot's ACL encoder counts); off: such a
    /// program is not written and the report says why.
    pub allow_placeholder_calibration: bool,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self { segments: 200, kappa_tau: 0.631, kappa_v: 2.51, ladder: true, period_s: 0.01, allow_placeholder_calibration: false }
    }
}

/// Simulation settings (defaults: the other engineer's `SimConfig`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SimSettings {
    /// Skip the simulation.
    pub skip: bool,
    /// Proportional gains (default: the robot preset's).
    pub kp: Option<Vec<f64>>,
    /// Derivative gains.
    pub kd: Option<Vec<f64>>,
    /// Control period of the simulated controller (s); default: `plan.period_s`.
    pub control_period_s: Option<f64>,
    /// Control law (default: the thesis' PD without feed-forward).
    pub law: ControlLaw,
    /// The §4.5.3 tuning loop run by `rpar plan`.
    pub tuning: TuningSettings,
}

/// The §4.5.3 loop: try gains, then re-plan with a larger κ_τ
/// ([`crate::tuning::tune`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuningSettings {
    /// Run the loop (default true); off: one simulation at the task's κ.
    pub enabled: bool,
    /// Gain adjustments per κ before re-planning (k, default 5).
    pub tries_per_kappa: usize,
    /// κ_τ values to try in order (default: the thesis ladder 0.01 … 2.51).
    pub kappa_ladder: Option<Vec<f64>>,
}

impl Default for TuningSettings {
    fn default() -> Self {
        Self { enabled: true, tries_per_kappa: 5, kappa_ladder: None }
    }
}

/// A task file. Unknown fields are errors.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename = "Task", deny_unknown_fields)]
pub struct TaskFile {
    /// Task name, for the report.
    #[serde(default)]
    pub name: String,
    /// Robot provider id (e.g. `robot/scorbot-er7`).
    pub robot: String,
    /// Robot provider options.
    #[serde(default)]
    pub robot_options: BTreeMap<String, String>,
    /// The cell this task runs in (`cell.ron`, relative to the task file):
    /// `rpar edit` tracks with its tracker; its robot must be the task's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<std::path::PathBuf>,
    /// Interaction mode provider id (e.g. `mode/pick-and-place`).
    pub mode: String,
    /// Mode provider options.
    #[serde(default)]
    pub mode_options: BTreeMap<String, String>,
    /// Interpolator id (default: the registry's default).
    #[serde(default)]
    pub interpolator: Option<String>,
    /// Interpolator provider options.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub interpolator_options: BTreeMap<String, String>,
    /// Optimiser id (default: the registry's default).
    #[serde(default)]
    pub optimizer: Option<String>,
    /// Optimiser provider options.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub optimizer_options: BTreeMap<String, String>,
    /// The mode's own section, handed verbatim to
    /// [`InteractionMode::load_task_section`](rpar_sdk::InteractionMode::load_task_section);
    /// `()` or absent: a blank task (the mode starts at its first step and
    /// everything comes from the events, e.g. a task begun with "New task").
    #[serde(default = "blank_section")]
    pub mode_section: Box<RawValue>,
    /// Probe events replayed after loading the section.
    #[serde(default)]
    pub events: Vec<ScriptedEvent>,
    /// Planning settings.
    #[serde(default)]
    pub plan: PlanSettings,
    /// Simulation settings.
    #[serde(default)]
    pub simulation: SimSettings,
}

fn blank_section() -> Box<RawValue> {
    RawValue::from_boxed_ron("()".into()).unwrap_or_else(|_| unreachable!("`()` is RON"))
}

impl TaskFile {
    /// A blank task for `robot` and `mode` (provider ids): no section, no
    /// events, the default settings.
    pub fn blank(name: &str, robot: &str, mode: &str) -> Self {
        Self {
            name: name.to_owned(),
            robot: robot.to_owned(),
            robot_options: BTreeMap::new(),
            cell: None,
            mode: mode.to_owned(),
            mode_options: BTreeMap::new(),
            interpolator: None,
            interpolator_options: BTreeMap::new(),
            optimizer: None,
            optimizer_options: BTreeMap::new(),
            mode_section: blank_section(),
            events: Vec::new(),
            plan: PlanSettings::default(),
            simulation: SimSettings::default(),
        }
    }

    /// Whether the task has a mode section (see [`mode_section`](Self::mode_section)).
    pub fn has_section(&self) -> bool {
        self.mode_section.get_ron().trim() != "()"
    }
}

/// 1-based (line, column) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

/// Where the mode section starts in the file (line, column), to shift the
/// mode's section-relative error positions.
pub fn section_origin(text: &str, section: &str) -> (usize, usize) {
    text.find(section).map(|o| line_col(text, o)).unwrap_or((1, 1))
}
