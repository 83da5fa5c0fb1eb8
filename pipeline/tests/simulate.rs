//! Simulation behaviour: holding, halts that name joint, limit and time,
//! saturation without halting, and the model-based laws.
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use common::cosine_move::cosine_move;
use common::{HALF_PI, scorbot};
use rpar_pipeline::simulate::{ControlLaw, Gains, Integrator, SimConfig, simulate};
use rpar_pipeline::{SimError, TimeSampled};
use rpar_sdk::error::Constraint;
use rpar_sdk::{JointLimit, JointTable, Limits, RobotModel};

const UP: [f64; 5] = [0.0, -HALF_PI, 0.0, 0.0, 0.0];

#[test]
fn a_reference_jump_halts_at_once_naming_joint_limit_and_time() {
    let robot = scorbot();
    let mut target = UP;
    target[2] = 0.3; // the elbow is 0.3 rad behind: Kp·e = 15 N·m > 10 N·m
    let rows = vec![target; 20];
    let reference = TimeSampled::new(0.01, JointTable::from_rows(&rows).unwrap(), JointTable::zeros(20, 5), JointTable::zeros(20, 5)).unwrap();
    // Start away from the reference: replace sample 0's q by the upright pose.
    let mut q = reference.q().clone();
    q.row_mut(0).copy_from_slice(&UP);
    let reference = TimeSampled::new(0.01, q, reference.qd().clone(), reference.qdd().clone()).unwrap();
    let r = simulate(&robot, &reference, robot.limits(), &SimConfig::for_robot(&robot)).unwrap();
    // Sample 0 starts on the reference (upright); sample 1 jumps.
    let halt = r.halt.clone().expect("halt");
    assert_eq!((halt.step, halt.joint, halt.constraint), (1, 2, Constraint::Torque));
    assert!((halt.time - 0.01).abs() < 1e-12);
    assert!(halt.value > 10.0 && halt.bound == 10.0 && halt.mu > 1.0);
    assert_eq!(r.steps(), 2, "the report stops at the halt");
    assert!(halt.to_string().contains("joint 3 torque"), "{halt}");
}

#[test]
fn velocity_limit_halts_too_and_saturation_keeps_running_without_halt() {
    let robot = scorbot();
    let mut b = UP;
    b[0] = 1.0;
    let reference = cosine_move(UP, b, 1.0, 0.001);
    let slow: Vec<JointLimit> = robot.limits().joints().iter().map(|l| JointLimit { velocity_max: 0.5, ..*l }).collect();
    let slow = Limits::new(slow).unwrap();
    let config = SimConfig { law: ControlLaw::PdGravity, ..SimConfig::for_robot(&robot) };
    let r = simulate(&robot, &reference, &slow, &config).unwrap();
    let halt = r.halt.expect("velocity halt");
    assert_eq!((halt.joint, halt.constraint), (0, Constraint::Velocity));
    assert!(halt.value > 0.5 && halt.time > 0.1 && halt.time < 0.8, "{halt}");
    // Without halting: runs to the end, m_u > 1 recorded, torques saturated in the plant.
    let config = SimConfig { halt_on_violation: false, ..config };
    let r = simulate(&robot, &reference, &slow, &config).unwrap();
    assert!(r.completed() && r.steps() == reference.len() && r.max_mu() > 1.0);
}

#[test]
fn gravity_feed_forward_and_computed_torque_track_better_than_pd() {
    let robot = scorbot();
    let mut b = UP;
    b[0] = 0.6;
    b[2] = 0.3;
    b[3] = 0.4;
    let reference = cosine_move(UP, b, 1.5, 0.001);
    let run = |law, gains: Gains| {
        let config = SimConfig { law, gains, ..SimConfig::for_robot(&robot) };
        simulate(&robot, &reference, robot.limits(), &config).unwrap()
    };
    let pd = run(ControlLaw::Pd, robot.default_gains().expect("the preset suggests gains"));
    let pdg = run(ControlLaw::PdGravityFriction, robot.default_gains().expect("the preset suggests gains"));
    let ct = run(ControlLaw::ComputedTorque, Gains { kp: vec![400.0; 5], kd: vec![40.0; 5] });
    for r in [&pd, &pdg, &ct] {
        assert!(r.completed(), "{:?}", r.halt);
    }
    let (e_pd, e_pdg, e_ct) = (pd.max_ee_deviation_mm(), pdg.max_ee_deviation_mm(), ct.max_ee_deviation_mm());
    println!("max EE deviation: PD {e_pd:.2} mm, PD+G+F {e_pdg:.2} mm, CT {e_ct:.3} mm");
    assert!(e_pdg < e_pd && e_ct < e_pdg, "PD {e_pd}, PD+G+F {e_pdg}, CT {e_ct}");
    assert!(e_ct < 2.5, "CT {e_ct} mm (Coulomb friction is compensated from the reference velocity, which is 0 at the start)");
    // The most loaded link is reported at every step.
    assert_eq!(pd.mu_joint.len(), pd.steps());
}

#[test]
fn thesis_base_gains_are_unstable_at_a_10_ms_period_with_the_arm_upright() {
    // Kd = 100 on M11 ≈ 0.2 kg·m²: Kd·T/M11 ≈ 5 > 2 for T = 10 ms, so the
    // discrete PD rings on the base joint even when holding still; at 1 ms it holds.
    let robot = scorbot();
    let config = SimConfig { law: ControlLaw::PdGravity, ..SimConfig::for_robot(&robot) };
    let mut b = UP;
    b[0] = 0.01;
    let r = simulate(&robot, &cosine_move(UP, b, 0.5, 0.01), robot.limits(), &config).unwrap();
    assert!(matches!(&r.halt, Some(h) if h.joint == 0), "{:?}", r.halt);
    let r = simulate(&robot, &cosine_move(UP, b, 0.5, 0.001), robot.limits(), &config).unwrap();
    assert!(r.completed());
}

#[test]
fn mismatched_inputs_are_errors_not_panics() {
    let robot = scorbot();
    let reference = cosine_move(UP, UP, 0.1, 0.001);
    let config = SimConfig { gains: Gains { kp: vec![1.0; 3], kd: vec![1.0; 3] }, ..SimConfig::for_robot(&robot) };
    assert!(matches!(simulate(&robot, &reference, robot.limits(), &config), Err(SimError::DofMismatch { what: "kp", .. })));
    let config = SimConfig { max_substep: 0.0, ..SimConfig::for_robot(&robot) };
    assert!(matches!(simulate(&robot, &reference, robot.limits(), &config), Err(SimError::InvalidConfig { .. })));
    let config = SimConfig { integrator: Integrator::SemiImplicitEuler, ..SimConfig::for_robot(&robot) };
    assert!(simulate(&robot, &reference, robot.limits(), &config).unwrap().completed());
}
