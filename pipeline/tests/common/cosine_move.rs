//! A smooth rest-to-rest joint move, the reference of the simulation tests,
//! the `simulate` bench and `examples/sim_count.rs` (included by `#[path]`).
#![allow(dead_code)]

use rpar_pipeline::TimeSampled;
use rpar_sdk::JointTable;

/// A smooth rest-to-rest move from `a` to `b` in `duration` s, sampled at `period`.
pub fn cosine_move(a: [f64; 5], b: [f64; 5], duration: f64, period: f64) -> TimeSampled {
    let count = (duration / period).round() as usize + 1;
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
    TimeSampled::new(period, q, qd, qdd).expect("a valid sampled move")
}

/// The benchmarks' move: every Scorbot joint over 3 s, sampled at 1 ms.
pub fn reference() -> TimeSampled {
    let a = [0.0, -std::f64::consts::FRAC_PI_2, -0.3, 0.0, -0.4];
    let b = [0.8, -std::f64::consts::FRAC_PI_2 + 0.1, 0.3, 0.5, 0.4];
    cosine_move(a, b, 3.0, 1e-3)
}
