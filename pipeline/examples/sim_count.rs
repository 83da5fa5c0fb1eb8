//! Runs the `simulate` bench's RK4 case N times (default 1), for callgrind
//! instruction counts: `sim_count 3` minus `sim_count 1`, halved, is one run.
#![allow(missing_docs, clippy::unwrap_used)]

#[path = "../tests/common/cosine_move.rs"]
mod cosine_move;

use rpar_pipeline::simulate::{ControlLaw, Integrator, SimConfig, simulate};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let reference = cosine_move::reference();
    let limits = rpar_sdk::RobotModel::limits(&robot).clone();
    let config = SimConfig { control_period: 1e-3, max_substep: 1e-3, integrator: Integrator::Rk4, law: ControlLaw::Pd, cartesian_error: false, halt_on_violation: false, ..SimConfig::for_robot(&robot) };
    let mut s = 0.0;
    for _ in 0..runs {
        s += simulate(&robot, std::hint::black_box(&reference), &limits, &config).unwrap().q.as_slice()[100];
    }
    println!("{s}");
}
