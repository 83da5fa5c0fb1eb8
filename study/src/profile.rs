//! Condition profiles (`assets/profiles/*.ron`): what a study condition
//! fixes — the task with its prepared CFV, the providers and parameters
//! (all locked), the visible panels, the operations a participant may use,
//! a fixed number of control points, and the training time.
//!
//! ```ron
//! StudyProfile(
//!     name: "condition-1-limited",
//!     study_task: PickAndPlace,
//!     condition: 1,
//!     description: "teach-in: ten points, no modification, CFV prepared",
//!     task: "../tasks/study-pick-and-place.ron",   // relative to this file
//!     providers: {"robot": "robot/scorbot-er7", "mode": "mode/pick-and-place"},
//!     parameters: {"mode.allow_modification": "false"},
//!     panels: [Workflow, Session],
//!     allowed: [CreatePoint, Replan, Simulate],
//!     control_points: Some(10),
//!     prepared_cfv: true,
//!     training_s: 300.0,
//! )
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rpar_sdk::{Origin, ProviderId, ProviderKind, Registry};
use serde::{Deserialize, Serialize};

/// The two tasks of the thesis' study (§6.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum StudyTask {
    /// Task 1: pick and place around an obstacle.
    PickAndPlace,
    /// Task 2: path following with end-effector orientations.
    PathFollowing,
}

impl StudyTask {
    /// Short name used in file names and tables.
    pub fn slug(self) -> &'static str {
        match self {
            StudyTask::PickAndPlace => "pick-and-place",
            StudyTask::PathFollowing => "path-following",
        }
    }
}

/// An editor panel a profile shows or hides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Panel {
    /// Workflow steps and their hints.
    Workflow,
    /// Session (task file, plan state).
    Session,
    /// Trajectory table and plots.
    Trajectory,
    /// Simulation controls and plots.
    Simulation,
    /// Program export.
    Export,
    /// Robot model parameters.
    RobotModel,
    /// Plugins and providers.
    Plugins,
    /// Cell setup (calibration and registration steps of the tracker).
    CellSetup,
}

/// Something a participant does that a profile allows or refuses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Operation {
    /// Create a control point.
    CreatePoint,
    /// Insert a control point into a gap.
    InsertPoint,
    /// Delete a control point.
    DeletePoint,
    /// Move a control point.
    MovePoint,
    /// Define an end-effector coordinate frame / orientation.
    DefineOrientation,
    /// Modify a defined orientation.
    ModifyOrientation,
    /// Plan again.
    Replan,
    /// Run the simulation.
    Simulate,
    /// Export a robot program.
    Export,
    /// Save the session.
    Save,
    /// Change a provider.
    ChangeProvider,
    /// Change a provider or mode parameter.
    ChangeParameter,
    /// Change what the task prepares: demonstrate free space, trace the
    /// curve again, set start or goal.
    ChangeTaskSetup,
}

impl Operation {
    /// Every operation, in declaration order.
    pub const ALL: [Operation; 13] = [
        Operation::CreatePoint,
        Operation::InsertPoint,
        Operation::DeletePoint,
        Operation::MovePoint,
        Operation::DefineOrientation,
        Operation::ModifyOrientation,
        Operation::Replan,
        Operation::Simulate,
        Operation::Export,
        Operation::Save,
        Operation::ChangeProvider,
        Operation::ChangeParameter,
        Operation::ChangeTaskSetup,
    ];

    /// What the operation is, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Operation::CreatePoint => "creating control points",
            Operation::InsertPoint => "inserting control points",
            Operation::DeletePoint => "deleting control points",
            Operation::MovePoint => "moving control points",
            Operation::DefineOrientation => "defining end-effector orientations",
            Operation::ModifyOrientation => "modifying end-effector orientations",
            Operation::Replan => "re-planning",
            Operation::Simulate => "simulating",
            Operation::Export => "exporting programs",
            Operation::Save => "saving",
            Operation::ChangeProvider => "changing providers",
            Operation::ChangeParameter => "changing parameters",
            Operation::ChangeTaskSetup => "changing the prepared task (free space, curve, start and goal)",
        }
    }
}

/// A condition profile as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyProfile {
    /// Profile name (also the condition's label in reports).
    pub name: String,
    /// Which study task.
    pub study_task: StudyTask,
    /// Condition number (1 = limited, 2 = full in the thesis).
    pub condition: u32,
    /// One line for the researcher.
    #[serde(default)]
    pub description: String,
    /// The task file, relative to the profile's folder.
    pub task: PathBuf,
    /// Provider per kind (`robot`, `mode`, `interp`, `optimizer`, `tracker`); all locked.
    #[serde(default)]
    pub providers: BTreeMap<String, String>,
    /// Locked parameters: `KIND.NAME` → value (e.g. `mode.allow_modification`).
    #[serde(default)]
    pub parameters: BTreeMap<String, String>,
    /// Panels shown; every other panel is hidden.
    pub panels: Vec<Panel>,
    /// Operations allowed; every other one is refused and logged.
    pub allowed: Vec<Operation>,
    /// Exactly this many control points, when set.
    #[serde(default)]
    pub control_points: Option<usize>,
    /// The task's CFV is prepared beforehand (no demonstration step).
    #[serde(default)]
    pub prepared_cfv: bool,
    /// Training time before the trial (s).
    #[serde(default)]
    pub training_s: f64,
}

/// Why a profile cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The profile.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Not valid RON, or not the profile schema.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The profile.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the reader said.
        message: String,
    },
    /// A field holds a value a study cannot run with.
    #[error("{file}: {field}: {message}")]
    Invalid {
        /// The profile.
        file: String,
        /// The field, e.g. `providers.mode`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// A refused operation: what, and why (for the screen and the log).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("{reason}")]
pub struct Refusal {
    /// The operation.
    pub operation: Operation,
    /// The sentence shown to the participant.
    pub reason: String,
}

/// The mode a study task runs in.
fn mode_of(task: StudyTask) -> &'static str {
    match task {
        StudyTask::PickAndPlace => "mode/pick-and-place",
        StudyTask::PathFollowing => "mode/path-following",
    }
}

impl StudyProfile {
    /// Parses profile text; `file` names it in errors. Validates the fields
    /// that need no file system ([`LoadedProfile::load`] checks the task file).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, ProfileError> {
        let p: Self = ron::from_str(text).map_err(|e| ProfileError::Syntax { file: file.to_owned(), line: e.span.start.line, column: e.span.start.col, message: e.code.to_string() })?;
        p.validate(file)?;
        Ok(p)
    }

    fn validate(&self, file: &str) -> Result<(), ProfileError> {
        let bad = |field: &str, message: String| ProfileError::Invalid { file: file.to_owned(), field: field.to_owned(), message };
        if self.name.trim().is_empty() || !self.name.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b)) {
            return Err(bad("name", format!("{:?}: letters, digits, '-', '_', '.' only (it names log files)", self.name)));
        }
        for (kind, id) in &self.providers {
            let field = format!("providers.{kind}");
            let Some(k) = ProviderKind::from_prefix(kind) else {
                return Err(bad(&field, format!("{kind:?} is not a provider kind (tracker, mode, interp, robot, optimizer)")));
            };
            let pid = ProviderId::parse(id).map_err(|e| bad(&field, e.to_string()))?;
            if pid.kind() != k {
                return Err(bad(&field, format!("{id} is not a {kind} provider")));
            }
        }
        let mode = mode_of(self.study_task);
        match self.providers.get("mode") {
            Some(m) if m != mode => return Err(bad("providers.mode", format!("{m} does not run the {} task (it needs {mode})", self.study_task.slug()))),
            None => return Err(bad("providers.mode", format!("missing: the {} task needs {mode}", self.study_task.slug()))),
            _ => {}
        }
        for key in self.parameters.keys() {
            let Some((kind, name)) = key.split_once('.') else {
                return Err(bad(&format!("parameters.{key}"), "expected KIND.NAME, e.g. mode.allow_modification".into()));
            };
            if ProviderKind::from_prefix(kind).is_none() || name.is_empty() {
                return Err(bad(&format!("parameters.{key}"), format!("{kind:?} is not a provider kind, or the name is empty")));
            }
        }
        if self.control_points == Some(0) {
            return Err(bad("control_points", "must be at least 1 (or None)".into()));
        }
        if !(self.training_s.is_finite() && self.training_s >= 0.0) {
            return Err(bad("training_s", format!("{} must be finite and ≥ 0", self.training_s)));
        }
        if self.panels.is_empty() {
            return Err(bad("panels", "a study session needs at least the workflow panel".into()));
        }
        Ok(())
    }

    /// `Ok` when the profile allows `op`, else the refusal to show and log.
    pub fn check(&self, op: Operation) -> Result<(), Refusal> {
        if self.allowed.contains(&op) {
            Ok(())
        } else {
            Err(Refusal { operation: op, reason: format!("{} is not part of this condition ({})", capitalise(op.describe()), self.name) })
        }
    }

    /// Whether a control point may be created when `count` exist already.
    pub fn check_point_count(&self, count: usize) -> Result<(), Refusal> {
        self.check_edit(&[Operation::CreatePoint], count + 1)
    }

    /// Whether an edit may stand: every operation it was ([`classify`])
    /// allowed, and no more control points than the fixed count afterwards.
    ///
    /// [`classify`]: crate::classify::classify
    pub fn check_edit(&self, operations: &[Operation], points_after: usize) -> Result<(), Refusal> {
        for op in operations {
            self.check(*op)?;
        }
        let adds = operations.iter().any(|o| matches!(o, Operation::CreatePoint | Operation::InsertPoint));
        match self.control_points {
            Some(n) if adds && points_after > n => {
                Err(Refusal { operation: Operation::CreatePoint, reason: format!("This condition uses exactly {n} control points; all {n} are placed") })
            }
            _ => Ok(()),
        }
    }

    /// Whether `panel` is shown.
    pub fn shows(&self, panel: Panel) -> bool {
        self.panels.contains(&panel)
    }

    /// The cargo features of a build that links only the profile's
    /// providers: the crate each comes from (its registry origin) is the
    /// feature of the same name without `rpar-` (decision 0007).
    pub fn cargo_features(&self, registry: &Registry, file: &str) -> Result<Vec<String>, ProfileError> {
        let mut features = Vec::new();
        for (kind, id) in &self.providers {
            let bad = |message: String| ProfileError::Invalid { file: file.to_owned(), field: format!("providers.{kind}"), message };
            let info = registry.info(id).ok_or_else(|| bad(format!("{id} is not registered in this build")))?;
            let feature = match &info.origin {
                Origin::Builtin { crate_name } => crate_name.strip_prefix("rpar-").unwrap_or(crate_name).to_owned(),
                other => return Err(bad(format!("{id} comes from {other}; a restricted build links built-in providers only"))),
            };
            if !features.contains(&feature) {
                features.push(feature);
            }
        }
        features.sort();
        Ok(features)
    }
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}

/// A profile read from a file, with the file's content hash.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedProfile {
    /// The profile.
    pub profile: StudyProfile,
    /// The profile file.
    pub file: PathBuf,
    /// BLAKE3 of the file's bytes, hex: recorded in every trial log.
    pub hash: String,
    /// The task file, resolved against the profile's folder.
    pub task: PathBuf,
}

impl LoadedProfile {
    /// Reads and validates `path`; the task file must exist.
    pub fn load(path: &Path) -> Result<Self, ProfileError> {
        let bytes = std::fs::read(path).map_err(|source| ProfileError::Io { path: path.to_owned(), source })?;
        let file = path.display().to_string();
        let text = String::from_utf8(bytes.clone()).map_err(|e| ProfileError::Syntax { file: file.clone(), line: 1, column: 1, message: format!("not UTF-8: {e}") })?;
        let profile = StudyProfile::from_ron(&text, &file)?;
        let task = path.parent().unwrap_or(Path::new(".")).join(&profile.task);
        if !task.is_file() {
            return Err(ProfileError::Invalid { file, field: "task".into(), message: format!("{} is not a file", task.display()) });
        }
        Ok(Self { profile, file: path.to_owned(), hash: content_hash(&bytes), task })
    }
}

/// BLAKE3 of a profile's bytes, hex: what trial logs and study builds record.
pub fn content_hash(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}
