//! `rpar robot info|fk|ik|dynamics`: inspect and script a robot model.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rpar_pipeline::robot_report::dynamics_report;
use rpar_sdk::frame::RawPose;
use rpar_sdk::{Frame, Pose, ProviderKind, Registry};
use serde::Serialize;

/// `rpar robot …`.
#[derive(Args, Debug, Clone)]
pub struct RobotArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: RobotCommand,
    /// Option of the robot provider, `KEY=VALUE` (repeatable).
    #[arg(long = "option", value_name = "KEY=VALUE", global = true)]
    pub options: Vec<String>,
    /// URDF trees: the link the planned chain ends at (option `tip`).
    #[arg(long, value_name = "LINK", global = true)]
    pub tip: Option<String>,
    /// Hold a joint at a value instead of planning it, rad or m (option `lock`; repeatable).
    #[arg(long = "lock", value_name = "JOINT=VALUE", global = true, allow_hyphen_values = true)]
    pub locks: Vec<String>,
    /// A ROS package's folder for `package://NAME/…` meshes (option `packages`; repeatable).
    #[arg(long = "package", value_name = "NAME=DIR", global = true)]
    pub packages: Vec<String>,
}

impl RobotArgs {
    /// `--option`s with `--tip`, `--lock` and `--package` folded in as the
    /// robot options `tip`, `lock` and `packages`.
    fn config(&self) -> Result<rpar_sdk::ProviderConfig, String> {
        let mut config = crate::resolve::options_for(&self.options, ProviderKind::Robot, ProviderKind::Robot)?;
        if let Some(tip) = &self.tip {
            config = config.with("tip", tip);
        }
        for (key, values) in [("lock", &self.locks), ("packages", &self.packages)] {
            if values.is_empty() {
                continue;
            }
            let joined = config.get(key).into_iter().map(str::to_owned).chain(values.iter().cloned()).collect::<Vec<_>>().join(";");
            config = config.with(key, &joined);
        }
        Ok(config)
    }
}

/// Robot subcommands. ROBOT is a robot provider id (`robot/scorbot-er7`),
/// the name of a registered robot (`scorbot-er7`) or a path to a
/// `robot.ron`, a `.urdf` or a robot folder (see [`crate::resolve`]).
#[derive(Subcommand, Debug, Clone)]
pub enum RobotCommand {
    /// Joints, limits, dynamics parameters and home pose, as JSON.
    Info {
        /// Preset id or file.
        robot: String,
    },
    /// Forward kinematics: every link frame, the flange and the end-effector in B, as JSON.
    Fk {
        /// Preset id or file.
        robot: String,
        /// Joint values (rad or m), comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, required = true)]
        q: Vec<f64>,
    },
    /// Inverse kinematics of an end-effector pose in B: every solution inside the joint ranges, nearest to the seed first.
    Ik {
        /// Preset id or file.
        robot: String,
        /// `x,y,z,qw,qx,qy,qz` (m, unit quaternion) or `x,y,z,roll,pitch,yaw` (m, rad, fixed-axis XYZ).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, required = true)]
        pose: Vec<f64>,
        /// Seed configuration (default: zero).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        seed: Option<Vec<f64>>,
    },
    /// τ, M and forward dynamics for states read from `[{"q":[…],"qd":[…],"qdd":[…]}, …]`.
    Dynamics {
        /// Preset id or file.
        robot: String,
        /// The states file (JSON).
        #[arg(long)]
        states: PathBuf,
    },
}

/// A pose as printed: translation (m) and quaternion `[w, x, y, z]`.
#[derive(Serialize)]
struct PoseJson {
    position: [f64; 3],
    quaternion: [f64; 4],
}

impl From<&Isometry3<f64>> for PoseJson {
    fn from(iso: &Isometry3<f64>) -> Self {
        let raw = RawPose::from(iso);
        Self {
            position: raw.translation,
            quaternion: raw.rotation_wxyz,
        }
    }
}

#[derive(Serialize)]
struct FkJson {
    links: Vec<PoseJson>,
    flange: PoseJson,
    end_effector: PoseJson,
}

#[derive(Serialize)]
struct IkJson {
    solutions: Vec<Vec<f64>>,
}

/// Runs a robot subcommand; the JSON result on success, a message on failure.
pub fn run(args: &RobotArgs, registry: &Registry) -> Result<String, String> {
    let config = args.config()?;
    let load = |spec: &str| crate::resolve::robot(registry, spec, config.clone());
    match &args.command {
        RobotCommand::Info { robot } => json(&load(robot)?.describe()),
        RobotCommand::Fk { robot, q } => {
            let model = load(robot)?;
            let poses = model.fk(q).map_err(|e| format!("fk: {e}"))?;
            json(&FkJson {
                links: poses.links.iter().map(PoseJson::from).collect(),
                flange: (&poses.flange).into(),
                end_effector: (&poses.end_effector).into(),
            })
        }
        RobotCommand::Ik { robot, pose, seed } => {
            let model = load(robot)?;
            let target = parse_pose(pose)?;
            let seed = seed.clone().unwrap_or_else(|| vec![0.0; model.dof()]);
            let solutions = model.ik(&target, &seed).map_err(|e| format!("ik: {e}"))?;
            json(&IkJson {
                solutions: solutions.iter().map(|q| q.iter().copied().collect()).collect(),
            })
        }
        RobotCommand::Dynamics { robot, states } => {
            let model = load(robot)?;
            let text = std::fs::read_to_string(states)
                .map_err(|e| format!("{}: {e}", states.display()))?;
            dynamics_report(&*model, &text).map_err(|e| format!("{}: {e}", states.display()))
        }
    }
}

/// `T_B_E` from 7 values (position, quaternion wxyz) or 6 (position, roll-pitch-yaw).
fn parse_pose(v: &[f64]) -> Result<Pose, String> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("--pose value {} is not finite", i + 1));
    }
    let rotation = match v.len() {
        7 => {
            let q = nalgebra::Quaternion::new(v[3], v[4], v[5], v[6]);
            if (q.norm() - 1.0).abs() > 1e-6 {
                return Err(format!("--pose quaternion has norm {:.6}, expected 1", q.norm()));
            }
            UnitQuaternion::new_normalize(q)
        }
        6 => UnitQuaternion::from_euler_angles(v[3], v[4], v[5]),
        n => return Err(format!("--pose needs 6 or 7 values (x,y,z + rpy or quaternion), got {n}")),
    };
    Ok(Pose::new(
        Frame::Base,
        Frame::EndEffector,
        Isometry3::from_parts(Translation3::new(v[0], v[1], v[2]), rotation),
    ))
}

fn json<T: Serialize>(value: &T) -> Result<String, String> {
    serde_json::to_string_pretty(value).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_parse_in_both_forms() {
        let p = parse_pose(&[0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0]).expect("quaternion form");
        assert_eq!(p.parent, Frame::Base);
        assert!((p.translation().y - 0.2).abs() < 1e-15);
        let p = parse_pose(&[0.0, 0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2]).expect("rpy form");
        assert!((p.rotation().angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(parse_pose(&[0.0; 5]).unwrap_err().contains("6 or 7 values"));
        assert!(parse_pose(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0]).unwrap_err().contains("norm"));
        assert!(parse_pose(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap_err().contains("not finite"));
    }
}
