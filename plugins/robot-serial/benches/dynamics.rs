//! Criterion benchmarks of the dynamics and IK hot paths (Scorbot ER-VII, UR5, Panda-like arm).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::{DynamicsTerms, RobotModel};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let r = load_robot("scorbot-er7", &repo_assets_root()).expect("preset");
    let q = [0.3, -0.5, 0.8, 0.4, 0.1];
    let qd = [0.2, -0.1, 0.3, 0.5, -0.4];
    let qdd = [1.0, -0.5, 0.7, 0.2, 0.3];
    let mut tau = [0.0; 5];
    c.bench_function("scorbot_rnea", |b| {
        b.iter(|| r.rnea(black_box(&q), black_box(&qd), black_box(&qdd), DynamicsTerms::ALL, &mut tau))
    });
    let (mut m, mut cc, mut g, mut v) = ([0.0; 5], [0.0; 5], [0.0; 5], [0.0; 5]);
    c.bench_function("scorbot_path_dynamics_mcgv", |b| {
        b.iter(|| r.path_dynamics_into(black_box(&q), black_box(&qd), black_box(&qdd), &mut m, &mut cc, &mut g, &mut v))
    });
    c.bench_function("scorbot_mass_matrix_crba", |b| b.iter(|| r.mass_matrix_array(black_box(&q))));
    c.bench_function("scorbot_forward_dynamics", |b| b.iter(|| r.forward_dynamics(black_box(&q), black_box(&qd), black_box(&qdd))));
    let mut out = [0.0; 5];
    c.bench_function("scorbot_forward_dynamics_aba_into", |b| {
        b.iter(|| r.forward_dynamics_into(black_box(&q), black_box(&qd), black_box(&qdd), &mut out))
    });
    // The previous forward dynamics: RNE bias + CRBA + Cholesky.
    let fc = rpar_robot_serial::rnea::FastChain::new(r.chain());
    c.bench_function("scorbot_forward_dynamics_crba_cholesky", |b| {
        b.iter(|| {
            let mut bias = [0.0; 5];
            rpar_robot_serial::rnea::rnea(&fc, black_box(&q), black_box(&qd), &[0.0; 5], true, true, &mut bias);
            for i in 0..5 {
                bias[i] = qdd[i] - bias[i];
            }
            let mut m = [[0.0; rpar_robot_serial::MAX_DOF]; rpar_robot_serial::MAX_DOF];
            rpar_robot_serial::crba::mass_matrix(&fc, black_box(&q), &mut m);
            rpar_robot_serial::crba::cholesky_solve(&mut m, 5, &mut bias);
            bias
        })
    });
    let t = r.fk(&q).expect("fk").end_effector;
    let pose = rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, t);
    c.bench_function("scorbot_ik_analytic", |b| b.iter(|| r.ik(black_box(&pose), black_box(&q))));
    // Along a pick-and-place path: the tool pointing down (the pitch joints
    // sum to 0), seeded 0.01 rad off, as by the previous sample.
    let q_down = [0.3, -0.5, 0.8, -0.3, 0.1];
    let seed_down: Vec<f64> = q_down.iter().map(|v| v + 0.01).collect();
    let pose_down = rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, r.fk(&q_down).expect("fk").end_effector);
    c.bench_function("scorbot_ik_analytic_tool_down", |b| b.iter(|| r.ik(black_box(&pose_down), black_box(&seed_down))));
    c.bench_function("scorbot_ik_nearest_tool_down", |b| b.iter(|| r.ik_nearest(black_box(&pose_down), black_box(&seed_down))));
    // Numerical IK from a seed 0.05 rad off the generating configuration.
    let ur5 = load_robot("ur5", &repo_assets_root()).expect("ur5");
    let q6 = [0.4, -1.1, 1.3, -0.9, 1.2, 0.3];
    let seed6: Vec<f64> = q6.iter().enumerate().map(|(i, v)| v + if i % 2 == 0 { 0.05 } else { -0.05 }).collect();
    let pose6 = rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, ur5.fk(&q6).expect("fk").end_effector);
    c.bench_function("ur5_ik_numeric_nearby_seed", |b| b.iter(|| ur5.ik(black_box(&pose6), black_box(&seed6))));
    let panda_file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/panda-like.urdf");
    let text: String = std::fs::read_to_string(&panda_file).expect("panda-like").lines().filter(|l| !l.contains("<mesh ")).collect::<Vec<_>>().join("\n");
    let options = rpar_robot_serial::urdf::UrdfOptions { tip: Some("panda_hand_tcp".into()), ..Default::default() };
    let chain = rpar_robot_serial::urdf::parse_urdf_with(&text, "panda-like", None, &options).expect("parses");
    let panda = rpar_robot_serial::SerialRobot::from_chain(chain, rpar_robot_serial::ModelSource::Code).expect("valid");
    let q7 = [0.3, -0.4, 0.2, -1.8, 0.3, 1.6, 0.5];
    let seed7: Vec<f64> = q7.iter().enumerate().map(|(i, v)| v + if i % 2 == 0 { 0.05 } else { -0.05 }).collect();
    let pose7 = rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, panda.fk(&q7).expect("fk").end_effector);
    c.bench_function("panda_like_ik_numeric_nearby_seed", |b| b.iter(|| panda.ik(black_box(&pose7), black_box(&seed7))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
