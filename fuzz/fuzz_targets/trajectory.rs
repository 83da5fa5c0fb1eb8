//! Trajectory files of `rpar export` (the optimiser's JSON or a time-sampled
//! JSON), resampled at 10 ms.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = rpar_pipeline::command::load_trajectory(text, "fuzz.json", 0.01) {
        assert!(s.q().as_slice().iter().chain(s.qd().as_slice()).all(|v| v.is_finite()));
    }
});
