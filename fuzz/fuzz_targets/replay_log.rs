//! Probe replay logs of the virtual tracker.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(log) = rpar_tracker_virtual::log::PoseLog::parse(text, std::path::Path::new("fuzz.json")) {
        assert!(log.records.iter().all(|r| r.t.is_finite() && r.position.iter().chain(&r.quaternion).all(|v| v.is_finite())));
    }
});
