//! Simulating a 3 s trajectory at a 1 ms control period (target ≤ 5 ms).
#![allow(missing_docs, clippy::unwrap_used)]

#[path = "../tests/common/cosine_move.rs"]
mod cosine_move;

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_pipeline::simulate::{ControlLaw, Integrator, SimConfig, simulate};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};

fn bench(c: &mut Criterion) {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let reference = cosine_move::reference();
    let limits = rpar_sdk::RobotModel::limits(&robot).clone();
    let cases = [
        ("sim_3s_1ms_euler", Integrator::SemiImplicitEuler, false),
        ("sim_3s_1ms_euler_cartesian", Integrator::SemiImplicitEuler, true),
        ("sim_3s_1ms_rk4", Integrator::Rk4, false),
        ("sim_3s_1ms_rk4_cartesian", Integrator::Rk4, true),
    ];
    for (name, integrator, cartesian_error) in cases {
        let config = SimConfig {
            control_period: 1e-3,
            max_substep: 1e-3,
            integrator,
            law: ControlLaw::Pd,
            cartesian_error,
            // m_u is still computed every step; the run just does not stop.
            halt_on_violation: false,
            ..SimConfig::for_robot(&robot)
        };
        let r = simulate(&robot, &reference, &limits, &config).unwrap();
        assert_eq!(r.steps(), 3001, "{name}");
        c.bench_function(name, |b| b.iter(|| simulate(&robot, std::hint::black_box(&reference), &limits, &config).unwrap()));
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
