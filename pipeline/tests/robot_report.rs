//! `rpar robot dynamics` on the Scorbot preset (moved from robot-serial).
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use common::scorbot;
use rpar_pipeline::robot_report::dynamics_report;

#[test]
fn dynamics_report_reproduces_accelerations_and_locates_bad_input() {
    let r = scorbot();
    let out = dynamics_report(&r, r#"[{"q":[0,0,0,0,0],"qd":[0.1,0,0,0,0],"qdd":[1,0,0,0,0]},{"q":[0.1,-0.5,0.7,0.2,0],"qd":[0,0,0,0,0],"qdd":[0,0,0,0,0]}]"#).expect("report");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let rows = v.as_array().expect("array");
    assert_eq!(rows.len(), 2);
    for (row, qdd) in rows.iter().zip([[1.0, 0.0, 0.0, 0.0, 0.0], [0.0; 5]]) {
        assert_eq!(row["M"].as_array().expect("M").len(), 5);
        for (a, b) in row["qdd_fd"].as_array().expect("qdd_fd").iter().zip(qdd) {
            assert!((a.as_f64().expect("number") - b).abs() < 1e-9);
        }
    }
    let e = dynamics_report(&r, "[{\"q\":[0]}").expect_err("bad json");
    assert!(e.to_string().contains("line 1"), "{e}");
    let e = dynamics_report(&r, r#"[{"q":[0],"qd":[0],"qdd":[0]}]"#).expect_err("bad dof");
    assert!(e.to_string().starts_with("state 0"), "{e}");
}

/// A two-joint URDF arm whose second (wrist) link carries no mass.
const MASSLESS_WRIST: &str = r#"<robot name="massless-wrist">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wrist"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
  <joint name="wrist" type="continuous"><parent link="upper"/><child link="wrist"/><origin xyz="0.4 0 0"/><axis xyz="1 0 0"/><limit effort="5" velocity="3"/></joint>
</robot>"#;

#[test]
fn massless_links_give_tau_and_m_and_forward_dynamics_says_why_not() {
    use rpar_sdk::prelude::*;
    let chain = rpar_robot_serial::urdf::parse_urdf(MASSLESS_WRIST, "massless.urdf", None).expect("a massless link is legal");
    let robot = rpar_robot_serial::SerialRobot::from_chain(chain, rpar_robot_serial::ModelSource::Code).expect("valid");
    let out = dynamics_report(&robot, r#"[{"q":[0.3,0.2],"qd":[0.5,1.0],"qdd":[1.0,-2.0]}]"#).expect("τ and M are defined");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let row = &v[0];
    // τ₁ = I q̈₁ + ∂V/∂q₁ (I about the shoulder: 0.02 + 2·0.2²; a turn about +y lowers the
    // link's centre, z = −0.2 sin q₁, so ∂V/∂q₁ = −m g 0.2 cos q₁); τ₂ = 0.
    let (inertia, dv) = (0.02 + 2.0 * 0.2 * 0.2, -2.0 * 9.81 * 0.2 * 0.3_f64.cos());
    let tau: Vec<f64> = row["tau"].as_array().expect("tau").iter().map(|x| x.as_f64().expect("number")).collect();
    assert!((tau[0] - (inertia * 1.0 + dv)).abs() < 1e-9 && tau[1].abs() < 1e-12, "{tau:?}");
    assert!((row["M"][0][0].as_f64().expect("M11") - inertia).abs() < 1e-12 && row["M"][1][1].as_f64().expect("M22").abs() < 1e-15);
    assert!(row["qdd_fd"].is_null(), "{row}");
    let why = row["qdd_fd_error"].as_str().expect("why");
    assert!(why.contains("joint 2 moves no inertia"), "{why}");
    // Simulation cannot run, and says which joint.
    let e = robot.forward_dynamics(&[0.3, 0.2], &[0.0, 0.0], &[0.0, 0.0]).expect_err("singular M");
    assert!(matches!(&e, rpar_sdk::RobotError::SingularMassMatrix { joints } if joints == &[1]), "{e}");
}
