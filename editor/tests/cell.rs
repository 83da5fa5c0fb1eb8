//! Commissioning a cell with the `rpar` binary on rendered stereo pairs of
//! known ground truth: `rpar register`, `calibrate-tip`, `calibrate-cube`
//! and `rpar record` create and update one cell file that `rpar track` and
//! the tracker then read.

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::cell::Cell;
use rpar_tracker_markercube::cube::{CubeModel, MarkerModel};
use rpar_tracker_markercube::registration::Registration;
use rpar_tracker_markercube::sources::{StereoFrame, write_image};
use rpar_tracker_markercube::stereo_rig::StereoRig;
use rpar_tracker_markercube::synthetic::{Motion, RenderOptions, SequenceConfig, SyntheticRenderer, SyntheticSequence, fiducial_pair};

fn rpar() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rpar"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn run(cmd: &mut Command) -> (bool, String, String) {
    let out = cmd.output().expect("run rpar");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Writes pairs as `dir/left/NNN.png`, `dir/right/NNN.png`.
fn write_pairs(dir: &Path, pairs: impl Iterator<Item = StereoFrame>) -> (PathBuf, PathBuf) {
    let (l, r) = (dir.join("left"), dir.join("right"));
    std::fs::create_dir_all(&l).expect("left");
    std::fs::create_dir_all(&r).expect("right");
    for (k, f) in pairs.enumerate() {
        write_image(&l.join(format!("{k:03}.png")), &f.left).expect("write left");
        write_image(&r.join(format!("{k:03}.png")), &f.right).expect("write right");
    }
    (l, r)
}

fn camera() -> Registration {
    Registration::look_at(&Point3::new(0.9, -0.3, 1.05), &Point3::new(0.3, 0.0, 0.1)).expect("look_at")
}

#[test]
fn a_cell_is_commissioned_from_rendered_sequences() {
    let dir = scratch("cell-commissioning");
    let rig = StereoRig::bumblebee2_like();
    rig.save(&dir.join("stereo.yaml")).expect("stereo.yaml");
    let cell = dir.join("cell.ron");

    // 1. Registration: a 150 mm fiducial (id 20) lying at (300, 120, 0) mm, turned 23° about z.
    let t_b_m = Isometry3::from_parts(Translation3::new(0.30, 0.12, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 23f64.to_radians()));
    let truth = camera().t_c_b.iso;
    let mut renderer = SyntheticRenderer::new(rig.clone(), &CubeModel::default_probe(), RenderOptions::default()).expect("renderer");
    let (l, r) = write_pairs(&dir.join("fiducial"), (0..10).map(|k| {
        let [left, right] = fiducial_pair(&mut renderer, 20, 0.15, &(truth * t_b_m), k).expect("render");
        StereoFrame { left, right, stamp: None, label: String::new() }
    }));
    // Without a fiducial the command says what to give.
    let (ok, _, err) = run(rpar().args(["register", "--cell"]).arg(&cell).arg("--left-dir").arg(&l).arg("--right-dir").arg(&r));
    assert!(!ok && err.contains("has no fiducial") && err.contains("--fiducial-id"), "{err}");
    assert!(!cell.exists(), "a refused command writes no cell");
    let (ok, out, err) = run(rpar()
        .args(["register", "--json", "--cell"])
        .arg(&cell)
        .arg("--calib")
        .arg(dir.join("stereo.yaml"))
        .args(["--fiducial-id", "20", "--fiducial-mm", "150", "--fiducial-xyz-mm", "300,120,0", "--fiducial-rpy-deg", "0,0,23"])
        .arg("--left-dir")
        .arg(&l)
        .arg("--right-dir")
        .arg(&r));
    assert!(ok, "register failed: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["report"]["frames_used"], 10, "{out}");
    let reg = Registration::load(&dir.join("registration.json")).expect("registration.json");
    let dt = (reg.t_c_b.iso.translation.vector - truth.translation.vector).norm();
    let dr = reg.t_c_b.iso.rotation.angle_to(&truth.rotation).to_degrees();
    println!("rpar register: {:.3} mm, {:.4}°", dt * 1e3, dr);
    assert!(dt <= 0.001 && dr <= 0.2, "registration off by {:.3} mm / {dr:.3}°", dt * 1e3);
    let c = Cell::load(&cell).expect("cell.ron");
    assert_eq!(c.tracker.id, "tracker/stereo-marker-cube");
    assert_eq!((c.tracker.config.get("calib"), c.tracker.config.get("registration")), (Some("stereo.yaml"), Some("registration.json")));
    assert_eq!(c.fiducial.as_ref().map(|f| (f.id, f.side_mm)), Some((20, 150.0)));

    // 2. Tip: the probe pivoted about its tip; the model's tip starts 8 mm off.
    let real = CubeModel::default_probe();
    let mut nominal = real.clone();
    nominal.tip += Vector3::new(0.004, -0.003, 0.006);
    nominal.save(&dir.join("cube.json")).expect("cube.json");
    let mut c = Cell::load(&cell).expect("cell");
    c.set_tracker_option("cube", "cube.json");
    c.save(&cell).expect("save cell");
    let render = RenderOptions { occlusion_probability: 0.0, ..RenderOptions::default() };
    let config = SequenceConfig { frames: 30, fps: 30.0, motion: Motion::Pivot { tip_c: Point3::new(0.02, 0.04, 1.0), amplitude: 0.5 }, cube_absent_every: None, seed: 9 };
    let mut seq = SyntheticSequence::new(rig.clone(), real.clone(), render, config).expect("sequence");
    let (pl, pr) = write_pairs(&dir.join("pivot"), (0..30).map(|i| {
        let f = seq.frame(i).expect("frame");
        StereoFrame { left: f.left, right: f.right, stamp: None, label: String::new() }
    }));
    // The fiducial pairs show no cube: a typed refusal, the cube file untouched.
    let (ok, _, err) = run(rpar().args(["calibrate-tip", "--cell"]).arg(&cell).arg("--left-dir").arg(&l).arg("--right-dir").arg(&r));
    assert!(!ok && err.contains("pivot calibration: 0 usable views"), "{err}");
    let (ok, out, err) = run(rpar().args(["calibrate-tip", "--cell"]).arg(&cell).arg("--left-dir").arg(&pl).arg("--right-dir").arg(&pr));
    assert!(ok, "calibrate-tip failed: {err}");
    println!("{out}");
    let tip = CubeModel::load(&dir.join("cube.json")).expect("cube.json").tip;
    assert!((tip - real.tip).norm() <= 0.0005, "tip off by {:.3} mm", (tip - real.tip).norm() * 1e3);

    // 3. Cube: markers 1–4 of the real cube off by 2 mm / 2°.
    let mut perturbed = real.clone();
    for (k, m) in perturbed.markers.iter_mut().enumerate().skip(1) {
        let s = k as f64;
        let d = Isometry3::from_parts(Translation3::new(0.0012 * s.sin(), 0.0012 * s.cos(), 0.0011), UnitQuaternion::from_scaled_axis(Vector3::new(s.cos(), 0.5, s.sin()).normalize() * 2f64.to_radians()));
        *m = MarkerModel::from_pose(m.id, d * m.pose, m.side);
    }
    let config = SequenceConfig { frames: 40, fps: 30.0, motion: Motion::RandomPoses { depth: (0.6, 0.9) }, cube_absent_every: None, seed: 11 };
    let mut seq = SyntheticSequence::new(rig.clone(), perturbed.clone(), render, config).expect("sequence");
    let (cl, cr) = write_pairs(&dir.join("turned"), (0..40).map(|i| {
        let f = seq.frame(i).expect("frame");
        StereoFrame { left: f.left, right: f.right, stamp: None, label: String::new() }
    }));
    let (ok, out, err) = run(rpar().args(["calibrate-cube", "--cell"]).arg(&cell).arg("--left-dir").arg(&cl).arg("--right-dir").arg(&cr));
    assert!(ok, "calibrate-cube failed: {err}");
    println!("{out}");
    assert!(out.contains("marker  frames  rms_px"), "{out}");
    let cube = CubeModel::load(&dir.join("cube.json")).expect("cube.json");
    for (m, t) in cube.markers.iter().zip(&perturbed.markers) {
        let dt = (m.pose.translation.vector - t.pose.translation.vector).norm();
        let dr = m.pose.rotation.angle_to(&t.pose.rotation).to_degrees();
        assert!(dt <= 0.0003 && dr <= 0.2, "marker {}: {:.3} mm / {dr:.3}°", m.id, dt * 1e3);
    }
    assert!((cube.tip - real.tip).norm() <= 0.0005, "the calibrated tip is kept");

    // 4. Record from the cell's camera, replay the recording through the tracker.
    let rec = dir.join("recording");
    let (ok, out, err) = run(rpar().args(["record", "--frames", "6", "--cell"]).arg(&cell).arg("--source").arg(format!("folders:{},{}", pl.display(), pr.display())).arg("--out").arg(&rec));
    assert!(ok, "record failed: {err}");
    assert!(out.contains("recorded 6 pairs (6 with the cube tracked)"), "{out}");
    assert_eq!(std::fs::read_to_string(rec.join("poses.jsonl")).expect("poses").lines().count(), 6);
    let (ok, _, err) = run(rpar().args(["record", "--frames", "6", "--cell"]).arg(&cell).arg("--out").arg(&rec));
    assert!(!ok && err.contains("not empty"), "recording over a recording is refused: {err}");
    let (ok, out, err) = run(rpar().args(["track", "--cell"]).arg(&cell).arg("--option").arg(format!("source=recording:{}", rec.display())));
    assert!(ok, "track failed: {err}");
    let found = out.lines().filter(|l| l.contains("\"found\":true")).count();
    assert_eq!(found, 6, "{out}");
}

#[test]
fn a_broken_cell_file_is_refused_with_its_position() {
    let dir = scratch("cell-broken");
    let cell = dir.join("cell.ron");
    std::fs::write(&cell, "(tracker: (id: \"tracker/stereo-marker-cube\"), robot: Some(\"robot/scorbot-er7\"), camera: 3)").expect("write");
    let (ok, _, err) = run(rpar().args(["calibrate-tip", "--cell"]).arg(&cell));
    assert!(!ok && err.contains("cell.ron:1:") && err.contains("camera"), "{err}");
    std::fs::write(&cell, "(tracker: (id: \"tracker/no-such-tracker\"))").expect("write");
    let (ok, _, err) = run(rpar().args(["calibrate-tip", "--cell"]).arg(&cell));
    assert!(!ok && err.contains("is not registered") && err.contains("tracker/stereo-marker-cube"), "{err}");
    assert_eq!(std::fs::read_to_string(&cell).expect("cell"), "(tracker: (id: \"tracker/no-such-tracker\"))", "a refused cell is left as it was");
}

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

#[test]
fn the_demo_cell_runs_the_tracker_of_the_default_run() {
    use rpar_editor::cli::{EditArgs, edit_selection};
    use rpar_sdk::ProviderKind;
    use rpar_sdk::registry::TrackerKind;
    let registry = rpar_builtins::builtin_registry(&assets());
    let args = EditArgs { cell: Some(assets().join("cells/demo/cell.ron")), no_task: true, ..EditArgs::default() };
    let selection = edit_selection(&args, &assets(), &registry).expect("selection");
    let tracker = selection.get(ProviderKind::Tracker).expect("tracker selected").clone();
    assert_eq!(tracker.id, "tracker/stereo-marker-cube");
    assert_eq!(selection.get(ProviderKind::Robot).map(|r| r.id.as_str()), Some("robot/scorbot-er7"));
    // Relative paths resolve against the cell's folder: the replay runs through the real tracker.
    let mut t = registry.create::<TrackerKind>(&tracker.id, &tracker.config).expect("tracker from the cell");
    let mut fresh = 0;
    for k in 0..8 {
        if t.poll(k as f64 / 30.0).expect("poll").is_some_and(|p| !p.stale) {
            fresh += 1;
        }
    }
    assert!(fresh >= 6, "the replayed probe is tracked ({fresh} of 8 frames)");
    // --virtual-probe and --use tracker/… still win over the cell.
    let args = EditArgs { cell: Some(assets().join("cells/demo/cell.ron")), no_task: true, virtual_probe: true, ..EditArgs::default() };
    let sel = edit_selection(&args, &assets(), &registry).expect("selection");
    assert_eq!(sel.get(ProviderKind::Tracker).map(|t| t.id.as_str()), Some("tracker/virtual"));
}

#[test]
fn a_task_names_its_cell_and_must_share_its_robot() {
    use rpar_pipeline::plan::{PlanFailure, Planner};
    let registry = rpar_builtins::builtin_registry(&assets());
    let dir = scratch("cell-task");
    let task = std::fs::read_to_string(assets().join("tasks/case1-pick-and-place.ron")).expect("case I");
    let at = task.find("robot:").expect("robot field");
    let cell = assets().join("cells/demo/cell.ron");
    let with_cell = format!("{}cell: Some({:?}),\n    {}", &task[..at], cell.display().to_string(), &task[at..]);
    std::fs::write(dir.join("task.ron"), &with_cell).expect("write");
    Planner::from_task(&dir.join("task.ron"), &registry).expect("a task in the demo cell loads");
    // The editor opening that task tracks with the cell's tracker.
    let args = rpar_editor::cli::EditArgs { task: Some(dir.join("task.ron")), ..Default::default() };
    let sel = rpar_editor::cli::edit_selection(&args, &assets(), &registry).expect("selection");
    let tracker = sel.get(rpar_sdk::ProviderKind::Tracker).expect("tracker");
    assert_eq!(tracker.config.get("assets_root"), Some(cell.parent().expect("dir").display().to_string().as_str()));
    // A cell of another robot is refused where the task names it.
    let other = dir.join("ur5-cell.ron");
    std::fs::write(&other, "Cell(robot: Some(\"robot/ur5\"), tracker: (id: \"tracker/virtual\"))").expect("write");
    let mismatched = format!("{}cell: Some(\"ur5-cell.ron\"),\n    {}", &task[..at], &task[at..]);
    std::fs::write(dir.join("mismatch.ron"), &mismatched).expect("write");
    match Planner::from_task(&dir.join("mismatch.ron"), &registry) {
        Err(PlanFailure::TaskSyntax { message, line, .. }) => {
            assert!(message.contains("robot/ur5") && message.contains("robot/scorbot-er7"), "{message}");
            assert!(line > 1, "points at the cell field");
        }
        other => panic!("expected a refusal, got {:?}", other.map(|_| ())),
    }
}
