//! Loading robots by preset id or file, and their SDK description.

use std::path::{Path, PathBuf};

use rpar_sdk::{JointDescription, RobotDescription};

use crate::chain::JointKind;
use crate::error::ModelError;
use crate::model::{ModelSource, SerialRobot};
use crate::urdf::UrdfOptions;

/// Ids of the presets shipped in `assets/robots/` (folders with a `robot.ron` or a `robot.urdf`).
pub fn preset_ids(assets_root: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(assets_root.join("robots"))
        .map(|rd| {
            rd.filter_map(Result::ok)
                .filter(|e| e.path().join("robot.ron").is_file() || e.path().join("robot.urdf").is_file())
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
    load_robot_with(spec, assets_root, &UrdfOptions::default())
}

/// [`load_robot`] with URDF options: explicit ROS packages for `package://`
/// meshes (looked up before the environment), the tip link, locked joints.
/// A D-H `robot.ron` takes none of them.
pub fn load_robot_with(spec: &str, assets_root: &Path, options: &UrdfOptions) -> Result<SerialRobot, ModelError> {
    let path = resolve_robot_spec(spec, assets_root)?;
    let is_urdf = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if is_urdf {
        return SerialRobot::load_urdf_with(&path, options);
    }
    let text = std::fs::read_to_string(&path).map_err(|source| ModelError::Io { path: path.clone(), source })?;
    if crate::urdf_robot_file::is_urdf_robot(&text) {
        return SerialRobot::load_urdf_robot_file(&path, options);
    }
    if options.tip.is_some() || !options.locks.is_empty() {
        return Err(ModelError::invalid(path.display().to_string(), "`tip` and `lock` apply to URDF robots; a D-H robot.ron is one serial chain"));
    }
    SerialRobot::load_ron(&path)
}

/// The SDK description of a serial robot (what `rpar robot info` prints).
pub fn describe(robot: &SerialRobot) -> RobotDescription {
    let c = robot.chain();
    let joints = c
        .elements
        .iter()
        .zip(c.limits.joints())
        .map(|(e, l)| JointDescription {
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
            link_mass: Some(e.inertia.mass),
        })
        .collect();
    let home = crate::kinematics::end_effector(c, &vec![0.0; c.dof()]);
    let t = home.translation.vector;
    let q = home.rotation.quaternion();
    RobotDescription {
        name: c.name.clone(),
        source: match robot.source() {
            ModelSource::Dh(_) => "dh",
            ModelSource::Urdf(_) => "urdf",
            ModelSource::Code => "code",
        }
        .to_owned(),
        file: robot.file().map(Path::to_owned),
        dof: c.dof(),
        joints,
        gravity: [c.gravity.x, c.gravity.y, c.gravity.z],
        analytic_ik: robot.five_dof_arm().is_some(),
        home_end_effector: ([t.x, t.y, t.z], [q.w, q.i, q.j, q.k]),
        shapes: c.geometry.len(),
        visual_shapes: if c.visuals.is_empty() { c.geometry.len() } else { c.visuals.len() },
        warnings: c.warnings.clone(),
    }
}
