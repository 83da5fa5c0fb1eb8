//! Study condition profiles (RON) and trial logs (JSON lines).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(p) = rpar_study::StudyProfile::from_ron(text, "fuzz.ron") {
        assert!(p.training_s.is_finite() && p.training_s >= 0.0);
    }
    let dir = std::env::temp_dir().join(format!("rpar-fuzz-study-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let file = dir.join("log.jsonl");
    if std::fs::write(&file, text).is_ok()
        && let Ok(log) = rpar_study::read_log(&file)
    {
        let _ = rpar_study::Trial::from_records(&log.records, &file);
    }
});
