//! Library functions behind `rpar robot info|fk|ik|dynamics`.

use std::path::{Path, PathBuf};

use rpar_sdk::{RobotError, RobotModel};
use serde::{Deserialize, Serialize};

use crate::chain::JointKind;
use crate::error::ModelError;
use crate::model::{ModelSource, SerialRobot};

/// Ids of the presets shipped in `assets/robots/` (folders with a `robot.ron`).
pub fn preset_ids(assets_root: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(assets_root.join("robots"))
        .map(|rd| {
            rd.filter_map(Result::ok)
                .filter(|e| e.path().join("robot.ron").is_file())
                .filter_map(|e| e.file_name().into_string().ok())
                .collect()
        })
        .unwrap_or_default();
    ids.sort();
    ids
}

/// The file `spec` names: a `.ron`/`.urdf` path, a robot folder (its
/// `robot.ron`, else `robot.urdf`), or a preset id under `assets_root/robots/`.
pub fn resolve_robot_spec(spec: &str, assets_root: &Path) -> Result<PathBuf, ModelError> {
    let p = Path::new(spec);
    let folder_file = |d: &Path| [d.join("robot.ron"), d.join("robot.urdf")].into_iter().find(|f| f.is_file());
    if p.is_file() {
        return Ok(p.to_owned());
    }
    if p.is_dir()
        && let Some(f) = folder_file(p)
    {
        return Ok(f);
    }
    let preset = assets_root.join("robots").join(spec);
    let id_ok = !spec.is_empty() && spec.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b)) && spec != "." && spec != "..";
    if id_ok
        && let Some(f) = folder_file(&preset)
    {
        return Ok(f);
    }
    Err(ModelError::UnknownRobot { spec: spec.to_owned(), known: preset_ids(assets_root).join(", ") })
}

/// Loads a robot from a preset id (`scorbot-er7`) or a path to a `robot.ron`,
/// a `.urdf` or a robot folder.
pub fn load_robot(spec: &str, assets_root: &Path) -> Result<SerialRobot, ModelError> {
    let path = resolve_robot_spec(spec, assets_root)?;
    let is_urdf = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if is_urdf { SerialRobot::load_urdf(&path) } else { SerialRobot::load_ron(&path) }
}

/// One joint in [`RobotInfo`] (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// `revolute` or `prismatic`.
    pub kind: String,
    /// Position range (rad or m).
    pub range: [f64; 2],
    /// Velocity bound.
    pub velocity_max: f64,
    /// Torque bounds `[min, max]`.
    pub torque: [f64; 2],
    /// Coulomb friction.
    pub coulomb: f64,
    /// Viscous friction.
    pub viscous: f64,
    /// Reflected rotor inertia `I_m r²`.
    pub rotor_inertia: f64,
    /// Mass of the link this joint moves (kg).
    pub link_mass: f64,
}

/// What `rpar robot info` prints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// Model name.
    pub name: String,
    /// `dh` (robot.ron), `urdf` or `code`.
    pub source: String,
    /// The file, if any.
    pub file: Option<PathBuf>,
    /// Number of joints.
    pub dof: usize,
    /// Joints.
    pub joints: Vec<JointInfo>,
    /// Gravity in B (m/s²).
    pub gravity: [f64; 3],
    /// Closed-form IK available (else damped least squares).
    pub analytic_ik: bool,
    /// `T_B_E` at q = 0: translation (m) and quaternion `[w, x, y, z]`.
    pub home_end_effector: ([f64; 3], [f64; 4]),
    /// Number of collision/display shapes.
    pub shapes: usize,
}

impl RobotInfo {
    /// Summarises a robot.
    pub fn of(robot: &SerialRobot, file: Option<PathBuf>) -> Self {
        let c = robot.chain();
        let joints = c
            .elements
            .iter()
            .zip(c.limits.joints())
            .map(|(e, l)| JointInfo {
                name: e.name.clone(),
                kind: match e.kind {
                    JointKind::Revolute => "revolute",
                    JointKind::Prismatic => "prismatic",
                }
                .to_owned(),
                range: [l.position_min, l.position_max],
                velocity_max: l.velocity_max,
                torque: [l.torque_min, l.torque_max],
                coulomb: e.friction.coulomb,
                viscous: e.friction.viscous,
                rotor_inertia: e.rotor_inertia,
                link_mass: e.inertia.mass,
            })
            .collect();
        let home = crate::kinematics::end_effector(c, &vec![0.0; c.dof()]);
        let t = home.translation.vector;
        let q = home.rotation.quaternion();
        Self {
            name: c.name.clone(),
            source: match robot.source() {
                ModelSource::Dh(_) => "dh",
                ModelSource::Urdf(_) => "urdf",
                ModelSource::Code => "code",
            }
            .to_owned(),
            file,
            dof: c.dof(),
            joints,
            gravity: [c.gravity.x, c.gravity.y, c.gravity.z],
            analytic_ik: robot.five_dof_arm().is_some(),
            home_end_effector: ([t.x, t.y, t.z], [q.w, q.i, q.j, q.k]),
            shapes: c.geometry.len(),
        }
    }
}

/// One input state of [`dynamics_report`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicsState {
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Joint accelerations.
    pub qdd: Vec<f64>,
}

/// One output row of [`dynamics_report`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicsRow {
    /// τ = RNE(q, q̇, q̈) with gravity and friction.
    pub tau: Vec<f64>,
    /// M(q), row-major.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// Forward dynamics of τ: should reproduce q̈.
    pub qdd_fd: Vec<f64>,
}

/// Why a dynamics report failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The input is not `[{"q":[…],"qd":[…],"qdd":[…]}, …]`.
    #[error("states JSON, line {line} column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json reported.
        message: String,
    },
    /// The robot rejected state `index`.
    #[error("state {index}: {source}")]
    Robot {
        /// 0-based state index.
        index: usize,
        /// The robot's error.
        source: RobotError,
    },
}

/// Evaluates τ, M and forward dynamics for each state: input
/// `[{"q":[…],"qd":[…],"qdd":[…]}, …]`, output (pretty JSON)
/// `[{"tau":[…], "M":[[…]], "qdd_fd":[…]}, …]`.
pub fn dynamics_report(model: &dyn RobotModel, states_json: &str) -> Result<String, ReportError> {
    let states: Vec<DynamicsState> = serde_json::from_str(states_json).map_err(|e| ReportError::Json {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let rows = dynamics_rows(model, &states)?;
    serde_json::to_string_pretty(&rows).map_err(|e| ReportError::Json { line: 0, column: 0, message: e.to_string() })
}

/// The rows of [`dynamics_report`] as data.
pub fn dynamics_rows(model: &dyn RobotModel, states: &[DynamicsState]) -> Result<Vec<DynamicsRow>, ReportError> {
    states
        .iter()
        .enumerate()
        .map(|(index, s)| {
            let wrap = |source| ReportError::Robot { index, source };
            let tau = model.inverse_dynamics(&s.q, &s.qd, &s.qdd).map_err(wrap)?;
            let m = model.mass_matrix(&s.q).map_err(wrap)?;
            let qdd_fd = model.forward_dynamics(&s.q, &s.qd, tau.as_slice()).map_err(wrap)?;
            Ok(DynamicsRow {
                tau: tau.iter().copied().collect(),
                m: (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect(),
                qdd_fd: qdd_fd.iter().copied().collect(),
            })
        })
        .collect()
}
