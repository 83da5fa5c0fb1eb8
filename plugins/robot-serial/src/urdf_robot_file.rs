//! A robot folder's `robot.ron` that points at a URDF and adds what URDF
//! cannot say: the tip, locked joints, ROS package folders, rotor inertia
//! and controller gains.
//!
//! ```ron
//! UrdfRobot(
//!     urdf: "robot.urdf",                 // relative to this file's folder
//!     tip: Some("tool0"),                 // the planned chain's last link
//!     locks: {"finger_joint": 0.02},      // joints held instead of planned (rad or m)
//!     packages: {"my_description": "."},  // package://NAME/… roots, relative to this folder
//!     rotor_inertia_kgm2: [0.1, 0.1, 0.1, 0.02, 0.02, 0.02], // I_m r² per planned joint
//!     controller: Some(ControllerGains(kp: [..], kd: [..])),
//! )
//! ```
//!
//! A D-H `robot.ron` starts with `DhRobotFile(`; this one with `UrdfRobot(`.
//! Provider options (`tip`, `lock`, `packages`) override the file's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::ModelError;
use crate::urdf::UrdfOptions;

/// The `UrdfRobot(…)` file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename = "UrdfRobot", deny_unknown_fields)]
pub struct UrdfRobotFile {
    /// The URDF, relative to the file's folder.
    pub urdf: PathBuf,
    /// The link the planned chain ends at.
    #[serde(default)]
    pub tip: Option<String>,
    /// Joints held at a value (rad or m).
    #[serde(default)]
    pub locks: BTreeMap<String, f64>,
    /// ROS package roots, relative to the file's folder.
    #[serde(default)]
    pub packages: BTreeMap<String, PathBuf>,
    /// Reflected rotor inertia `I_m r²` per planned joint (kg·m²); empty: none.
    #[serde(default)]
    pub rotor_inertia_kgm2: Vec<f64>,
    /// Suggested controller gains for simulation, one per planned joint.
    #[serde(default)]
    pub controller: Option<rpar_sdk::ControllerGains>,
}

/// Whether `text` (a `robot.ron`) is a `UrdfRobot(…)` rather than a D-H file:
/// its first token after comments and blanks.
pub fn is_urdf_robot(text: &str) -> bool {
    let mut rest = text;
    loop {
        rest = rest.trim_start();
        if let Some(after) = rest.strip_prefix("//") {
            rest = after.split_once('\n').map_or("", |(_, r)| r);
        } else if let Some(after) = rest.strip_prefix("/*") {
            rest = after.split_once("*/").map_or("", |(_, r)| r);
        } else {
            return rest.starts_with("UrdfRobot");
        }
    }
}

impl UrdfRobotFile {
    /// Parses the file's text (`file` names it in errors).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, ModelError> {
        ron::from_str::<Self>(text).map_err(|e| ModelError::Ron { file: file.to_owned(), line: e.span.start.line, column: e.span.start.col, message: e.code.to_string() })
    }

    /// The URDF path and the load options: the file's, with `overrides`
    /// (provider options) taking precedence. `folder` is the file's folder.
    pub fn options(&self, folder: &Path, overrides: &UrdfOptions) -> (PathBuf, UrdfOptions) {
        let mut packages: Vec<(String, PathBuf)> = overrides.packages.clone();
        packages.extend(self.packages.iter().filter(|(n, _)| !overrides.packages.iter().any(|(o, _)| o == *n)).map(|(n, d)| (n.clone(), folder.join(d))));
        let mut locks = overrides.locks.clone();
        locks.extend(self.locks.iter().filter(|(j, _)| !overrides.locks.iter().any(|(o, _)| o == *j)).map(|(j, v)| (j.clone(), *v)));
        let options = UrdfOptions { packages, tip: overrides.tip.clone().or_else(|| self.tip.clone()), locks };
        (folder.join(&self.urdf), options)
    }
}
