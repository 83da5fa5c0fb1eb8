//! Cube self-calibration and pivot calibration on rendered images.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpar_tracker_markercube::calibration::{calibrate_cube, pivot_calibration};
use rpar_tracker_markercube::cube::{CubeModel, MarkerModel};
use rpar_tracker_markercube::pose::CubePoseEstimator;
use rpar_tracker_markercube::stereo_rig::{Side, StereoRig};
use rpar_tracker_markercube::synthetic::{Motion, RenderOptions, SequenceConfig, SyntheticSequence};

/// A random unit vector (rejection sampling in the unit ball).
pub(crate) fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if let Some(u) = v.try_normalize(1e-3)
            && v.norm() <= 1.0
        {
            return u;
        }
    }
}

#[test]
fn cube_calibration_recovers_perturbed_marker_transforms() {
    let nominal = CubeModel::default_probe();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // The real cube: markers 1–4 off by 2 mm and 2° (random directions); marker 0 defines T.
    let mut truth = nominal.clone();
    for m in truth.markers.iter_mut().skip(1) {
        let d = Isometry3::from_parts(Translation3::from(unit(&mut rng) * 0.002), UnitQuaternion::from_scaled_axis(unit(&mut rng) * 2f64.to_radians()));
        *m = MarkerModel::from_pose(m.id, d * m.pose, m.side);
    }
    let rig = StereoRig::bumblebee2_like();
    let config = SequenceConfig { frames: 40, fps: 30.0, motion: Motion::RandomPoses { depth: (0.6, 0.9) }, cube_absent_every: None, seed: 11 };
    let render = RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() };
    let mut seq = SyntheticSequence::new(rig.clone(), truth.clone(), render, config).expect("sequence");
    let est = CubePoseEstimator::new(rig.clone(), nominal.clone()).expect("estimator");
    let mut frames = Vec::new();
    for i in 0..40 {
        let f = seq.frame(i).expect("frame");
        let l = est.detect(Side::Left, &f.left, None).expect("detect");
        let r = est.detect(Side::Right, &f.right, None).expect("detect");
        let ids: std::collections::BTreeSet<i32> = l.iter().chain(&r).map(|d| d.id).collect();
        if ids.len() >= 2 {
            frames.push([l, r]);
        }
    }
    let cal = calibrate_cube(&rig, &nominal, &frames, 0).expect("calibration");
    println!("cube calibration: {} frames, rms {:.3} px, views {:?}", cal.frames_used, cal.rms_px, cal.observations);
    let mut worst = (0.0f64, 0.0f64);
    for (m, t) in cal.model.markers.iter().zip(&truth.markers) {
        let dt = (m.pose.translation.vector - t.pose.translation.vector).norm();
        let dr = m.pose.rotation.angle_to(&t.pose.rotation).to_degrees();
        println!("marker {}: {:.3} mm {:.3}°", m.id, dt * 1e3, dr);
        worst = (worst.0.max(dt), worst.1.max(dr));
    }
    let before = nominal.markers.iter().zip(&truth.markers).map(|(m, t)| (m.pose.translation.vector - t.pose.translation.vector).norm()).fold(0.0, f64::max);
    assert!(before > 0.0019, "the perturbation must be there");
    assert!(worst.0 <= 0.0003, "worst marker translation error {:.3} mm", worst.0 * 1e3);
    assert!(worst.1 <= 0.2, "worst marker rotation error {:.3}°", worst.1);
}

#[test]
fn pivot_calibration_recovers_the_tip_from_tracked_poses() {
    let cube = CubeModel::default_probe();
    let rig = StereoRig::bumblebee2_like();
    let config = SequenceConfig {
        frames: 30,
        fps: 30.0,
        motion: Motion::Pivot { tip_c: Point3::new(0.05, 0.05, 1.1), amplitude: 0.5 },
        cube_absent_every: None,
        seed: 5,
    };
    let render = RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() };
    let mut seq = SyntheticSequence::new(rig.clone(), cube.clone(), render, config).expect("sequence");
    let mut est = CubePoseEstimator::new(rig, cube.clone()).expect("estimator");
    let mut poses = Vec::new();
    for i in 0..30 {
        let f = seq.frame(i).expect("frame");
        if let Some(p) = est.estimate(&f.left, &f.right).expect("estimate").pose {
            poses.push(p);
        }
    }
    assert!(poses.len() >= 20, "only {} poses tracked", poses.len());
    let pivot = pivot_calibration(&poses).expect("pivot");
    let err = (pivot.tip_t - cube.tip).norm();
    println!("pivot: {} poses, tip error {:.3} mm, pivot error {:.3} mm, rms {:.3} mm", poses.len(), err * 1e3, (pivot.pivot_c - Point3::new(0.05, 0.05, 1.1)).norm() * 1e3, pivot.rms_m * 1e3);
    assert!(err <= 0.0005, "tip error {:.3} mm", err * 1e3);
}

#[test]
fn pivot_calibration_rejects_poses_without_rotation() {
    let p = Isometry3::translation(0.0, 0.0, 1.0);
    assert!(pivot_calibration(&[p, p, p, p]).is_err());
    assert!(pivot_calibration(&[p]).is_err());
}
