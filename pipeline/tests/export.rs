//! The generic exporters (golden files) and the `rpar export` library entry.
//!
//! Regenerate the golden files with `RPAR_REGENERATE=1 cargo test -p rpar-pipeline --test export`.
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use std::path::PathBuf;

use common::{HALF_PI, scorbot};
use rpar_pipeline::command::{ExportMeta, export_file, export_samples, load_trajectory};
use rpar_pipeline::{ExportCommandError, TimeSampled};
use rpar_sdk::{ExportError, JointTable, Trajectory};

fn golden(name: &str, text: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name);
    if std::env::var_os("RPAR_REGENERATE").is_some() {
        std::fs::write(&path, text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(text, want, "{name} differs from its golden file (RPAR_REGENERATE=1 to update)");
}

fn meta() -> ExportMeta {
    ExportMeta { kappa_tau: Some(0.631), kappa_v: Some(2.51), date: Some("2012-06-01".into()), allow_placeholder_calibration: true }
}

fn samples() -> TimeSampled {
    let count = 6;
    let (mut q, mut qd) = (JointTable::zeros(count, 5), JointTable::zeros(count, 5));
    for k in 0..count {
        let u = k as f64 / (count - 1) as f64;
        for j in 0..5 {
            q.row_mut(k)[j] = if j == 1 { -HALF_PI + 0.1 * u } else { 0.2 * u * j as f64 };
            qd.row_mut(k)[j] = 0.1 * j as f64;
        }
    }
    TimeSampled::new(0.1, q, qd, JointTable::zeros(count, 5)).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-pipeline-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn export(format: &str, s: &TimeSampled) -> Result<String, ExportCommandError> {
    let mut buf = Vec::new();
    export_samples(&scorbot(), s, format, &meta(), &mut buf)?;
    Ok(String::from_utf8(buf).unwrap())
}

#[test]
fn csv_and_json_golden_files() {
    let s = samples();
    golden("scorbot.csv", &export("csv", &s).unwrap());
    golden("scorbot.json", &export("json", &s).unwrap());
}

#[test]
fn the_json_file_reads_back_to_the_same_samples() {
    let s = samples();
    let text = export("json", &s).unwrap();
    let back = load_trajectory(&text, "t.json", 0.1).unwrap();
    // serde_json's default float parser may be off by one ulp.
    let close = |a: &JointTable, b: &JointTable| a.as_slice().iter().zip(b.as_slice()).all(|(x, y)| (x - y).abs() <= 1e-15 * x.abs().max(1.0));
    assert!(close(back.q(), s.q()) && close(back.qd(), s.qd()));
    // At another period it is resampled (Hermite in time) and keeps the end points.
    let fine = load_trajectory(&text, "t.json", 0.05).unwrap();
    assert_eq!(fine.len(), 11);
    assert!(fine.q().row(10).iter().zip(s.q().row(5)).all(|(x, y)| (x - y).abs() < 1e-14));
}

fn trajectory_file(shoulder_end: f64) -> Trajectory {
    // Three grid points, as the optimiser writes them.
    let q = JointTable::from_rows(&[[0.0, -HALF_PI, 0.0, 0.0, 0.0], [0.1, -HALF_PI + 0.05, 0.1, 0.0, 0.0], [0.2, shoulder_end, 0.2, 0.0, 0.0]]).unwrap();
    let qd = JointTable::from_rows(&[[0.0; 5], [0.4, 0.2, 0.4, 0.0, 0.0], [0.0; 5]]).unwrap();
    Trajectory { s: vec![0.0, 0.5, 1.0], b: vec![0.0, 1.0, 0.0], t: vec![0.0, 0.25, 0.5], q, qd, duration: 0.5, ..Trajectory::default() }
}

#[test]
fn export_file_writes_acl_from_an_optimiser_trajectory_file() {
    let dir = scratch("acl");
    let input = dir.join("traj.json");
    std::fs::write(&input, serde_json::to_string(&trajectory_file(-HALF_PI + 0.1)).unwrap()).unwrap();
    let out = dir.join("prog.acl");
    let summary = export_file(&scorbot(), &input, "acl", 0.01, &meta(), &out).unwrap();
    assert_eq!((summary.samples, summary.format.as_str()), (51, "acl"));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("* ACL program"), "{}", &text[..80]);
    assert!(text.contains("DIMP TRJ[51]") && text.contains("MOVES TRJ 1 51 50") && text.contains("* kappa_tau: 0.631, kappa_v: 2.51"));
    // Without the explicit allowance the shipped placeholder calibration is refused and nothing is written.
    let refused = dir.join("refused.acl");
    let strict = ExportMeta { allow_placeholder_calibration: false, ..meta() };
    match export_file(&scorbot(), &input, "acl", 0.01, &strict, &refused) {
        Err(ExportCommandError::Export { source: ExportError::PlaceholderCalibration { format, .. }, .. }) => assert_eq!(format, "acl"),
        other => panic!("expected the placeholder refusal, got {:?}", other.map(|s| s.bytes)),
    }
    assert!(!refused.exists());
}

#[test]
fn out_of_range_leaves_no_file_and_unknown_formats_list_the_available_ones() {
    let dir = scratch("range");
    let input = dir.join("traj.json");
    // The shoulder ends at +0.9 rad, outside [−130°, 35°].
    std::fs::write(&input, serde_json::to_string(&trajectory_file(0.9)).unwrap()).unwrap();
    for format in ["acl", "csv", "json", "krl", "rapid"] {
        let out = dir.join(format!("prog.{format}"));
        let err = export_file(&scorbot(), &input, format, 0.01, &meta(), &out).unwrap_err();
        assert!(matches!(err, ExportCommandError::Export { source: ExportError::OutOfRange { joint: 1, .. }, .. }), "{format}: {err}");
        assert!(!out.exists(), "{format}: a file was written");
    }
    let err = export_file(&scorbot(), &input, "gcode", 0.01, &meta(), &dir.join("x")).unwrap_err();
    assert_eq!(err.to_string(), "no exporter \"gcode\" for robot scorbot-er7 (available: acl, krl, rapid, csv, json)");
    // A malformed file names the location.
    let err = load_trajectory("{\n  \"t\": [0, 1],\n  \"q\": 3\n}", "bad.json", 0.01).unwrap_err();
    assert!(err.to_string().starts_with("bad.json:"), "{err}");
}
