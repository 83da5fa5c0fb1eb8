//! Case studies II and III with the tracker in the loop (issue 21): the
//! tracing hand of each task (its ground-truth curve, at the task's trace
//! timing) is recorded as a probe motion in the base frame, rendered by the
//! synthetic stereo cameras through the demo registration and tracked by the
//! real `tracker/stereo-marker-cube` (detection, triangulation, fit, One-Euro
//! filter, registration to B). The tracked tips replace the task's
//! Gaussian-noise trace and the mode reports the curve model's accuracy
//! against the ground truth — with the tracker's noise instead of a model of it.
//!
//! The recordings are shipped (`assets/tracking/demo-probe-case2.json`,
//! `…-case3.json`, replayed by the cells `assets/cells/case2/`, `case3/`
//! that the tasks name); `RPAR_REGENERATE=1` rewrites them.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_mode_path_follow::synth::GroundTruth;
use rpar_mode_path_follow::task::PathFollowTask;
use rpar_pipeline::plan::{Planner, repo_assets_root};
use rpar_sdk::registry::TrackerKind;
use rpar_sdk::ProviderConfig;
use rpar_tracker_markercube::registration::Registration;
use rpar_tracker_markercube::synthetic::{ProbeRecording, RecordedTipPose};

const FPS: f64 = 30.0;

/// The tracing hand: the tip on the curve at the task trace's timing
/// (`u = (1 − cos πi/n)/2`), the probe leaning 35° from the surface normal
/// towards the camera so the cube faces it.
fn recording(gt: &GroundTruth, samples: usize, camera_b: &Point3<f64>, what: &str) -> ProbeRecording {
    let n = samples - 1;
    let tip_poses_b = (0..samples)
        .map(|i| {
            let u = 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / n as f64).cos());
            let p = gt.point(u);
            let normal = gt.normal(u);
            let to_camera = (camera_b - p).normalize();
            let side = normal.cross(&to_camera).try_normalize(1e-9).unwrap_or_else(Vector3::x);
            let lean = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(side), 35f64.to_radians());
            let axis = lean * normal;
            let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis).expect("axis");
            RecordedTipPose::from_isometry(i as f64 / FPS, &Isometry3::from_parts(Translation3::from(p.coords), rot))
        })
        .collect();
    ProbeRecording { description: Some(format!("{what}: the tip along the ground-truth curve at the task's trace timing, the probe leaning 35° from the surface normal towards the camera (tests/tracker_loop)")), fps: FPS, tip_poses_b }
}

struct Figures {
    tracked: usize,
    frames: usize,
    trace_rms_mm: f64,
    model_mean_mm: f64,
    model_max_mm: f64,
    free_mean_mm: f64,
    free_max_mm: f64,
}

fn run_case(task_name: &str, tag: &str) -> Figures {
    let assets = repo_assets_root();
    let task_path = assets.join("tasks").join(task_name);
    let text = std::fs::read_to_string(&task_path).unwrap();
    let mut task = PathFollowTask::from_ron(&text, task_name).unwrap();
    let gt = task.mode_section.ground_truth.clone().expect("ground truth");
    let registration = Registration::load(&assets.join("tracking/registration-demo.json")).unwrap();
    let rec = recording(&gt, task.mode_section.trace_mm.len(), &registration.camera_in_base(), tag);
    let shipped = assets.join(format!("tracking/demo-probe-{tag}.json"));
    if std::env::var_os("RPAR_REGENERATE").is_some() {
        rec.save(&shipped).unwrap();
    }
    let stored = ProbeRecording::load(&shipped).unwrap_or_else(|e| panic!("{e} (regenerate with RPAR_REGENERATE=1)"));
    assert_eq!(stored, rec, "{} is not what this test generates; regenerate with RPAR_REGENERATE=1", shipped.display());

    // The real tracker on the rendered replay, as the editor runs it.
    let registry = rpar_builtins::builtin_registry(&assets);
    let config = ProviderConfig::default()
        .with("source", "synthetic")
        .with("replay", &shipped.display().to_string())
        .with("registration", &assets.join("tracking/registration-demo.json").display().to_string());
    let mut tracker = registry.create::<TrackerKind>("tracker/stereo-marker-cube", &config).unwrap();
    let mut trace = Vec::new();
    let mut errors = Vec::new();
    for i in 0..rec.frames() {
        let Some(pose) = tracker.poll(i as f64 / FPS).unwrap() else { continue };
        if pose.stale {
            continue;
        }
        let tip = pose.tip_position();
        errors.push((tip - Point3::from(rec.frame_tip_pose_b(i).translation.vector)).norm());
        trace.push([tip.x * 1e3, tip.y * 1e3, tip.z * 1e3]);
    }
    let trace_rms_mm = 1e3 * (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();

    let metrics = |task: &PathFollowTask| {
        let text = ron::ser::to_string(task).unwrap();
        let planner = Planner::from_task_str(&text, &task_path.display().to_string(), &registry).unwrap();
        planner.mode.report_metrics(&planner.context())
    };
    let free = metrics(&task);
    task.mode_section.trace_mm = trace.clone();
    let tracked = metrics(&task);
    Figures {
        tracked: trace.len(),
        frames: rec.frames(),
        trace_rms_mm,
        model_mean_mm: tracked["tracking_mean_mm"],
        model_max_mm: tracked["tracking_max_mm"],
        free_mean_mm: free["tracking_mean_mm"],
        free_max_mm: free["tracking_max_mm"],
    }
}

fn check(task: &str, tag: &str) {
    let f = run_case(task, tag);
    println!(
        "{task}: tracked {}/{} frames, tip RMS {:.2} mm; curve model vs ground truth: tracker in the loop mean {:.2} mm, max {:.2} mm (Gaussian σ = 1.5 mm trace: mean {:.2} mm, max {:.2} mm)",
        f.tracked, f.frames, f.trace_rms_mm, f.model_mean_mm, f.model_max_mm, f.free_mean_mm, f.free_max_mm
    );
    assert!(f.tracked as f64 >= 0.95 * f.frames as f64, "{task}: only {} of {} frames tracked", f.tracked, f.frames);
    assert!(f.trace_rms_mm < 3.0, "{task}: tracked tip RMS {:.2} mm", f.trace_rms_mm);
    assert!(f.model_mean_mm < 2.0, "{task}: curve model mean error {:.2} mm with the tracker in the loop", f.model_mean_mm);
}

#[test]
fn case2_through_the_tracker() {
    check("case2-s-curve.ron", "case2");
}

#[test]
fn case3_through_the_tracker() {
    check("case3-circle.ron", "case3");
}

