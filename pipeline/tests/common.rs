//! Shared helpers of the pipeline tests.
#![allow(dead_code, missing_docs, clippy::unwrap_used)]

#[path = "common/cosine_move.rs"]
pub mod cosine_move;

use rpar_optim_logbarrier::joint_path_from_fns;
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::{JointLimit, JointPath, Limits, RobotModel};

pub const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

pub fn scorbot() -> SerialRobot {
    load_robot("scorbot-er7", &repo_assets_root()).expect("preset")
}

/// The preset with every friction coefficient set to zero (for energy tests).
pub fn scorbot_frictionless() -> SerialRobot {
    let path = repo_assets_root().join("robots/scorbot-er7/robot.ron");
    let text = std::fs::read_to_string(path).expect("read preset");
    let text = text.replace("coulomb_si: 1.0", "coulomb_si: 0.0");
    assert!(!text.contains("coulomb_si: 1.0"));
    SerialRobot::from_ron_str(&text, "frictionless.ron").expect("valid")
}

/// A torque-bound Scorbot path (the optimiser's test path): upper arm within
/// ±0.15 rad of vertical, elbow and wrist swinging, base turning.
pub fn torque_bound_path(n: usize) -> JointPath {
    let pi = std::f64::consts::PI;
    joint_path_from_fns(
        n,
        |s| [0.8 * s, -HALF_PI + 0.15 * (pi * s).sin(), -0.6 + 1.2 * s, 0.5 * s, -0.4 + 0.8 * s],
        |s| [0.8, 0.15 * pi * (pi * s).cos(), 1.2, 0.5, 0.8],
        |s| [0.0, -0.15 * pi * pi * (pi * s).sin(), 0.0, 0.0, 0.0],
    )
    .unwrap()
}

/// The preset's limits with the velocity bound raised to `vel` rad/s, so the
/// path is torque-bound rather than velocity-bound.
pub fn limits_with_velocity(robot: &dyn RobotModel, vel: f64) -> Limits {
    let j: Vec<JointLimit> = robot.limits().joints().iter().map(|l| JointLimit { velocity_max: vel, ..*l }).collect();
    Limits::new(j).unwrap()
}
