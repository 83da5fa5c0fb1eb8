//! Every user-facing reader under structure-aware mutation (issue 18):
//! task RON, session, stereo calibration YAML, cube JSON, registration
//! JSON, probe recording JSON, probe replay log, joint path JSON,
//! trajectory JSON, images (`robot.ron`/URDF: plugins/robot-serial, study
//! profiles and logs: study/). Each reader gets [`INPUTS`] deterministic
//! mutants of a real file; every one gives a typed error that names the
//! file (or the place) or a value whose numbers are finite — never a
//! panic, a NaN in the output or a hang.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use rpar_pipeline::plan::{Planner, repo_assets_root};
use rpar_sdk::{Frame, JointPath, Optimizer, OptimizerParams, Pose, ProbeAction, ProbeEvent, RobotModel};
use rpar_workspace_tests::mutation::{INPUTS, byte_mutants, guarded, mutants};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-readers-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn asset(rel: &str) -> String {
    std::fs::read_to_string(repo_assets_root().join(rel)).unwrap()
}

/// Counts of accepted and refused inputs; both sides must be reached.
#[derive(Default, Debug)]
struct Tally {
    ok: usize,
    err: usize,
}

impl Tally {
    fn check(&self, what: &str) {
        eprintln!("{what}: {} accepted, {} refused", self.ok, self.err);
        assert!(self.err > INPUTS / 4, "{what}: the mutations must mostly be refused: {self:?}");
        assert_eq!(self.ok + self.err, INPUTS);
    }
}

fn finite(v: impl IntoIterator<Item = f64>) -> bool {
    v.into_iter().all(f64::is_finite)
}

/// The case I task without control points, with six accepted Primary
/// events appended: a saved editing session.
fn session_text() -> String {
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let text = asset("tasks/case1-pick-and-place.ron");
    let start = text.find("control_points_mm: [").unwrap();
    let end = start + text[start..].find(']').unwrap() + 1;
    let bare = format!("{}control_points_mm: []{}", &text[..start], &text[end..]);
    let (mut session, _) = rpar_pipeline::session::Session::from_str(&bare, "s.ron", &registry).unwrap();
    for (k, (x, y, z)) in [(206.8, -173.6, 380.0), (218.4, -158.7, 418.0), (260.8, -69.9, 425.0)].into_iter().enumerate() {
        let tip = Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(x * 1e-3, y * 1e-3, z * 1e-3));
        session.record(&ProbeEvent { time: k as f64, tip: Some(tip), action: Some(ProbeAction::Primary) });
    }
    let out = session.to_ron().unwrap();
    session_replays(&out, &registry);
    out
}

fn session_replays(text: &str, registry: &rpar_sdk::Registry) {
    let (_, planner) = rpar_pipeline::session::Session::from_str(text, "s.ron", registry).expect("the unmutated session opens");
    assert_eq!(planner.mode.path_request().map(|r| r.points.len()), Some(5), "start, three points, goal");
}

/// Tasks and sessions: parse, validate, load the mode section, replay the
/// events; a sample of the accepted ones is also re-planned.
fn task_like(what: &str, originals: &[String], seed: u64) {
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let mut tally = Tally::default();
    let mut planned = 0;
    for (k, text) in mutants(originals, seed, INPUTS).iter().enumerate() {
        match guarded(what, k, text, || Planner::from_task_str(text, "m.ron", &registry)) {
            Ok(planner) => {
                tally.ok += 1;
                if let Some(req) = planner.mode.path_request() {
                    assert!(req.points.iter().all(|p| finite(p.coords.iter().copied())), "{what} {k}: non-finite request");
                }
                if planned < 25 {
                    planned += 1;
                    if let Ok(r) = guarded(what, k, text, || planner.plan_context().replan(&*planner.mode, false)) {
                        assert!(r.samples.poses.iter().all(|p| p.is_finite()), "{what} {k}: a non-finite pose");
                        if let Some((_, t, _)) = &r.plan {
                            assert!(t.duration.is_finite() && t.duration > 0.0, "{what} {k}: duration {}", t.duration);
                        }
                    }
                }
            }
            Err(e) => {
                tally.err += 1;
                assert!(e.to_string().contains("m.ron"), "{what} {k}: the error names the file: {e}");
            }
        }
    }
    tally.check(what);
}

#[test]
fn mutated_task_files_give_located_errors_or_valid_plans() {
    let originals = ["tasks/case1-pick-and-place.ron", "tasks/case2-s-curve.ron", "tasks/case3-circle.ron", "tasks/ur5-pick-and-place.ron"].map(asset);
    task_like("task", &originals, 101);
}

#[test]
fn mutated_sessions_give_located_errors_or_replay() {
    task_like("session", &[session_text()], 102);
}

/// File readers: each mutant written to `file`, read by `read`.
fn file_reader<T, E: std::fmt::Display>(what: &str, original: &str, seed: u64, name: &str, read: impl Fn(&Path) -> Result<T, E>, valid: impl Fn(&T) -> bool) {
    let dir = scratch(what);
    let file = dir.join(name);
    let mut tally = Tally::default();
    for (k, text) in mutants(&[original.to_owned()], seed, INPUTS).iter().enumerate() {
        std::fs::write(&file, text).unwrap();
        match guarded(what, k, text, || read(&file)) {
            Ok(v) => {
                tally.ok += 1;
                assert!(valid(&v), "{what} {k}: accepted with invalid numbers:\n{text}");
            }
            Err(e) => {
                tally.err += 1;
                assert!(e.to_string().contains(name), "{what} {k}: the error names the file: {e}");
            }
        }
    }
    tally.check(what);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mutated_stereo_calibrations_give_typed_errors() {
    use rpar_tracker_markercube::stereo_rig::StereoRig;
    let cam_ok = |c: &rpar_tracker_markercube::camera::CameraModel| finite([c.fx, c.fy, c.cx, c.cy, c.skew]) && c.fx > 0.0 && c.fy > 0.0;
    file_reader("stereo calibration", &asset("tracking/stereo-synthetic.yaml"), 103, "stereo.yaml", StereoRig::load, |r: &StereoRig| {
        cam_ok(&r.left) && cam_ok(&r.right) && finite(r.r.iter().copied()) && finite(r.t.iter().copied()) && r.image_width > 0 && r.image_height > 0
    });
}

#[test]
fn mutated_cube_files_give_typed_errors() {
    use rpar_tracker_markercube::CubeModel;
    file_reader("cube", &asset("tracking/cube-default.json"), 104, "cube.json", CubeModel::load, |c: &CubeModel| {
        !c.markers.is_empty() && finite(c.tip.iter().copied()) && c.markers.iter().all(|m| m.side.is_finite() && m.side > 0.0 && m.corners.iter().all(|p| finite(p.coords.iter().copied())))
    });
}

#[test]
fn mutated_registrations_give_typed_errors() {
    use rpar_tracker_markercube::registration::Registration;
    file_reader("registration", &asset("tracking/registration-demo.json"), 105, "registration.json", Registration::load, |r: &Registration| r.t_c_b.is_finite());
}

#[test]
fn mutated_probe_recordings_give_typed_errors() {
    use rpar_tracker_markercube::synthetic::ProbeRecording;
    // The first 40 poses of the shipped demo keep each run short.
    let full = asset("tracking/demo-probe-case1.json");
    let cut = full.match_indices("\n    {").nth(40).map(|(i, _)| i).unwrap();
    let head = full[..cut].trim_end().trim_end_matches(',');
    let original = format!("{head}\n  ]\n}}\n");
    ProbeRecording::from_json(&original, Path::new("r.json")).expect("the shortened recording is valid");
    file_reader("probe recording", &original, 106, "recording.json", ProbeRecording::load, |r: &ProbeRecording| {
        r.fps.is_finite() && r.fps > 0.0 && r.tip_poses_b.iter().all(|p| p.t.is_finite() && finite(p.position_mm) && finite(p.quaternion))
    });
}

#[test]
fn mutated_probe_replay_logs_give_typed_errors() {
    use rpar_tracker_virtual::log::{PoseLog, PoseRecord};
    let records = (0..30).map(|k| PoseRecord::from_pose(k as f64 / 30.0, &nalgebra::Isometry3::translation(0.2 + 0.001 * k as f64, -0.1, 0.35))).collect();
    let dir = scratch("replay-original");
    let file = dir.join("log.json");
    PoseLog { records }.save(&file).unwrap();
    let original = std::fs::read_to_string(&file).unwrap();
    file_reader("probe replay", &original, 107, "replay.json", PoseLog::load, |l: &PoseLog| {
        l.records.windows(2).all(|w| w[0].t <= w[1].t) && l.records.iter().all(|r| r.t.is_finite() && finite(r.position) && finite(r.quaternion))
    });
}

/// The joint path a `rpar topp` user writes: parsed, then solved.
#[test]
fn mutated_joint_paths_give_typed_errors_or_finite_trajectories() {
    let robot = rpar_robot_serial::load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let path = rpar_optim_logbarrier::joint_path_from_fns(
        20,
        |s| [0.8 * s, -1.4 + 0.2 * s, -0.6 + 1.2 * s, 0.5 * s, 0.2],
        |_| [0.8, 0.2, 1.2, 0.5, 0.0],
        |_| [0.0; 5],
    )
    .unwrap();
    let original = serde_json::to_string_pretty(&path).unwrap();
    let mut tally = Tally::default();
    for (k, text) in mutants(&[original], 108, INPUTS).iter().enumerate() {
        let parsed = guarded("joint path", k, text, || serde_json::from_str::<JointPath>(text));
        let Ok(jp) = parsed else {
            tally.err += 1;
            continue;
        };
        match guarded("joint path", k, text, || rpar_optim_logbarrier::LogBarrierOptimizer.optimize(&robot, &jp, robot.limits(), &OptimizerParams::default())) {
            Ok(t) => {
                tally.ok += 1;
                assert!(t.duration.is_finite() && t.duration > 0.0 && finite(t.b.iter().copied()) && finite(t.q.as_slice().iter().copied()), "joint path {k}: {t:?}");
            }
            Err(e) => {
                tally.err += 1;
                assert!(!e.to_string().is_empty());
            }
        }
    }
    tally.check("joint path");
}

#[test]
fn mutated_trajectory_files_give_located_errors_or_finite_samples() {
    let robot = rpar_robot_serial::load_robot("scorbot-er7", &repo_assets_root()).unwrap();
    let path = rpar_optim_logbarrier::joint_path_from_fns(20, |s| [0.5 * s, -1.5, -0.5 + s, 0.3 * s, 0.0], |_| [0.5, 0.0, 1.0, 0.3, 0.0], |_| [0.0; 5]).unwrap();
    let traj = rpar_optim_logbarrier::LogBarrierOptimizer.optimize(&robot, &path, robot.limits(), &OptimizerParams::default()).unwrap();
    let original = serde_json::to_string_pretty(&traj).unwrap();
    let sampled = rpar_pipeline::resample::resample(&traj, 0.05).unwrap();
    let mut buf = Vec::new();
    rpar_pipeline::command::export_samples(&robot, &sampled, "json", &rpar_pipeline::command::ExportMeta::default(), &mut buf).unwrap();
    let originals = [original, String::from_utf8(buf).unwrap()];
    let mut tally = Tally::default();
    for (k, text) in mutants(&originals, 109, INPUTS).iter().enumerate() {
        match guarded("trajectory", k, text, || rpar_pipeline::command::load_trajectory(text, "t.json", 0.01)) {
            Ok(s) => {
                tally.ok += 1;
                assert!(finite(s.q().as_slice().iter().chain(s.qd().as_slice()).copied()), "trajectory {k}: non-finite samples");
            }
            Err(e) => {
                tally.err += 1;
                assert!(e.to_string().contains("t.json"), "trajectory {k}: {e}");
            }
        }
    }
    tally.check("trajectory");
}

#[test]
fn mutated_images_give_typed_errors() {
    use rpar_tracker_markercube::sources::{read_grey, write_image};
    let dir = scratch("images");
    // A real frame: a synthetic render of the shipped rig and cube.
    let rig = rpar_tracker_markercube::stereo_rig::StereoRig::load(&repo_assets_root().join("tracking/stereo-synthetic.yaml")).unwrap();
    let cube = rpar_tracker_markercube::CubeModel::load(&repo_assets_root().join("tracking/cube-default.json")).unwrap();
    use rpar_tracker_markercube::synthetic::{RenderOptions, SequenceConfig, SyntheticSequence};
    let mut seq = SyntheticSequence::new(rig, cube, RenderOptions::default(), SequenceConfig::default()).unwrap();
    let left = seq.frame(0).unwrap().left;
    let png = dir.join("frame.png");
    write_image(&png, &left).unwrap();
    let original = std::fs::read(&png).unwrap();
    let file = dir.join("m.png");
    let mut tally = Tally::default();
    for (k, bytes) in byte_mutants(&original, 110, INPUTS).iter().enumerate() {
        std::fs::write(&file, bytes).unwrap();
        match guarded("image", k, &format!("{} bytes", bytes.len()), || read_grey(&file)) {
            Ok(m) => {
                tally.ok += 1;
                use opencv::prelude::MatTraitConst;
                assert!(m.rows() > 0 && m.cols() > 0, "image {k}: an empty image accepted");
            }
            Err(e) => {
                tally.err += 1;
                assert!(e.to_string().contains("m.png"), "image {k}: {e}");
            }
        }
    }
    eprintln!("image: {} decoded, {} refused", tally.ok, tally.err);
    assert_eq!(tally.ok + tally.err, INPUTS);
    assert!(tally.err > 0, "some mutants must be refused");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Found by `make fuzz`: a file with "DICM" at byte 128 made OpenCV's
/// format sniffing run its DICOM decoder, which aborted the process on the
/// corrupt content. Files of other formats are now refused before OpenCV.
#[test]
fn a_file_that_looks_like_dicom_is_refused_not_an_abort() {
    let dir = scratch("dicom");
    let file = dir.join("frame.png");
    let mut bytes = b"{\n  \"t_c_b\":{\n".to_vec();
    bytes.resize(128, b' ');
    bytes.extend_from_slice(b"DICM\n}");
    std::fs::write(&file, &bytes).unwrap();
    let e = rpar_tracker_markercube::sources::read_grey(&file).expect_err("not an image");
    assert!(e.to_string().contains("frame.png") && e.to_string().contains("not a readable image"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
