//! Joint path JSON (`rpar topp`): parsed, then solved by the log-barrier
//! optimiser on the Scorbot; an accepted path gives a finite trajectory.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rpar_robot_serial::SerialRobot;
use rpar_sdk::{JointPath, Optimizer, OptimizerParams, RobotModel};

fn robot() -> &'static SerialRobot {
    static R: OnceLock<SerialRobot> = OnceLock::new();
    R.get_or_init(|| rpar_robot_serial::load_robot("scorbot-er7", &rpar_pipeline::plan::repo_assets_root()).expect("preset"))
}

fuzz_target!(|data: &[u8]| {
    let Ok(jp) = serde_json::from_slice::<JointPath>(data) else { return };
    if jp.q().rows() > 2000 {
        return;
    }
    let r = robot();
    if let Ok(t) = rpar_optim_logbarrier::LogBarrierOptimizer.optimize(r, &jp, r.limits(), &OptimizerParams::default()) {
        assert!(t.duration.is_finite() && t.duration > 0.0 && t.b.iter().all(|b| b.is_finite()));
    }
});
