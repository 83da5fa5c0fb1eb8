//! The controller-program exporters (ACL, URScript, KRL, RAPID): golden
//! files, the ACL read-back, and "out of range is an error, not a file".
//!
//! Regenerate the golden files with
//! `RPAR_REGENERATE=1 cargo test -p rpar-robot-serial --test exporters`.

mod common;

use std::path::PathBuf;

use common::scorbot;
use rpar_robot_serial::SerialRobot;
use rpar_robot_serial::export::{AclExporter, AclParams};
use rpar_sdk::{ExportError, ExportRequest, Exporter, JointTable, RobotModel};

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// A short, smooth move inside the ranges: q_j(t) = a_j + b_j (1 − cos(πt/T))/2.
fn samples(dof: usize, count: usize, period: f64) -> (JointTable, JointTable) {
    let total = (count - 1) as f64 * period;
    let (mut q, mut qd) = (JointTable::zeros(count, dof), JointTable::zeros(count, dof));
    for k in 0..count {
        let t = k as f64 * period;
        for j in 0..dof {
            let (a, b) = (if j == 1 { -1.4 } else { 0.1 * j as f64 }, 0.2 + 0.05 * j as f64);
            let w = std::f64::consts::PI / total;
            q.row_mut(k)[j] = a + b * 0.5 * (1.0 - (w * t).cos());
            qd.row_mut(k)[j] = b * 0.5 * w * (w * t).sin();
        }
    }
    (q, qd)
}

fn header() -> Vec<String> {
    vec!["kappa_tau: 0.631, kappa_v: 2.51".into(), "date: 2012-06-01".into()]
}

fn export(ex: &dyn Exporter, robot: &dyn RobotModel, q: &JointTable, qd: &JointTable, period: f64) -> Result<String, ExportError> {
    let header = header();
    let req = ExportRequest { robot: robot.name(), period, q, qd, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
    let mut buf = Vec::new();
    ex.export(&req, &mut buf)?;
    Ok(String::from_utf8(buf).expect("utf-8"))
}

fn check_golden(name: &str, text: &str) {
    let path = golden_dir().join(name);
    if std::env::var_os("RPAR_REGENERATE").is_some() {
        std::fs::create_dir_all(golden_dir()).expect("mkdir");
        std::fs::write(&path, text).expect("write golden");
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e} (regenerate with RPAR_REGENERATE=1)", path.display()));
    assert_eq!(text, want, "{name} differs from the golden file; regenerate with RPAR_REGENERATE=1 if the change is intended");
}

fn exporter(robot: &dyn RobotModel, format: &str) -> Box<dyn Exporter> {
    robot.exporters().into_iter().find(|e| e.format() == format).unwrap_or_else(|| panic!("{format} exporter"))
}

/// A 6-DOF D-H arm (UR5-like lengths) for the 6-joint languages.
fn six_dof() -> SerialRobot {
    let joint = |name: &str, d: f64, a: f64, alpha: f64| {
        format!(
            "DhJoint(name: \"{name}\", d_mm: {d}, a_mm: {a}, alpha_deg: {alpha}, \
             limits: DhLimits(range_deg_or_mm: (-360.0, 360.0), velocity_max_si: 3.14, effort_max_si: 150.0), \
             dynamics: DhDynamics(mass_kg: 1.0, inertia_kgm2: (0.01, 0.01, 0.01, 0.0, 0.0, 0.0)))"
        )
    };
    let joints = [
        joint("j1", 89.2, 0.0, 90.0),
        joint("j2", 0.0, -425.0, 0.0),
        joint("j3", 0.0, -392.0, 0.0),
        joint("j4", 109.3, 0.0, 90.0),
        joint("j5", 94.75, 0.0, -90.0),
        joint("j6", 82.5, 0.0, 0.0),
    ];
    let text = format!("DhRobotFile(name: \"six\", joints: [{}])", joints.join(", "));
    SerialRobot::from_ron_str(&text, "six.ron").expect("six-dof robot")
}

/// Parses the ACL program back: the `SETPV` counts per position, the vector
/// size of `DIMP` and the `MOVES` range and duration (hundredths of a second).
struct AclProgram {
    size: usize,
    counts: Vec<Vec<i64>>,
    moves: (usize, usize, i64),
}

fn parse_acl(text: &str) -> AclProgram {
    let mut size = 0;
    let mut counts: Vec<Vec<i64>> = Vec::new();
    let mut moves = None;
    let index = |tok: &str| -> usize {
        let open = tok.find('[').expect("[");
        tok[open + 1..tok.len() - 1].parse().expect("index")
    };
    for line in text.lines() {
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.first().copied() {
            Some("*") | None => {}
            Some("DIMP") => {
                size = index(toks[1]);
                counts = vec![Vec::new(); size];
            }
            Some("HERE") => assert!(index(toks[1]) <= size),
            Some("SETPV") => {
                let k = index(toks[1]);
                let axis: usize = toks[2].parse().expect("axis");
                let c: i64 = toks[3].parse().expect("counts");
                let row = &mut counts[k - 1];
                assert_eq!(row.len() + 1, axis, "axes in order");
                row.push(c);
            }
            Some("MOVES") => moves = Some((toks[2].parse().expect("n1"), toks[3].parse().expect("n2"), toks[4].parse().expect("dur"))),
            Some(other) => panic!("unexpected ACL command {other}"),
        }
    }
    AclProgram { size, counts, moves: moves.expect("MOVES") }
}

#[test]
fn scorbot_preset_provides_acl_krl_and_rapid() {
    let formats: Vec<String> = scorbot().exporters().iter().map(|e| e.format().to_owned()).collect();
    assert_eq!(formats, ["acl", "krl", "rapid"]);
    let formats: Vec<String> = six_dof().exporters().iter().map(|e| e.format().to_owned()).collect();
    assert_eq!(formats, ["urscript", "krl", "rapid"], "no acl section: no ACL exporter");
}

#[test]
fn acl_parses_back_to_the_same_counts() {
    let robot = scorbot();
    let period = 0.01;
    let (q, qd) = samples(5, 41, period);
    let text = export(exporter(&robot, "acl").as_ref(), &robot, &q, &qd, period).expect("export");
    let program = parse_acl(&text);
    assert_eq!(program.size, 41);
    assert_eq!(program.moves, (1, 41, 40), "0.40 s in hundredths");
    let params = robot.acl_params().expect("preset has an acl section").clone();
    let header = header();
    let req = ExportRequest { robot: robot.name(), period, q: &q, qd: &qd, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
    let expected = AclExporter::new(params.clone()).counts(&req).expect("counts");
    assert_eq!(program.counts, expected);
    // And the counts are the joint values to within half a count.
    for (k, row) in program.counts.iter().enumerate() {
        for (j, &c) in row.iter().enumerate() {
            let back = params.axes[j].radians(c as f64);
            assert!((back - q.row(k)[j]).abs() <= 0.5 / params.axes[j].counts_per_rad.abs() + 1e-12);
        }
    }
    assert!(text.contains("* robot: scorbot-er7") && text.contains("* kappa_tau: 0.631") && text.contains("* date: 2012-06-01"));
    assert!(text.contains("duration: 0.400 s"));
}

#[test]
fn out_of_range_counts_are_an_error_and_nothing_is_written() {
    let robot = scorbot();
    let (mut q, qd) = samples(5, 6, 0.1);
    q.row_mut(3)[1] = 0.7; // shoulder range is [−130°, 35°]
    for format in ["acl", "krl", "rapid"] {
        let ex = exporter(&robot, format);
        let header = header();
        let req = ExportRequest { robot: robot.name(), period: 0.1, q: &q, qd: &qd, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
        let mut buf = Vec::new();
        match ex.export(&req, &mut buf) {
            Err(ExportError::OutOfRange { sample: 3, joint: 1, .. }) => {}
            other => panic!("{format}: {other:?}"),
        }
        assert!(buf.is_empty(), "{format} wrote {} bytes", buf.len());
    }
    // A calibration whose counts overflow the range in counts is caught too:
    // out-of-range ACL counts name the sample, joint, and the range in counts.
    let mut params: AclParams = robot.acl_params().expect("acl").clone();
    params.axes[0].counts_per_rad = 1e12;
    let (q, qd) = samples(5, 3, 0.1);
    let header = header();
    let req = ExportRequest { robot: robot.name(), period: 0.1, q: &q, qd: &qd, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
    let mut buf = Vec::new();
    assert!(AclExporter::new(params).export(&req, &mut buf).is_err());
    assert!(buf.is_empty());
}

#[test]
fn malformed_requests_are_errors() {
    let robot = scorbot();
    let (q, qd) = samples(5, 3, 0.1);
    let ex = exporter(&robot, "acl");
    let header = header();
    let short = JointTable::zeros(2, 5);
    for (period, qd_table) in [(0.0, &qd), (f64::NAN, &qd), (0.1, &short)] {
        let req = ExportRequest { robot: robot.name(), period, q: &q, qd: qd_table, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
        let mut buf = Vec::new();
        assert!(matches!(ex.export(&req, &mut buf), Err(ExportError::Unsupported(_))));
        assert!(buf.is_empty());
    }
    let six = six_dof();
    let (q6, qd6) = samples(6, 3, 0.1);
    let mut buf = Vec::new();
    let req = ExportRequest { robot: "x", period: 0.1, q: &q, qd: &qd, limits: robot.limits(), header: &header, allow_placeholder_calibration: true };
    assert!(matches!(exporter(&six, "urscript").export(&req, &mut buf), Err(ExportError::Unsupported(_))), "5 joints for URScript");
    let _ = (q6, qd6);
}

#[test]
fn golden_files_for_every_robot_format() {
    let robot = scorbot();
    let (q, qd) = samples(5, 6, 0.1);
    for (format, file) in [("acl", "scorbot.acl"), ("krl", "scorbot.src"), ("rapid", "scorbot.mod")] {
        let text = export(exporter(&robot, format).as_ref(), &robot, &q, &qd, 0.1).expect(format);
        check_golden(file, &text);
    }
    let six = six_dof();
    let (q, qd) = samples(6, 6, 0.1);
    let text = export(exporter(&six, "urscript").as_ref(), &six, &q, &qd, 0.1).expect("urscript");
    check_golden("six.script", &text);
}

fn acl_request<'a>(robot: &'a SerialRobot, q: &'a JointTable, qd: &'a JointTable, header: &'a [String], allow: bool) -> ExportRequest<'a> {
    ExportRequest { robot: robot.name(), period: 0.1, q, qd, limits: robot.limits(), header, allow_placeholder_calibration: allow }
}

#[test]
fn the_shipped_acl_calibration_is_a_placeholder_and_refused_by_default() {
    let robot = scorbot();
    let params = robot.acl_params().expect("acl calibration");
    assert!(params.placeholder);
    assert!(params.origin.as_deref().is_some_and(|o| o.ends_with("scorbot-er7/acl-calibration.ron")), "{:?}", params.origin);
    // The file's controller parameters give the counts per radian the exporter used before.
    let per_rad: Vec<f64> = params.axes.iter().map(|a| a.counts_per_rad).collect();
    for (got, want) in per_rad.iter().zip([5000.0, -5000.0, -5000.0, 4000.0, 4000.0]) {
        assert!((got - want).abs() < 1e-2, "{per_rad:?}");
    }
    let (q, qd) = samples(5, 3, 0.1);
    let header = header();
    let ex = exporter(&robot, "acl");
    let mut buf = Vec::new();
    match ex.export(&acl_request(&robot, &q, &qd, &header, false), &mut buf) {
        Err(e @ ExportError::PlaceholderCalibration { .. }) => {
            let text = e.to_string();
            assert!(text.contains("acl-calibration.ron") && text.contains("PAR 33") && text.contains("--allow-placeholder-calibration"), "{text}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert!(buf.is_empty(), "nothing written");
    ex.export(&acl_request(&robot, &q, &qd, &header, true), &mut buf).expect("allowed");
    let text = String::from_utf8(buf).expect("utf-8");
    assert!(text.contains("* WARNING: PLACEHOLDER ENCODER CALIBRATION"), "{text}");
}

#[test]
fn a_filled_acl_calibration_file_exports_the_controllers_counts() {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots/scorbot-er7");
    let dir = std::env::temp_dir().join(format!("rpar-acl-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::copy(src.join("robot.ron"), dir.join("robot.ron")).expect("robot.ron");
    let par = [8000.0, 7700.0, 7800.0, 6000.0, 6100.0];
    std::fs::write(
        dir.join("acl-calibration.ron"),
        "AclCalibration(placeholder: false, counts_per_90deg: [8000, 7700, 7800, 6000, 6100], direction: [1, -1, -1, 1, -1], home_counts: [10, -7800, 5, 0, 3])",
    )
    .expect("write");
    let robot = SerialRobot::load_ron(&dir.join("robot.ron")).expect("robot with a filled calibration");
    let (q, qd) = samples(5, 3, 0.1);
    let header = header();
    let mut buf = Vec::new();
    exporter(&robot, "acl").export(&acl_request(&robot, &q, &qd, &header, false), &mut buf).expect("a real calibration exports");
    let text = String::from_utf8(buf).expect("utf-8");
    assert!(!text.contains("PLACEHOLDER"));
    let (dirs, home) = ([1.0, -1.0, -1.0, 1.0, -1.0], [10.0, -7800.0, 5.0, 0.0, 3.0]);
    for axis in 0..5 {
        let want = (home[axis] + dirs[axis] * par[axis] / std::f64::consts::FRAC_PI_2 * q.row(2)[axis]).round() as i64;
        let line = format!("SETPV TRJ[3] {} {want}\n", axis + 1);
        assert!(text.contains(&line), "missing {line:?} in\n{text}");
    }
    // A malformed file is refused where it is wrong.
    std::fs::write(dir.join("acl-calibration.ron"), "AclCalibration(placeholder: false, counts_per_90deg: [8000, 7700, 7800, 6000, 6100], direction: [1, 2, -1, 1, 1], home_counts: [0, 0, 0, 0, 0])").expect("write");
    let err = SerialRobot::load_ron(&dir.join("robot.ron")).expect_err("direction 2");
    assert!(err.to_string().contains("acl-calibration.ron: direction") && err.to_string().contains("axis 2"), "{err}");
    std::fs::write(dir.join("acl-calibration.ron"), "AclCalibration(placeholder: false, counts: [1])").expect("write");
    let err = SerialRobot::load_ron(&dir.join("robot.ron")).expect_err("unknown field");
    assert!(err.to_string().contains("acl-calibration.ron:1:"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
