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
