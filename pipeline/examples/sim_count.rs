//! Runs the `simulate` bench's RK4 case N times (default 1), for callgrind
//! instruction counts: `sim_count 3` minus `sim_count 1`, halved, is one run.
#![allow(missing_docs, clippy::unwrap_used)]
use rpar_pipeline::simulate::{ControlLaw, Integrator, SimConfig, simulate};
use rpar_pipeline::TimeSampled;
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::JointTable;

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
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
    let reference = TimeSampled::new(period, q, qd, qdd).unwrap();
    let limits = rpar_sdk::RobotModel::limits(&robot).clone();
    let config = SimConfig { control_period: 1e-3, max_substep: 1e-3, integrator: Integrator::Rk4, law: ControlLaw::Pd, cartesian_error: false, halt_on_violation: false, ..SimConfig::for_robot(&robot) };
    let mut s = 0.0;
    for _ in 0..runs {
        s += simulate(&robot, std::hint::black_box(&reference), &limits, &config).unwrap().q.as_slice()[100];
    }
    println!("{s}");
}
