//! Commissioning steps on rendered stereo pairs with known ground truth:
//! registration of the base, cube self-calibration and pivot calibration
//! through [`StereoSource`]s, and their refusals of sequences that cannot
//! determine a result.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rpar_sdk::{Frame, Pose};
use crate::calibration::unit;
use rpar_tracker_markercube::MarkerCubeError;
use rpar_tracker_markercube::commission::{calibrate_cube_source, calibrate_tip, calibrate_tip_source, register, register_source};
use rpar_tracker_markercube::cube::{CubeModel, MarkerModel};
use rpar_tracker_markercube::registration::{Fiducial, Registration};
use rpar_tracker_markercube::sources::{StereoFrame, StereoSource, SyntheticSource};
use rpar_tracker_markercube::stereo_rig::StereoRig;
use rpar_tracker_markercube::synthetic::{Motion, RenderOptions, SequenceConfig, SyntheticRenderer, SyntheticSequence, fiducial_pair};

/// Rendered pairs served as a source.
struct Pairs(std::vec::IntoIter<StereoFrame>);

impl StereoSource for Pairs {
    fn next_pair(&mut self) -> rpar_tracker_markercube::error::Result<Option<StereoFrame>> {
        Ok(self.0.next())
    }
    fn name(&self) -> String {
        "rendered pairs".into()
    }
}

/// A cell camera 1.2 m from the workspace, looking down at it by 55°.
fn demo_registration() -> Registration {
    Registration::look_at(&Point3::new(0.9, -0.3, 1.05), &Point3::new(0.3, 0.0, 0.1)).expect("look_at")
}

/// A fiducial of id 20 (not on the cube), 150 mm (printed on A4), lying on the table 0.3 m in front of the base.
fn fiducial() -> (Fiducial, Isometry3<f64>) {
    let t_b_m = Isometry3::from_parts(Translation3::new(0.30, 0.12, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4));
    (Fiducial { id: 20, side_m: 0.15, t_m_b: Pose::new(Frame::Marker, Frame::Base, t_b_m.inverse()) }, t_b_m)
}

fn render_fiducial(frames: usize, bumped: &[usize]) -> Vec<StereoFrame> {
    let rig = StereoRig::bumblebee2_like();
    let mut renderer = SyntheticRenderer::new(rig, &CubeModel::default_probe(), RenderOptions::default()).expect("renderer");
    let (fid, t_b_m) = fiducial();
    let t_c_b = demo_registration().t_c_b.iso;
    (0..frames)
        .map(|k| {
            // A bumped frame: the marker pushed 15 mm and turned 3° (someone leaned on the table).
            let bump = if bumped.contains(&k) { Isometry3::from_parts(Translation3::new(0.015, -0.004, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.05)) } else { Isometry3::identity() };
            let t_c_m = t_c_b * t_b_m * bump;
            let [left, right] = fiducial_pair(&mut renderer, fid.id, fid.side_m, &t_c_m, k as u64).expect("render");
            StereoFrame { left, right, stamp: None, label: format!("pair {k}") }
        })
        .collect()
}

#[test]
fn registration_recovers_the_rendered_base_pose_and_rejects_bumped_frames() {
    let rig = StereoRig::bumblebee2_like();
    let (fid, _) = fiducial();
    let mut source = Pairs(render_fiducial(16, &[3, 11]).into_iter());
    let report = register_source(&rig, &fid, &CubeModel::default_probe().dictionary, &mut source, 100).expect("registration");
    let truth = demo_registration().t_c_b.iso;
    let got = report.registration.t_c_b.iso;
    let dt = (got.translation.vector - truth.translation.vector).norm();
    let dr = got.rotation.angle_to(&truth.rotation).to_degrees();
    println!("registration: {report:?}\nerror {:.3} mm {:.4}°", dt * 1e3, dr);
    assert_eq!((report.frames_total, report.frames_seen, report.frames_stereo), (16, 16, 16));
    assert_eq!(report.rejected, ["pair 3", "pair 11"], "the bumped frames are rejected");
    assert_eq!(report.frames_used, 14);
    assert!(dt <= 0.001, "T_C_B translation error {:.3} mm", dt * 1e3);
    assert!(dr <= 0.2, "T_C_B rotation error {dr:.3}°");
    assert!(report.spread_mm < 1.0 && report.base_spread_mm < 2.0, "spread {:.3} / {:.3} mm", report.spread_mm, report.base_spread_mm);
    assert!(report.reprojection_px < 0.5, "reprojection {:.3} px", report.reprojection_px);
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

#[test]
fn registration_refuses_a_sequence_without_the_fiducial() {
    let rig = StereoRig::bumblebee2_like();
    let (mut fid, _) = fiducial();
    fid.id = 33; // not the printed marker
    let mut source = Pairs(render_fiducial(3, &[]).into_iter());
    let err = register_source(&rig, &fid, &CubeModel::default_probe().dictionary, &mut source, 100).expect_err("no fiducial");
    assert!(matches!(err, MarkerCubeError::TooFewViews { step: "registration", got: 0, .. }), "{err}");
    assert!(err.to_string().contains("33"), "{err}");
    // No frames at all.
    let err = register(&rig, &fiducial().0, &[]).expect_err("empty");
    assert!(matches!(err, MarkerCubeError::TooFewViews { .. }), "{err}");
}

#[test]
fn registration_from_one_pair_warns_about_too_few_frames() {
    let rig = StereoRig::bumblebee2_like();
    let (fid, _) = fiducial();
    let mut source = Pairs(render_fiducial(1, &[]).into_iter());
    let report = register_source(&rig, &fid, &CubeModel::default_probe().dictionary, &mut source, 100).expect("one pair");
    assert_eq!(report.frames_used, 1);
    assert!(report.warnings.iter().any(|w| w.contains("only 1 frame")), "{:?}", report.warnings);
}

#[test]
fn cube_calibration_of_a_sequence_reports_every_marker() {
    let nominal = CubeModel::default_probe();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut truth = nominal.clone();
    for m in truth.markers.iter_mut().skip(1) {
        let d = Isometry3::from_parts(Translation3::from(unit(&mut rng) * 0.002), UnitQuaternion::from_scaled_axis(unit(&mut rng) * 2f64.to_radians()));
        *m = MarkerModel::from_pose(m.id, d * m.pose, m.side);
    }
    let rig = StereoRig::bumblebee2_like();
    let config = SequenceConfig { frames: 40, fps: 30.0, motion: Motion::RandomPoses { depth: (0.6, 0.9) }, cube_absent_every: None, seed: 21 };
    let render = RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() };
    let seq = SyntheticSequence::new(rig.clone(), truth.clone(), render, config).expect("sequence");
    let mut source = SyntheticSource::new(seq, false);
    let report = calibrate_cube_source(&rig, &nominal, 0, 5, &mut source, 40).expect("calibration");
    println!("{}", serde_json::to_string_pretty(&report).expect("json"));
    assert_eq!(report.frames_total, 40);
    assert_eq!(report.markers.iter().map(|m| m.id).collect::<Vec<_>>(), [0, 1, 2, 3, 4]);
    for (m, t) in report.model.markers.iter().zip(&truth.markers) {
        let dt = (m.pose.translation.vector - t.pose.translation.vector).norm();
        let dr = m.pose.rotation.angle_to(&t.pose.rotation).to_degrees();
        assert!(dt <= 0.0003 && dr <= 0.2, "marker {}: {:.3} mm {:.3}°", m.id, dt * 1e3, dr);
    }
    let r = &report.markers[1];
    assert!(r.moved_mm > 1.0 && r.frames >= 5 && r.rms_px < 0.5, "{r:?}");
    assert_eq!(report.markers[0].moved_mm, 0.0, "the dominant marker defines T");
}

#[test]
fn cube_calibration_warns_about_a_marker_seen_too_rarely_and_refuses_single_markers() {
    let cube = CubeModel::default_probe();
    let rig = StereoRig::bumblebee2_like();
    let render = RenderOptions { occlusion_probability: 0.0, clutter_markers: 0, ..RenderOptions::default() };
    // The cube held with one face to the camera: never two markers in a frame.
    let face_on = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.8), UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0));
    let poses: Vec<Isometry3<f64>> = (0..6).map(|k| Isometry3::translation(0.01 * k as f64, 0.0, 0.0) * face_on * cube.markers[0].pose.inverse()).collect();
    let config = SequenceConfig { frames: poses.len(), fps: 30.0, motion: Motion::Scripted(poses), cube_absent_every: None, seed: 2 };
    let seq = SyntheticSequence::new(rig.clone(), cube.clone(), render, config).expect("sequence");
    let err = calibrate_cube_source(&rig, &cube, 0, 5, &mut SyntheticSource::new(seq, false), 6).expect_err("single markers");
    assert!(matches!(err, MarkerCubeError::TooFewViews { step: "cube calibration", .. }), "{err}");
    // A short random sequence: some marker is seen in fewer than 10 frames.
    let config = SequenceConfig { frames: 12, fps: 30.0, motion: Motion::RandomPoses { depth: (0.6, 0.9) }, cube_absent_every: None, seed: 4 };
    let seq = SyntheticSequence::new(rig.clone(), cube.clone(), render, config).expect("sequence");
    let report = calibrate_cube_source(&rig, &cube, 0, 10, &mut SyntheticSource::new(seq, false), 12).expect("calibration");
    assert!(report.warnings.iter().any(|w| w.contains("(want ≥ 10)")), "{:?}", report.warnings);
}

#[test]
fn tip_calibration_of_a_pivot_sequence_recovers_the_tip() {
    let truth = CubeModel::default_probe();
    let mut nominal = truth.clone();
    nominal.tip += Vector3::new(0.004, -0.003, 0.006); // the model's tip is off by 8 mm
    let rig = StereoRig::bumblebee2_like();
    let config = SequenceConfig { frames: 40, fps: 30.0, motion: Motion::Pivot { tip_c: Point3::new(0.02, 0.04, 1.0), amplitude: 0.5 }, cube_absent_every: None, seed: 9 };
    let render = RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() };
    let seq = SyntheticSequence::new(rig.clone(), truth.clone(), render, config).expect("sequence");
    let report = calibrate_tip_source(&rig, &nominal, &mut SyntheticSource::new(seq, false), 40).expect("tip");
    let err = (Vector3::from(report.tip_t) - truth.tip).norm();
    println!("{report:?}; tip error {:.3} mm", err * 1e3);
    assert!(err <= 0.0005, "tip error {:.3} mm", err * 1e3);
    assert!(report.poses_used >= 30 && report.rms_mm < 1.0 && report.rotation_deg > 15.0, "{report:?}");
    assert!((report.moved_mm - 8.06).abs() < 1.0, "moved {:.2} mm", report.moved_mm);
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

#[test]
fn tip_calibration_refuses_too_few_poses_and_a_motion_without_rotation() {
    let tip = CubeModel::default_probe().tip;
    let few: Vec<Isometry3<f64>> = (0..5).map(|k| Isometry3::rotation(Vector3::x() * 0.1 * k as f64)).collect();
    let err = calibrate_tip(&few, &tip).expect_err("five poses");
    assert!(matches!(err, MarkerCubeError::TooFewViews { needed: 10, got: 5, .. }), "{err}");
    // Sliding the probe without turning it: the tip is not determined.
    let slide: Vec<Isometry3<f64>> = (0..20).map(|k| Isometry3::translation(0.01 * k as f64, 0.0, 1.0)).collect();
    let err = calibrate_tip(&slide, &tip).expect_err("no rotation");
    assert!(matches!(err, MarkerCubeError::Degenerate { step: "pivot calibration", .. }), "{err}");
    // Turning about a single axis leaves the tip's position along that axis free.
    let one_axis: Vec<Isometry3<f64>> = (0..20).map(|k| Isometry3::rotation(Vector3::z() * 0.05 * k as f64)).collect();
    let err = calibrate_tip(&one_axis, &tip).expect_err("one axis");
    assert!(matches!(err, MarkerCubeError::Degenerate { .. }), "{err}");
}

/// The demo cell's tracker with a fiducial on a 30° wedge facing the camera.
fn demo_tracker_with_fiducial() -> rpar_tracker_markercube::MarkerCubeTracker {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/tracking");
    let cfg = rpar_sdk::ProviderConfig::default()
        .with("source", "synthetic")
        .with("replay", &assets.join("demo-probe-case1.json").display().to_string())
        .with("registration", &assets.join("registration-demo.json").display().to_string())
        .with("synthetic_fiducial", "20,150,300,120,40,0,30,-8");
    rpar_tracker_markercube::create_tracker(&cfg).expect("tracker")
}

#[test]
fn the_tracker_registers_the_base_live_from_its_own_frames() {
    use rpar_sdk::Tracker;
    use rpar_sdk::cell::CellFiducial;
    use rpar_sdk::setup::{SetupStep, SetupStepKind};
    let truth = Registration::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/tracking/registration-demo.json")).expect("demo registration");
    let mut t = demo_tracker_with_fiducial();
    assert!(t.setup_steps().contains(&SetupStepKind::Register));
    // A cube marker is no fiducial.
    let cube_id = CellFiducial { id: 2, side_mm: 150.0, xyz_mm: (300.0, 120.0, 40.0), rpy_deg: (0.0, 30.0, -8.0) };
    assert!(t.begin_setup(SetupStep::Register { fiducial: cube_id, frames: 5 }).is_err());
    let fiducial = CellFiducial { id: 20, side_mm: 150.0, xyz_mm: (300.0, 120.0, 40.0), rpy_deg: (0.0, 30.0, -8.0) };
    t.begin_setup(SetupStep::Register { fiducial, frames: 12 }).expect("begin");
    let mut lives = Vec::new();
    for k in 0..12 {
        t.poll(k as f64 / 30.0).expect("poll");
        let p = t.setup_progress().expect("progress");
        assert_eq!(p.frames_read, k + 1);
        lives.push(p.live.clone());
    }
    let p = t.setup_progress().expect("progress");
    println!("{lives:#?}");
    assert!(lives[3].contains("base spread"), "live residual: {}", lives[3]);
    let outcome = p.outcome.expect("finished").expect("registered");
    assert!(outcome.summary.contains("residuals:"), "{}", outcome.summary);
    let got = outcome.registration.expect("T_C_B").iso;
    let dt = (got.translation.vector - truth.t_c_b.iso.translation.vector).norm();
    let dr = got.rotation.angle_to(&truth.t_c_b.iso.rotation).to_degrees();
    println!("live registration: {:.3} mm, {:.4}°", dt * 1e3, dr);
    assert!(dt <= 0.001 && dr <= 0.2, "{:.3} mm / {dr:.3}°", dt * 1e3);
    assert_eq!(t.registration().map(|r| r.iso), Some(got), "the tracker uses the new registration at once");
    let file = &outcome.files[0];
    assert_eq!((file.option.as_str(), file.file_name.as_str()), ("registration", "registration.json"));
    let stored: Registration = serde_json::from_slice(&file.contents).expect("registration JSON");
    assert_eq!(stored.t_c_b.iso, got);
    // The tracker keeps tracking the probe in B meanwhile.
    assert!(t.poll(0.5).expect("poll").is_some());
}

#[test]
fn the_tracker_calibrates_the_probe_and_cancels_a_step() {
    use rpar_sdk::Tracker;
    use rpar_sdk::setup::SetupStep;
    let mut t = demo_tracker_with_fiducial();
    t.begin_setup(SetupStep::CalibrateTip { frames: 100 }).expect("begin");
    t.poll(0.0).expect("poll");
    t.cancel_setup();
    assert!(t.setup_progress().is_none(), "a cancelled step is gone");
    t.begin_setup(SetupStep::CalibrateProbe { frames: 40 }).expect("begin");
    for k in 0..40 {
        t.poll(k as f64 / 30.0).expect("poll");
    }
    let p = t.setup_progress().expect("progress");
    println!("{p:?}");
    match p.outcome.expect("finished") {
        Ok(o) => {
            assert!(o.summary.contains("marker  frames  rms_px"), "{}", o.summary);
            assert_eq!(o.files[0].option, "cube");
            let model = CubeModel::from_json(std::str::from_utf8(&o.files[0].contents).expect("utf-8"), std::path::Path::new("cube.json")).expect("cube JSON");
            for (m, n) in model.markers.iter().zip(&CubeModel::default_probe().markers) {
                assert!((m.pose.translation.vector - n.pose.translation.vector).norm() < 0.0005, "marker {} moved", m.id);
            }
        }
        Err(e) => assert!(e.contains("cube calibration"), "a typed reason: {e}"),
    }
}
