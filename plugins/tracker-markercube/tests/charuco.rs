//! ChArUco stereo calibration on rendered board images: recovered rig against the truth.

use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Instant;

use nalgebra::{Isometry3, Point2, Rotation3};
use opencv::core::{CV_8UC1, Mat, Scalar};
use opencv::prelude::*;
use rpar_tracker_markercube::camera::CameraModel;
use rpar_tracker_markercube::MarkerCubeError;
use rpar_tracker_markercube::charuco::{
    BoardRenderOptions, CharucoBoardSpec, CharucoDetector, CharucoRenderer, CharucoView, StereoCalibration, calibrate_stereo_charuco, calibrate_stereo_views,
};
use rpar_tracker_markercube::cli::{CalibrationSummary, calibrate_dirs, write_board_png};
use rpar_tracker_markercube::sources::{read_grey, write_image};
use rpar_tracker_markercube::stereo_rig::{Side, StereoRig};

fn board() -> CharucoBoardSpec {
    CharucoBoardSpec::from_cli("7x5", 40.0, 30.0, "DICT_4X4_50").expect("board")
}

#[test]
fn board_frame_convention_matches_opencv() {
    let spec = board();
    let b = spec.opencv().expect("board");
    let all = b.chessboard_corners();
    assert_eq!(all.len(), spec.corners());
    for (i, p) in all.iter().enumerate() {
        let q = spec.corner(i as i32);
        assert!((f64::from(p.x) - q.x).abs() < 1e-6 && (f64::from(p.y) - q.y).abs() < 1e-6, "corner {i}: {p:?} vs {q:?}");
    }
    let pps = 60;
    let img = spec.printable_image(pps * spec.squares_x).expect("image");
    let m = f64::from(pps / 2);
    let det = CharucoDetector::new(&spec).expect("detector");
    let v = det.detect(&img).expect("detect");
    assert_eq!(v.len(), spec.corners(), "all corners found on the flat board");
    for (id, c) in v.ids.iter().zip(&v.corners) {
        let p = spec.corner(*id);
        let u = p.x / spec.square_m * f64::from(pps) - 0.5 + m;
        let w = p.y / spec.square_m * f64::from(pps) - 0.5 + m;
        assert!((c.x - u).abs() < 0.3 && (c.y - w).abs() < 0.3, "corner {id} at {c:?}, expected ({u:.2}, {w:.2})");
    }
}

/// The true rig, the board, and the rendered pairs (8-bit grey, row-major), shared by the tests.
struct Dataset {
    rig: StereoRig,
    board: CharucoBoardSpec,
    pairs: Vec<[Vec<u8>; 2]>,
    poses: usize,
}

fn mat(rig: &StereoRig, data: &[u8]) -> Mat {
    Mat::new_rows_cols_with_data(rig.image_height as i32, rig.image_width as i32, data).expect("mat").try_clone().expect("clone")
}

/// Board poses `T_C_B` (the renderer's calibration set for a 120 mm baseline).
fn poses(r: &CharucoRenderer) -> Vec<Isometry3<f64>> {
    r.calibration_poses(0.12)
}

fn dataset() -> &'static Dataset {
    static DATA: OnceLock<Dataset> = OnceLock::new();
    DATA.get_or_init(|| {
        let t0 = Instant::now();
        let rig = StereoRig::bumblebee2_like();
        let board = board();
        let renderer = CharucoRenderer::new(rig.clone(), &board, 64).expect("renderer");
        let poses = poses(&renderer);
        let mut pairs = Vec::new();
        for (i, p) in poses.iter().enumerate() {
            let options = BoardRenderOptions { blur_sigma: 0.6 + 0.03 * i as f64, gradient: 0.02 * i as f64 - 0.15, ..BoardRenderOptions::default() };
            let [l, r] = renderer.render(p, &options, 100 + i as u64).expect("render");
            pairs.push([l.data_bytes().expect("bytes").to_vec(), r.data_bytes().expect("bytes").to_vec()]);
        }
        println!("rendered {} ChArUco pairs in {:.2} s", pairs.len(), t0.elapsed().as_secs_f64());
        Dataset { rig, board, poses: poses.len(), pairs }
    })
}

/// Over a 32-px grid of the whole image (corners included), the largest
/// pixel difference between the true and the estimated camera
/// * `.0` of the whole mapping (intrinsics and distortion): each true pixel
///   is taken back to its ray and projected with the estimate;
/// * `.1` of the distortion alone: the displacement `f·(distort(n) − n)` the
///   lens model gives to that ray.
fn mapping_error(truth: &CameraModel, est: &CameraModel, w: u32, h: u32) -> (f64, f64) {
    let (mut full, mut dist) = (0.0f64, 0.0f64);
    for y in (0..h).step_by(32).chain([h - 1]) {
        for x in (0..w).step_by(32).chain([w - 1]) {
            let p = Point2::new(f64::from(x), f64::from(y));
            let n = truth.pixel_to_normalized(p);
            full = full.max((est.normalized_to_pixel(n) - p).norm());
            let shift = |c: &CameraModel| (c.distortion.distort(n) - n).component_mul(&nalgebra::Vector2::new(c.fx, c.fy));
            dist = dist.max((shift(est) - shift(truth)).norm());
        }
    }
    (full, dist)
}

/// Compares a calibrated rig with the truth; prints and asserts the stated tolerances.
fn check_rig(label: &str, est: &StereoRig, truth: &StereoRig) {
    assert_eq!((est.image_width, est.image_height), (truth.image_width, truth.image_height));
    for (name, e, t) in [("left", &est.left, &truth.left), ("right", &est.right, &truth.right)] {
        let d = [e.fx - t.fx, e.fy - t.fy, e.cx - t.cx, e.cy - t.cy];
        let (full, dist) = mapping_error(t, e, truth.image_width, truth.image_height);
        println!(
            "{label} {name}: fx {:.2} ({:+.2}), fy {:.2} ({:+.2}), cx {:.2} ({:+.2}), cy {:.2} ({:+.2}) px; D {:.4?} (true {:.4?}); whole-image mapping worst {full:.3} px, distortion alone worst {dist:.3} px",
            e.fx, d[0], e.fy, d[1], e.cx, d[2], e.cy, d[3], &e.distortion.coeffs[..5], &t.distortion.coeffs[..5]
        );
        for (v, what) in d.iter().zip(["fx", "fy", "cx", "cy"]) {
            assert!(v.abs() <= 1.0, "{label} {name} {what} off by {v:.2} px");
        }
        assert!(full <= 1.0, "{label} {name}: intrinsics and distortion map pixels up to {full:.3} px off");
        assert!(dist <= 0.5, "{label} {name}: the distortion alone moves pixels up to {dist:.3} px differently");
    }
    let dr = Rotation3::from_matrix_unchecked(est.r * truth.r.transpose()).angle().to_degrees();
    let dt = (est.t - truth.t).norm();
    println!("{label} R off by {dr:.4}°, T {:.2?} mm (true {:.2?} mm), off by {:.3} mm", (est.t * 1e3).as_slice(), (truth.t * 1e3).as_slice(), dt * 1e3);
    assert!(dr <= 0.1, "{label} R off by {dr:.3}°");
    assert!(dt <= 0.001, "{label} T off by {:.3} mm", dt * 1e3);
}

#[test]
fn rendered_corners_are_detected_where_the_true_rig_projects_them() {
    let data = dataset();
    let renderer = CharucoRenderer::new(data.rig.clone(), &data.board, 64).expect("renderer");
    let det = CharucoDetector::new(&data.board).expect("detector");
    let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for (pose, [l, r]) in poses(&renderer).iter().zip(&data.pairs) {
        for (side, img) in [(Side::Left, l), (Side::Right, r)] {
            let v = det.detect(&mat(&data.rig, img)).expect("detect");
            assert!(v.len() >= 20, "only {} corners", v.len());
            for (id, c) in v.ids.iter().zip(&v.corners) {
                let p = data.rig.project(side, &pose.transform_point(&data.board.corner(*id))).expect("in front");
                let e = (p - c).norm();
                worst = worst.max(e);
                sum += e * e;
                n += 1;
            }
        }
    }
    println!("{n} detected corners vs truth: rms {:.3} px, worst {worst:.3} px", (sum / n as f64).sqrt());
    assert!(worst < 0.25, "a corner is {worst:.3} px from its true projection");
}

#[test]
fn stereo_charuco_calibration_recovers_the_rendered_rig() {
    let data = dataset();
    let pairs: Vec<(Mat, Mat)> = data.pairs.iter().map(|[l, r]| (mat(&data.rig, l), mat(&data.rig, r))).collect();
    let t0 = Instant::now();
    let cal = calibrate_stereo_charuco(&pairs, &data.board).expect("calibration");
    println!(
        "calibrated from {} of {} pairs (views {:?}) in {:.2} s: rms stereo {:.3} px, left {:.3} px, right {:.3} px; corners per pair {:?}",
        cal.pairs_used,
        data.poses,
        cal.views_used,
        t0.elapsed().as_secs_f64(),
        cal.rms_px,
        cal.left_rms_px,
        cal.right_rms_px,
        cal.pairs.iter().map(|p| [p.left, p.right, p.common]).collect::<Vec<_>>()
    );
    assert!(cal.pairs_used >= 12, "only {} pairs used", cal.pairs_used);
    assert!(cal.rms_px < 0.5 && cal.left_rms_px < 0.5 && cal.right_rms_px < 0.5, "rms {:.3} px", cal.rms_px);
    check_rig("in memory", &cal.rig, &data.rig);
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-charuco-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

fn blank(rig: &StereoRig, grey: f64) -> Mat {
    Mat::new_rows_cols_with_default(rig.image_height as i32, rig.image_width as i32, CV_8UC1, Scalar::all(grey)).expect("mat")
}

#[test]
fn calibrate_dirs_writes_a_yaml_that_loads_as_the_true_rig() {
    let data = dataset();
    let d = tmp("dirs");
    let (ld, rd) = (d.join("left"), d.join("right"));
    std::fs::create_dir_all(&ld).expect("left dir");
    std::fs::create_dir_all(&rd).expect("right dir");
    for (i, [l, r]) in data.pairs.iter().enumerate() {
        write_image(&ld.join(format!("pair_{i:02}.png")), &mat(&data.rig, l)).expect("write left");
        write_image(&rd.join(format!("pair_{i:02}.png")), &mat(&data.rig, r)).expect("write right");
    }
    // A pair without the board (sorted last) is read but not used.
    write_image(&ld.join("pair_99.png"), &blank(&data.rig, 128.0)).expect("write");
    write_image(&rd.join("pair_99.png"), &blank(&data.rig, 128.0)).expect("write");
    // Files that are not images are ignored.
    std::fs::write(ld.join("notes.txt"), "not an image").expect("write");
    let out = d.join("stereo.yaml");
    let t0 = Instant::now();
    let summary = calibrate_dirs(&ld, &rd, &data.board, &out).expect("calibrate_dirs");
    println!("calibrate_dirs in {:.2} s:\n{summary}{}", t0.elapsed().as_secs_f64(), summary.to_json_line());
    assert_eq!(summary.pairs_total, data.pairs.len() + 1);
    assert_eq!(summary.pairs_used, data.pairs.len());
    assert_eq!(summary.unused_pairs.len(), 1);
    assert!(summary.unused_pairs[0].contains("pair_99.png"), "{:?}", summary.unused_pairs);
    assert!(summary.rms_px < 0.5, "rms {:.3} px", summary.rms_px);
    assert!(summary.warnings.is_empty(), "{:?}", summary.warnings);
    assert!((summary.baseline_mm - data.rig.t.norm() * 1e3).abs() < 1.0);
    assert_eq!(summary.out, out.display().to_string());
    let back: CalibrationSummary = serde_json::from_str(&summary.to_json_line()).expect("summary JSON");
    assert_eq!((back.pairs_used, back.pairs_total, &back.unused_pairs, &back.out), (summary.pairs_used, summary.pairs_total, &summary.unused_pairs, &summary.out));
    assert!((back.rms_px - summary.rms_px).abs() < 1e-12 && (back.baseline_mm - summary.baseline_mm).abs() < 1e-9);
    let yaml = std::fs::read_to_string(&out).expect("yaml");
    for key in ["image_width", "image_height", "K1", "D1", "K2", "D2", "R", "T"] {
        assert!(yaml.contains(&format!("{key}:")), "YAML lacks {key}");
    }
    let rig = StereoRig::load(&out).expect("load the written YAML");
    check_rig("from YAML", &rig, &data.rig);
    // Swapped folders still calibrate, with a warning.
    let swapped = calibrate_dirs(&rd, &ld, &data.board, &d.join("swapped.yaml")).expect("swapped");
    assert!(swapped.warnings.iter().any(|w| w.contains("swapped")), "{:?}", swapped.warnings);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn printable_board_is_written_and_detected() {
    let d = tmp("board");
    let spec = CharucoBoardSpec::from_cli("7x5", 30.0, 22.0, "DICT_4X4_50").expect("board");
    let path = d.join("board.png");
    write_board_png(&spec, 2000, &path).expect("write board");
    let img = read_grey(&path).expect("read board");
    // 2000 / 7 = 285 px per square, half a square of margin on each side.
    assert_eq!((img.cols(), img.rows()), (285 * 7 + 2 * 142, 285 * 5 + 2 * 142));
    let v = CharucoDetector::new(&spec).expect("detector").detect(&img).expect("detect");
    assert_eq!(v.len(), spec.corners());
    let small = write_board_png(&spec, 100, &d.join("small.png")).unwrap_err();
    assert!(matches!(small, MarkerCubeError::Invalid { .. }), "{small}");
    let nowhere = write_board_png(&spec, 700, &d.join("missing-dir").join("board.png")).unwrap_err();
    assert!(matches!(nowhere, MarkerCubeError::Image { .. } | MarkerCubeError::OpenCv { .. }), "{nowhere}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_board_specifications_are_typed_errors() {
    for (squares, sq, mk, dict) in [("7by5", 30.0, 22.0, "DICT_4X4_50"), ("7x", 30.0, 22.0, "DICT_4X4_50"), ("1x5", 30.0, 22.0, "DICT_4X4_50"), ("7x5", 30.0, 30.0, "DICT_4X4_50"), ("7x5", -30.0, 22.0, "DICT_4X4_50"), ("7x5", 30.0, f64::NAN, "DICT_4X4_50"), ("12x12", 30.0, 22.0, "DICT_4X4_50")] {
        let e = CharucoBoardSpec::from_cli(squares, sq, mk, dict).unwrap_err();
        assert!(matches!(e, MarkerCubeError::Invalid { .. }), "{squares} {sq} {mk}: {e}");
    }
    let e = CharucoBoardSpec::from_cli("7x5", 30.0, 22.0, "DICT_4X4_51").unwrap_err();
    assert!(matches!(e, MarkerCubeError::UnknownDictionary { .. }), "{e}");
    assert!(CharucoBoardSpec::from_cli("12x12", 30.0, 22.0, "DICT_5X5_100").is_ok());
}

#[test]
fn calibration_input_errors_are_typed_never_panics() {
    let rig = StereoRig::bumblebee2_like();
    let spec = board();
    let invalid = |r: Result<StereoCalibration, MarkerCubeError>, what: &str| match r {
        Err(e @ MarkerCubeError::Invalid { .. }) => println!("{what}: {e}"),
        other => panic!("{what}: expected MarkerCubeError::Invalid, got {other:?}"),
    };
    invalid(calibrate_stereo_charuco(&[], &spec), "no pairs");
    let small = Mat::new_rows_cols_with_default(480, 640, CV_8UC1, Scalar::all(128.0)).expect("mat");
    invalid(calibrate_stereo_charuco(&[(blank(&rig, 128.0), small)], &spec), "mismatched sizes");
    invalid(calibrate_stereo_charuco(&[(Mat::default(), Mat::default())], &spec), "empty images");
    let blanks: Vec<(Mat, Mat)> = (0..5).map(|i| (blank(&rig, 40.0 * f64::from(i)), blank(&rig, 128.0))).collect();
    invalid(calibrate_stereo_charuco(&blanks, &spec), "blank images");
    // Two good pairs are not enough.
    let data = dataset();
    let mut few: Vec<(Mat, Mat)> = data.pairs.iter().take(2).map(|[l, r]| (mat(&data.rig, l), mat(&data.rig, r))).collect();
    few.push((blank(&rig, 128.0), blank(&rig, 128.0)));
    invalid(calibrate_stereo_charuco(&few, &spec), "two usable pairs");
    // Corners that do not belong to the board.
    let bad = CharucoView { ids: vec![0, 99], corners: vec![Point2::new(1.0, 1.0), Point2::new(2.0, 2.0)] };
    invalid(calibrate_stereo_views(&[(bad.clone(), bad)], (1024, 768), &spec), "foreign corner ids");
    invalid(calibrate_stereo_views(&[], (1024, 768), &spec), "no views");
    // Collinear corners (one board row) are not usable.
    let row = CharucoView { ids: (0..6).collect(), corners: (0..6).map(|i| Point2::new(100.0 + 40.0 * f64::from(i), 100.0)).collect() };
    assert!(!row.usable(&spec));
}

#[test]
fn calibrate_dirs_errors_name_the_problem() {
    let data = dataset();
    let spec = &data.board;
    let d = tmp("dir-errors");
    let out = d.join("stereo.yaml");
    let missing = calibrate_dirs(&d.join("nope"), &d.join("nope2"), spec, &out).unwrap_err();
    assert!(matches!(missing, MarkerCubeError::Io { .. }), "{missing}");
    let (ld, rd) = (d.join("l"), d.join("r"));
    std::fs::create_dir_all(&ld).expect("dir");
    std::fs::create_dir_all(&rd).expect("dir");
    let empty = calibrate_dirs(&ld, &rd, spec, &out).unwrap_err();
    assert!(matches!(empty, MarkerCubeError::Source { .. }), "{empty}");
    for i in 0..3 {
        write_image(&ld.join(format!("{i}.png")), &blank(&data.rig, 128.0)).expect("write");
        write_image(&rd.join(format!("{i}.png")), &blank(&data.rig, 128.0)).expect("write");
    }
    let blanks = calibrate_dirs(&ld, &rd, spec, &out).unwrap_err();
    assert!(matches!(blanks, MarkerCubeError::Invalid { .. }), "{blanks}");
    write_image(&ld.join("3.png"), &blank(&data.rig, 128.0)).expect("write");
    let count = calibrate_dirs(&ld, &rd, spec, &out).unwrap_err();
    assert!(matches!(count, MarkerCubeError::Source { .. }), "{count}");
    let small = Mat::new_rows_cols_with_default(480, 640, CV_8UC1, Scalar::all(128.0)).expect("mat");
    write_image(&rd.join("3.png"), &small).expect("write");
    let size = calibrate_dirs(&ld, &rd, spec, &out).unwrap_err();
    match &size {
        MarkerCubeError::Image { path, .. } => assert!(path.ends_with("r/3.png"), "{size}"),
        other => panic!("expected an Image error, got {other}"),
    }
    assert!(!out.exists(), "no YAML is written when the calibration fails");
    println!("{missing}\n{empty}\n{blanks}\n{count}\n{size}");
    let _ = std::fs::remove_dir_all(&d);
}
