//! Clear errors for bad files; `found: false` on frames without markers.

use std::path::{Path, PathBuf};

use opencv::core::{CV_8UC1, Mat, Scalar};
use rpar_tracker_markercube::MarkerCubeError;
use rpar_tracker_markercube::cli::{TrackRecord, track_dirs, track_pair};
use rpar_tracker_markercube::cube::CubeModel;
use rpar_tracker_markercube::sources::write_image;
use rpar_tracker_markercube::stereo_rig::StereoRig;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-markercube-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/tracking")
}

const GOOD: &str = "%YAML:1.0\n---\nimage_width: 1024\nimage_height: 768\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 800., 0., 511.5, 0., 800., 383.5, 0., 0., 1. ]\nD1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.08, 0.05, 0., 0., 0. ]\nK2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 800., 0., 511.5, 0., 800., 383.5, 0., 0., 1. ]\nD2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.08, 0.05, 0., 0., 0. ]\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\nT: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.12, 0., 0. ]\n";

#[test]
fn stereo_yaml_round_trips_and_bad_files_are_named() {
    let d = tmp("yaml");
    let good = d.join("good.yaml");
    std::fs::write(&good, GOOD).expect("write");
    let rig = StereoRig::load(&good).expect("good yaml");
    assert_eq!((rig.image_width, rig.image_height), (1024, 768));
    assert!((rig.t.x + 0.12).abs() < 1e-12);
    // Save and load again.
    let again = d.join("again.yaml");
    StereoRig::bumblebee2_like().save(&again).expect("save");
    let back = StereoRig::load(&again).expect("reload");
    assert!((back.r - StereoRig::bumblebee2_like().r).norm() < 1e-12);
    assert_eq!(back.left, StereoRig::bumblebee2_like().left);

    let missing = StereoRig::load(&d.join("nope.yaml")).unwrap_err();
    assert!(matches!(missing, MarkerCubeError::Io { .. }), "{missing}");
    assert!(missing.to_string().contains("nope.yaml"));

    let no_t = d.join("no_t.yaml");
    std::fs::write(&no_t, GOOD.split("T: !!").next().expect("split")).expect("write");
    let e = StereoRig::load(&no_t).unwrap_err();
    assert!(matches!(e, MarkerCubeError::CalibMissingKey { key: "T", .. }), "{e}");

    let bad_k = d.join("bad_k.yaml");
    std::fs::write(&bad_k, GOOD.replacen("rows: 3\n   cols: 3\n   dt: d\n   data: [ 800., 0., 511.5, 0., 800., 383.5, 0., 0., 1. ]", "rows: 2\n   cols: 2\n   dt: d\n   data: [ 800., 0., 0., 800. ]", 1)).expect("write");
    let e = StereoRig::load(&bad_k).unwrap_err();
    assert!(matches!(e, MarkerCubeError::CalibWrongSize { key: "K1", .. }), "{e}");
    assert!(e.to_string().contains("2x2"), "{e}");

    let mm = d.join("mm.yaml");
    std::fs::write(&mm, GOOD.replace("[ -0.12, 0., 0. ]", "[ -120., 0., 0. ]")).expect("write");
    let e = StereoRig::load(&mm).unwrap_err();
    assert!(matches!(e, MarkerCubeError::CalibInvalid { key: "T", .. }), "{e}");

    let d3 = d.join("d3.yaml");
    std::fs::write(&d3, GOOD.replacen("cols: 5\n   dt: d\n   data: [ -0.08, 0.05, 0., 0., 0. ]", "cols: 3\n   dt: d\n   data: [ -0.08, 0.05, 0. ]", 1)).expect("write");
    assert!(matches!(StereoRig::load(&d3).unwrap_err(), MarkerCubeError::CalibWrongSize { key: "D1", .. }));
}

#[test]
fn cube_json_errors_say_what_and_where() {
    let p = Path::new("cube.json");
    let good = CubeModel::default_probe().to_json();
    let back = CubeModel::from_json(&good, p).expect("round trip");
    let same = |a: &CubeModel, b: &CubeModel| {
        a.markers.len() == b.markers.len()
            && a.markers.iter().zip(&b.markers).all(|(x, y)| x.id == y.id && x.corners.iter().zip(&y.corners).all(|(c, d)| (c - d).norm() < 1e-12))
            && (a.tip - b.tip).norm() < 1e-12
    };
    assert!(same(&back, &CubeModel::default_probe()));
    let e = CubeModel::from_json(&good.replace("DICT_4X4_50", "DICT_9X9_7"), p).unwrap_err();
    assert!(matches!(e, MarkerCubeError::UnknownDictionary { .. }), "{e}");
    assert!(e.to_string().contains("DICT_9X9_7") && e.to_string().contains("DICT_4X4_50"));
    let e = CubeModel::from_json("{\"dictionary\": \"DICT_4X4_50\",\n \"markers\": [}", p).unwrap_err();
    assert!(matches!(e, MarkerCubeError::Json { line: 2, .. }), "{e}");
    let e = CubeModel::from_json(&good.replace("\"id\": 1", "\"id\": 0"), p).unwrap_err();
    assert!(e.to_string().contains("appears twice"), "{e}");
    let e = CubeModel::from_json(&good.replace("\"id\": 4", "\"id\": 77"), p).unwrap_err();
    assert!(e.to_string().contains("outside DICT_4X4_50"), "{e}");
    let e = CubeModel::load(Path::new("/nonexistent/cube.json")).unwrap_err();
    assert!(matches!(e, MarkerCubeError::Io { .. }));
    // The shipped default model is the built-in one.
    let shipped = CubeModel::load(&assets().join("cube-default.json")).expect("shipped cube");
    assert!(same(&shipped, &CubeModel::default_probe()));
    StereoRig::load(&assets().join("stereo-synthetic.yaml")).expect("shipped rig");
}

#[test]
fn cli_reports_found_false_without_markers_and_names_missing_images() {
    let d = tmp("cli");
    let calib = assets().join("stereo-synthetic.yaml");
    let cube = assets().join("cube-default.json");
    let blank = Mat::new_rows_cols_with_default(768, 1024, CV_8UC1, Scalar::all(128.0)).expect("mat");
    let (l, r) = (d.join("l.png"), d.join("r.png"));
    write_image(&l, &blank).expect("png");
    write_image(&r, &blank).expect("png");
    let rec = track_pair(&calib, &cube, &l, &r).expect("track");
    assert!(!rec.found);
    let v: serde_json::Value = serde_json::from_str(&rpar_tracker_markercube::cli::to_json_line(&rec)).expect("json");
    for key in ["found", "position", "quaternion", "tip", "markers", "reprojection_px", "solve_us"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["found"], serde_json::Value::Bool(false));
    let e = track_pair(&calib, &cube, &d.join("missing.png"), &r).unwrap_err();
    assert!(e.to_string().contains("missing.png"), "{e}");
    // Wrong image size.
    let small = Mat::new_rows_cols_with_default(480, 640, CV_8UC1, Scalar::all(128.0)).expect("mat");
    let s = d.join("small.png");
    write_image(&s, &small).expect("png");
    let e = track_pair(&calib, &cube, &s, &s).unwrap_err();
    assert!(e.to_string().contains("640×480"), "{e}");
    let _: Option<TrackRecord> = None;
}

#[test]
fn cli_tracks_a_folder_sequence_one_line_per_pair() {
    use rpar_tracker_markercube::synthetic::{Motion, RenderOptions, SequenceConfig, SyntheticSequence};
    let d = tmp("dirs");
    let (ld, rd) = (d.join("left"), d.join("right"));
    std::fs::create_dir_all(&ld).expect("dir");
    std::fs::create_dir_all(&rd).expect("dir");
    let cfg = SequenceConfig { frames: 4, motion: Motion::Smooth, cube_absent_every: Some(4), ..Default::default() };
    let mut seq = SyntheticSequence::new(StereoRig::bumblebee2_like(), CubeModel::default_probe(), RenderOptions::default(), cfg).expect("seq");
    let mut expect = Vec::new();
    for i in 0..4 {
        let f = seq.frame(i).expect("frame");
        expect.push((f.truth.is_some(), f.stereo_visible()));
        write_image(&ld.join(format!("{i:04}.png")), &f.left).expect("png");
        write_image(&rd.join(format!("{i:04}.png")), &f.right).expect("png");
    }
    let mut out = Vec::new();
    let n = track_dirs(&assets().join("stereo-synthetic.yaml"), &assets().join("cube-default.json"), &ld, &rd, &mut out).expect("track dirs");
    assert_eq!(n, 4);
    let lines: Vec<TrackRecord> = String::from_utf8(out).expect("utf8").lines().map(|l| serde_json::from_str(l).expect("json line")).collect();
    assert_eq!(lines.len(), 4);
    for (r, (present, visible)) in lines.iter().zip(&expect) {
        if *visible {
            assert!(r.found, "{lines:?}");
        }
        if !present {
            assert!(!r.found, "frame without the cube must be found: false");
        }
    }
    assert!(expect.iter().filter(|e| e.1).count() >= 2 && !expect[3].0);
    std::fs::remove_file(rd.join("0003.png")).expect("rm");
    assert!(track_dirs(&assets().join("stereo-synthetic.yaml"), &assets().join("cube-default.json"), &ld, &rd, &mut Vec::new()).is_err());
}
