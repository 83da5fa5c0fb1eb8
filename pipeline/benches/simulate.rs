//! Simulating a 3 s trajectory at a 1 ms control period (target ≤ 5 ms).
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_pipeline::simulate::{ControlLaw, Integrator, SimConfig, simulate};
use rpar_pipeline::TimeSampled;
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::JointTable;

/// A rest-to-rest cosine move of every joint over 3 s, sampled at 1 ms.
fn reference() -> TimeSampled {
    let (period, duration) = (1e-3, 3.0);
    let count = 3001;
    let a = [0.0, -std::f64::consts::FRAC_PI_2, -0.3, 0.0, -0.4];
    let b = [0.8, -std::f64::consts::FRAC_PI_2 + 0.1, 0.3, 0.5, 0.4];
    let (mut q, mut qd, mut qdd) = (JointTable::zeros(count, 5), JointTable::zeros(count, 5), JointTable::zeros(count, 5));
    let w = std::f64::consts::PI / duration;
    for k in 0..count {
        let t = k as f64 * period;
        for j in 0..5 {
            let d = b[j] - a[j];
            q.row_mut(k)[j] = a[j] + d * 0.5 * (1.0 - (w * t).cos());
            qd.row_mut(k)[j] = d * 0.5 * w * (w * t).sin();
            qdd.row_mut(k)[j] = d * 0.5 * w * w * (w * t).cos();
        }
    }
    TimeSampled::new(period, q, qd, qdd).unwrap()
}

fn bench(c: &mut Criterion) {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let reference = reference();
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
