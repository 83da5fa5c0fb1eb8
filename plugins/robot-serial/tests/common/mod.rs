//! Shared helpers of the integration tests.
#![allow(missing_docs)]
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::RobotModel;

pub fn scorbot() -> SerialRobot {
    load_robot("scorbot-er7", &repo_assets_root()).expect("preset loads")
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A configuration uniformly inside the joint ranges.
pub fn random_q(robot: &dyn RobotModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    robot
        .limits()
        .joints()
        .iter()
        .map(|l| rng.random_range(l.position_min..=l.position_max))
        .collect()
}

pub fn random_vec(n: usize, scale: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..=scale)).collect()
}

/// A robot with viscous friction and rotor inertia too, to exercise every term.
pub fn scorbot_with_everything() -> SerialRobot {
    let text = std::fs::read_to_string(repo_assets_root().join("robots/scorbot-er7/robot.ron")).expect("read");
    let mut file = rpar_robot_serial::dh::DhRobotFile::from_ron(&text, "robot.ron").expect("parse");
    for (i, j) in file.joints.iter_mut().enumerate() {
        j.dynamics.viscous_si = 0.3 + 0.1 * i as f64;
        j.dynamics.motor_inertia_kgm2 = 1e-6 * (1 + i) as f64;
        j.dynamics.gear_ratio = 60.0;
        j.dynamics.mass_kg += 0.2;
        j.dynamics.com_mm = [j.dynamics.com_mm[0] + 5.0, 7.0, j.dynamics.com_mm[2] - 3.0];
        if (1..=2).contains(&i) {
            j.dynamics.inertia_kgm2[3] = 0.0005; // Ixy
        }
    }
    file.tool = rpar_robot_serial::dh::PoseMmDeg { xyz_mm: [0.0, 0.0, 40.0], rpy_deg: [0.0, 0.0, 30.0] };
    SerialRobot::from_dh(file).expect("valid")
}

/// The shipped UR5 (`assets/robots/ur5/robot.urdf`, 6 revolute joints).
pub fn ur5() -> SerialRobot {
    load_robot("ur5", &repo_assets_root()).expect("ur5 loads")
}

/// The UR5 with a continuous last joint and damping and friction on every joint.
pub fn ur5_continuous_damped() -> SerialRobot {
    let mut text = std::fs::read_to_string(repo_assets_root().join("robots/ur5/robot.urdf")).expect("read");
    text = text.replacen("<joint name=\"wrist_3_joint\" type=\"revolute\">", "<joint name=\"wrist_3_joint\" type=\"continuous\">", 1);
    let mut k = 0;
    while let Some(at) = text.find("<dynamics damping=\"0.0\" friction=\"0.0\"/>") {
        k += 1;
        text.replace_range(at..at + "<dynamics damping=\"0.0\" friction=\"0.0\"/>".len(), &format!("<dynamics damping=\"{}\" friction=\"{}\"/>", 0.1 * k as f64, 0.5 + 0.2 * k as f64));
    }
    assert_eq!(k, 6, "six joints with <dynamics>");
    let chain = rpar_robot_serial::urdf::parse_urdf(&text, "ur5-continuous", None).expect("parses");
    SerialRobot::from_chain(chain, rpar_robot_serial::ModelSource::Code).expect("valid")
}

/// The Panda-like test arm's URDF text (`tests/data/panda-like.urdf`), meshes stripped.
pub fn panda_like_text() -> String {
    let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/panda-like.urdf")).expect("read");
    text.lines().filter(|l| !l.contains("<mesh ")).collect::<Vec<_>>().join("\n")
}

/// The Panda-like arm planned to `panda_hand_tcp`, fingers locked at `finger` (m).
pub fn panda_like(finger: f64) -> SerialRobot {
    let options = rpar_robot_serial::urdf::UrdfOptions {
        tip: Some("panda_hand_tcp".into()),
        locks: vec![("panda_finger_joint1".into(), finger)],
        ..Default::default()
    };
    let chain = rpar_robot_serial::urdf::parse_urdf_with(&panda_like_text(), "panda-like", None, &options).expect("parses");
    SerialRobot::from_chain(chain, rpar_robot_serial::ModelSource::Code).expect("valid")
}
