//! Hard frames (issue 19, item 6): motion blur, a far cube, grazing markers.
//! The tracker must track them where the corners allow it and never report
//! a false pose: one whose tip is off by more than four of its own reported
//! standard deviations (at least 4 mm), or whose orientation is off by more than 5°.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rpar_tracker_markercube::cube::CubeModel;
use rpar_tracker_markercube::pose::CubePoseEstimator;
use rpar_tracker_markercube::stereo_rig::StereoRig;
use rpar_tracker_markercube::synthetic::{Motion, RenderOptions, SequenceConfig, SyntheticSequence};

/// Figures of one sequence.
#[derive(Debug, Default)]
struct Figures {
    /// Frames with a marker visible in both views.
    eligible: usize,
    /// Eligible frames with a pose.
    tracked: usize,
    tip_rms_mm: f64,
    tip_worst_mm: f64,
    rot_worst_deg: f64,
    /// Poses on frames without the cube.
    absent_poses: usize,
    /// Poses off by more than their stated uncertainty allows (module docs).
    false_poses: usize,
}

fn run(render: RenderOptions, config: SequenceConfig) -> Figures {
    let rig = StereoRig::bumblebee2_like();
    let cube = CubeModel::default_probe();
    let frames = config.frames;
    let mut seq = SyntheticSequence::new(rig.clone(), cube.clone(), render, config).expect("sequence");
    let mut est = CubePoseEstimator::new(rig, cube.clone()).expect("estimator");
    let mut f = Figures::default();
    let mut tip_sq = 0.0;
    for i in 0..frames {
        let fr = seq.frame(i).expect("frame");
        let e = est.estimate(&fr.left, &fr.right).expect("estimate");
        let Some(truth) = fr.truth else {
            f.absent_poses += usize::from(e.found());
            continue;
        };
        f.eligible += usize::from(fr.stereo_visible());
        let Some(p) = e.pose else { continue };
        f.tracked += usize::from(fr.stereo_visible());
        let tip = (cube.tip_pose(&p).translation.vector - cube.tip_pose(&truth).translation.vector).norm();
        let rot = p.rotation.angle_to(&truth.rotation).to_degrees();
        assert!(e.tip_sigma_m.is_finite() && e.tip_sigma_m > 0.0, "frame {i}: tip σ {}", e.tip_sigma_m);
        if tip > (4.0 * e.tip_sigma_m).max(0.004) || rot > 5.0 {
            f.false_poses += 1;
            println!("frame {i}: FALSE POSE tip {:.2} mm (σ {:.2} mm) rot {rot:.2}° markers {:?}", tip * 1e3, e.tip_sigma_m * 1e3, e.markers);
        }
        tip_sq += tip * tip;
        f.tip_worst_mm = f.tip_worst_mm.max(tip * 1e3);
        f.rot_worst_deg = f.rot_worst_deg.max(rot);
    }
    f.tip_rms_mm = (tip_sq / f.tracked.max(1) as f64).sqrt() * 1e3;
    f
}

fn no_finger() -> RenderOptions {
    RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() }
}

#[test]
fn motion_blur_never_gives_a_false_pose() {
    // A 4-px streak is tracked (the corners are still sharp enough) …
    let mild = RenderOptions { motion_blur_px: (4.0, 4.0), ..no_finger() };
    let f = run(mild, SequenceConfig { frames: 30, motion: Motion::RandomPoses { depth: (1.0, 1.3) }, seed: 11, cube_absent_every: Some(6), ..Default::default() });
    println!("streak 4 px: {f:?}");
    assert!(f.eligible >= 20, "{f:?}");
    assert!(f.tracked as f64 >= 0.8 * f.eligible as f64, "{f:?}");
    assert!(f.tip_rms_mm <= 4.0, "{f:?}");
    assert_eq!((f.false_poses, f.absent_poses), (0, 0), "{f:?}");
    // … 8–16 px streaks smear a 33-px marker's corners by a quarter to half
    // its side: a pose may be missing, never wrong.
    let strong = RenderOptions { motion_blur_px: (8.0, 16.0), ..no_finger() };
    for (motion, seed) in [(Motion::Smooth, 3), (Motion::RandomPoses { depth: (1.0, 1.3) }, 11)] {
        let f = run(strong, SequenceConfig { frames: 24, motion, seed, cube_absent_every: Some(6), ..Default::default() });
        println!("streak 8–16 px: {f:?}");
        assert!(f.eligible >= 15, "{f:?}");
        assert_eq!((f.false_poses, f.absent_poses), (0, 0), "{f:?}");
    }
}

#[test]
fn a_cube_at_1_5_m_is_tracked_and_farther_ones_are_never_wrong() {
    let at = |z: f64, seed| run(no_finger(), SequenceConfig { frames: 30, motion: Motion::RandomPoses { depth: (z - 0.02, z + 0.02) }, seed, ..Default::default() });
    let f = at(1.5, 5);
    println!("1.5 m: {f:?}");
    assert!(f.tracked as f64 >= 0.8 * f.eligible as f64, "{f:?}");
    assert!(f.tip_rms_mm <= 3.0, "{f:?}");
    assert_eq!(f.false_poses, 0, "{f:?}");
    for z in [1.8, 2.2] {
        let f = at(z, 5);
        println!("{z} m: {f:?}");
        assert_eq!(f.false_poses, 0, "{f:?}");
    }
}

#[test]
fn markers_at_grazing_angles_do_not_spoil_the_pose() {
    // One face seen `deg` from its normal (turned about the camera's x
    // axis), the cube spinning about that face's normal; an adjacent face is
    // then seen nearly head-on.
    for deg in [70.0f64, 80.0, 85.0] {
        let poses: Vec<Isometry3<f64>> = (0..10)
            .map(|k| {
                let spin = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5 * k as f64);
                let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI - deg.to_radians());
                Isometry3::from_parts(Translation3::new(0.05, 0.0, 1.2), tilt * spin)
            })
            .collect();
        let f = run(no_finger(), SequenceConfig { frames: 10, motion: Motion::Scripted(poses), seed: 9, ..Default::default() });
        println!("grazing {deg}°: {f:?}");
        assert!(f.tracked + 1 >= f.eligible && f.eligible >= 9, "{f:?}");
        assert!(f.tip_worst_mm <= 6.0, "{f:?}");
        assert_eq!(f.false_poses, 0, "{f:?}");
    }
}

#[test]
fn rpar_track_records_carry_the_tip_sigma() {
    let rig = StereoRig::bumblebee2_like();
    let cube = CubeModel::default_probe();
    let mut seq = SyntheticSequence::new(rig.clone(), cube.clone(), no_finger(), SequenceConfig { frames: 1, seed: 2, ..Default::default() }).expect("sequence");
    let mut est = CubePoseEstimator::new(rig, cube.clone()).expect("estimator");
    let fr = seq.frame(0).expect("frame");
    let e = est.estimate(&fr.left, &fr.right).expect("estimate");
    assert!(e.found(), "the first Smooth frame is an easy one");
    let line = rpar_tracker_markercube::cli::to_json_line(&rpar_tracker_markercube::cli::record_of(&cube, &e));
    let v: serde_json::Value = serde_json::from_str(&line).expect("json");
    let sigma = v["tip_sigma_m"].as_f64().expect("tip_sigma_m in the record");
    assert_eq!(sigma, e.tip_sigma_m);
    assert!(sigma > 0.0 && sigma < 0.004, "{line}");
}
