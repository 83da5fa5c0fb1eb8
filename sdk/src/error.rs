//! Typed errors crossing plugin boundaries.
//!
//! Every error says *what* went wrong and *where* (joint, segment, file
//! location, provider id), so the editor can show it next to the thing the
//! user touched. None of them is a bare string.

use thiserror::Error;

use crate::frame::Frame;
use crate::registry::ProviderKind;

/// Which bound of a joint a value violated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Constraint {
    /// Joint position range.
    Position,
    /// Joint velocity bound.
    Velocity,
    /// Joint torque (or force) bound.
    Torque,
}

impl std::fmt::Display for Constraint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Constraint::Position => "position",
            Constraint::Velocity => "velocity",
            Constraint::Torque => "torque",
        })
    }
}

/// A dynamically loaded plugin failed inside a call: it panicked (the panic
/// was caught at the boundary), answered with data the host could not read,
/// or returned values the host rejected (NaN, out of the limits it was
/// given). The provider is still loaded; the session goes on.
#[derive(Debug, Error, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[error("plugin provider {provider} failed in {call}: {message}")]
pub struct PluginFault {
    /// The provider id (`optimizer/…`), or the plugin file when unknown.
    pub provider: String,
    /// The call that failed (`optimize`, `fk`, …).
    pub call: String,
    /// What happened.
    pub message: String,
}

/// A `&'static str` field of an error. The alias keeps serde from
/// borrowing it from the input (it is interned instead, see [`interned`]).
type StaticStr = &'static str;

/// `&'static str` fields of errors that crossed the plugin ABI: the text is
/// interned (each distinct string is kept once for the process' lifetime).
fn interned<'de, D: serde::Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    let text = <String as serde::Deserialize>::deserialize(d)?;
    Ok(intern(&text))
}

/// Interns `text`: the same `&'static str` for equal strings.
pub fn intern(text: &str) -> &'static str {
    use std::collections::BTreeSet;
    use std::sync::{Mutex, OnceLock};
    static TABLE: OnceLock<Mutex<BTreeSet<&'static str>>> = OnceLock::new();
    let mut table = TABLE.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    if let Some(known) = table.get(text) {
        return known;
    }
    let leaked: &'static str = Box::leak(text.to_owned().into_boxed_str());
    table.insert(leaked);
    leaked
}

/// Errors of a [`RobotModel`](crate::RobotModel) evaluation.
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum RobotError {
    /// A joint-space argument has the wrong length.
    #[error("{what} has {got} entries, the robot has {expected} joints")]
    DofMismatch {
        /// Which argument (`q`, `qd`, …).
        #[serde(deserialize_with = "interned")]
        what: StaticStr,
        /// The robot's number of joints.
        expected: usize,
        /// The argument's length.
        got: usize,
    },
    /// An argument is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NotFinite {
        /// Which argument.
        #[serde(deserialize_with = "interned")]
        what: StaticStr,
        /// Index of the offending entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The mass matrix is not positive definite at this configuration, so
    /// forward dynamics (and simulation) cannot run; inverse dynamics and M
    /// itself are still defined.
    #[error("mass matrix is singular: {}", singular_joints_text(.joints))]
    SingularMassMatrix {
        /// The joints (0-based) that move no inertia about their axes
        /// (massless links beyond them), or the pivot where the
        /// factorisation failed when no joint is alone to blame.
        joints: Vec<usize>,
    },
    /// The model does not provide this capability.
    #[error("robot model does not support {0}")]
    Unsupported(#[serde(deserialize_with = "interned")] StaticStr),
    /// An edited parameter is invalid (see [`RobotModel::with_parameters`](crate::RobotModel::with_parameters)).
    #[error("{}{field}: {reason}", .link.map(|l| format!("link {}: ", l + 1)).unwrap_or_default())]
    InvalidParameter {
        /// The link (0-based), or `None` for a whole-model parameter.
        link: Option<usize>,
        /// The parameter's name.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A description file could not be written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

fn singular_joints_text(joints: &[usize]) -> String {
    let list: Vec<String> = joints.iter().map(|j| (j + 1).to_string()).collect();
    match list.len() {
        0 => "the model's inertias are inconsistent".into(),
        1 => format!("joint {} moves no inertia about its axis (its link and those beyond it are massless)", list[0]),
        _ => format!("joints {} move no inertia about their axes (their links and those beyond are massless)", list.join(", ")),
    }
}

/// The joints whose diagonal entry of the mass matrix `m` (n × n, row-major
/// via `at`) is zero relative to the largest: the links that make M singular.
pub fn massless_joints(n: usize, at: impl Fn(usize, usize) -> f64) -> Vec<usize> {
    let scale = (0..n).map(|j| at(j, j).abs()).fold(0.0, f64::max);
    (0..n).filter(|&j| !(at(j, j) > 1e-12 * scale.max(f64::MIN_POSITIVE))).collect()
}

/// Errors of inverse kinematics.
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum IkError {
    /// The target is outside the workspace.
    #[error("pose is out of reach: {distance_m:.4} m from the workspace boundary")]
    Unreachable {
        /// How far (m) the target lies outside the reachable set, if known.
        distance_m: f64,
    },
    /// Solutions exist but none respects the joint ranges.
    #[error("every IK solution violates a joint range (joint {joint}: {value:.4} rad)")]
    JointLimit {
        /// The first offending joint of the best solution.
        joint: usize,
        /// Its value.
        value: f64,
    },
    /// The target pose is given in a frame the model cannot resolve.
    #[error("IK target must be expressed in frame {expected}, got {got}")]
    WrongFrame {
        /// The frame the model expects.
        expected: Frame,
        /// The frame given.
        got: Frame,
    },
    /// The iterative solver did not converge.
    #[error("IK did not converge after {iterations} iterations (residual {residual:.3e})")]
    NotConverged {
        /// Iterations used.
        iterations: usize,
        /// Final residual.
        residual: f64,
    },
    /// The arguments were malformed.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

/// Errors of an [`Interpolator`](crate::Interpolator).
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum InterpError {
    /// Too few control points for the scheme.
    #[error("{scheme} needs at least {needed} control points, got {got}")]
    TooFewPoints {
        /// Scheme id.
        #[serde(deserialize_with = "interned")]
        scheme: StaticStr,
        /// Minimum number of points.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// Two consecutive control points coincide, so chord-length stamps are undefined.
    #[error("control points {index} and {} coincide", index + 1)]
    CoincidentPoints {
        /// Index of the first of the two points.
        index: usize,
    },
    /// A control point is NaN or infinite.
    #[error("control point {index} is not finite")]
    NotFinite {
        /// Index of the point.
        index: usize,
    },
    /// The scheme does not provide this capability.
    #[error("interpolator does not support {0}")]
    Unsupported(#[serde(deserialize_with = "interned")] StaticStr),
    /// Key parameters and key values differ in number.
    #[error("{params} key parameters for {values} key values")]
    LengthMismatch {
        /// Number of parameters.
        params: usize,
        /// Number of values.
        values: usize,
    },
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

/// Errors of an [`Optimizer`](crate::Optimizer): the plan cannot be made, and why.
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PlanError {
    /// A constraint cannot be met on some segments whatever the timing.
    #[error(
        "infeasible: joint {joint} {constraint} bound exceeded by {excess:.4} on segments {first_segment}..={last_segment}"
    )]
    Infeasible {
        /// First offending segment index.
        first_segment: usize,
        /// Last offending segment index.
        last_segment: usize,
        /// Offending joint (0-based).
        joint: usize,
        /// Which bound.
        constraint: Constraint,
        /// By how much the bound is exceeded (SI units of the bound).
        excess: f64,
    },
    /// The input joint path is malformed.
    #[error("invalid joint path: {0}")]
    InvalidPath(String),
    /// A parameter is out of its domain.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        #[serde(deserialize_with = "interned")]
        name: StaticStr,
        /// Its value.
        value: f64,
        /// What is required.
        #[serde(deserialize_with = "interned")]
        reason: StaticStr,
    },
    /// The solver stopped without meeting its tolerance.
    #[error("solver did not converge after {iterations} iterations (gradient norm {residual:.3e})")]
    NotConverged {
        /// Iterations used.
        iterations: usize,
        /// Final residual.
        residual: f64,
    },
    /// The robot model failed to evaluate.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

/// Errors of a [`Tracker`](crate::Tracker).
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TrackerError {
    /// The image or pose source failed (camera gone, file missing, …).
    #[error("tracker source failed: {0}")]
    Source(String),
    /// The tracker configuration (calibration, cube model) is invalid.
    #[error("tracker configuration invalid: {0}")]
    Config(String),
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

/// Errors of an [`InteractionMode`](crate::InteractionMode) reacting to an event.
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ModeError {
    /// The action is not allowed in the current workflow step.
    #[error("action {action} is not allowed in step {step}")]
    NotAllowed {
        /// The action attempted.
        action: String,
        /// The current step id.
        step: String,
    },
    /// The action is allowed but its precondition failed (unreachable, outside the CFV, …).
    #[error("{0}")]
    Rejected(String),
    /// A parameter name or value is invalid.
    #[error("parameter {name}: {reason}")]
    Parameter {
        /// Parameter name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Inverse kinematics failed.
    #[error(transparent)]
    Ik(#[from] IkError),
    /// Interpolation failed.
    #[error(transparent)]
    Interp(#[from] InterpError),
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

/// Errors of an [`Exporter`](crate::Exporter).
#[derive(Debug, Error)]
pub enum ExportError {
    /// A set point is outside a joint's range; nothing was written.
    #[error("sample {sample}: joint {joint} = {value} is outside its range [{lo}, {hi}]")]
    OutOfRange {
        /// Sample index.
        sample: usize,
        /// Joint index.
        joint: usize,
        /// Value in the exporter's unit.
        value: f64,
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
    },
    /// The trajectory cannot be expressed in this format.
    #[error("cannot export: {0}")]
    Unsupported(String),
    /// The controller calibration the format needs is still the shipped
    /// placeholder; nothing was written.
    #[error("cannot export {format}: {what} is a placeholder, not your controller's values: {hint}")]
    PlaceholderCalibration {
        /// The format (e.g. `acl`).
        format: String,
        /// Which calibration, and where it is read from.
        what: String,
        /// How to fill it in.
        hint: String,
    },
    /// Writing failed.
    #[error("write failed: {0}")]
    Io(#[from] std::io::Error),
    /// A dynamically loaded plugin failed inside the call.
    #[error(transparent)]
    Plugin(#[from] PluginFault),
}

/// A provider could not be created from its configuration.
#[derive(Debug, Error, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[error("{id}: {message}")]
pub struct ProviderError {
    /// Id of the provider that failed.
    pub id: String,
    /// What went wrong, with the location (file:line) where one exists.
    pub message: String,
}

/// Errors of the [`Registry`](crate::Registry).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RegistryError {
    /// The id is not of the form `kind/name`, or its kind prefix is wrong.
    #[error("invalid provider id {id:?}: {reason}")]
    InvalidId {
        /// The id given.
        id: String,
        /// What is wrong.
        reason: String,
    },
    /// A provider with this id is already registered.
    #[error("provider {id} is already registered (from {existing_origin})")]
    Duplicate {
        /// The id.
        id: String,
        /// Where the first registration came from.
        existing_origin: String,
    },
    /// No provider with this id.
    #[error("no {kind} provider {id:?} is registered (known: {known})")]
    Unknown {
        /// The kind asked for.
        kind: ProviderKind,
        /// The id asked for.
        id: String,
        /// The registered ids of that kind, comma-separated.
        known: String,
    },
    /// A plugin's registration function failed.
    #[error("plugin {plugin} failed to register: {reason}")]
    Plugin {
        /// The plugin's name.
        plugin: String,
        /// Why.
        reason: String,
    },
    /// A plugin was built against an SDK this host cannot use; none of its
    /// code ran beyond reporting its name and SDK version.
    #[error("plugin {plugin} was built against rpar-sdk {plugin_sdk}, this host has rpar-sdk {host_sdk} ({rule})")]
    SdkMismatch {
        /// The plugin's name.
        plugin: String,
        /// The SDK version the plugin was built against.
        plugin_sdk: String,
        /// The host's SDK version.
        host_sdk: String,
        /// The compatibility rule that failed.
        rule: &'static str,
    },
    /// A plugin library could not be loaded (the message names the file
    /// and says why); every other provider still works.
    #[error("{reason}")]
    Load {
        /// The library file.
        file: std::path::PathBuf,
        /// What is wrong, starting with the file.
        reason: String,
    },
    /// The provider's factory failed.
    #[error(transparent)]
    Provider(#[from] ProviderError),
}
