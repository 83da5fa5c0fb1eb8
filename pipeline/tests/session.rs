//! Editing sessions: accepted events appended, save → open → save gives
//! the same file and the same mode state; corrupted files are located
//! errors; autosaves are found again.
#![allow(missing_docs, clippy::unwrap_used)]

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_builtins::builtin_registry;
use rpar_pipeline::plan::{PlanFailure, repo_assets_root};
use rpar_pipeline::session::{Session, SessionError, autosave_file, latest_autosave};
use rpar_sdk::{Frame, InteractionMode, Pose, ProbeAction, ProbeEvent};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-session-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn event(time: f64, p_mm: [f64; 3], rotation: UnitQuaternion<f64>, action: Option<ProbeAction>) -> ProbeEvent {
    let iso = Isometry3::from_parts(Translation3::new(p_mm[0] * 1e-3, p_mm[1] * 1e-3, p_mm[2] * 1e-3), rotation);
    ProbeEvent { time, tip: Some(Pose::new(Frame::Base, Frame::Tip, iso)), action }
}

fn request_points(mode: &dyn InteractionMode) -> Vec<Point3<f64>> {
    mode.path_request().map(|r| r.points).unwrap_or_default()
}

#[test]
fn sessions_round_trip_events_and_state() {
    let dir = tmp("round-trip");
    let registry = builtin_registry(&repo_assets_root());
    let task = repo_assets_root().join("tasks/case1-pick-and-place.ron");
    let (mut session, mut planner) = Session::open(&task, &registry).unwrap();
    assert_eq!(session.path.as_deref(), Some(task.as_path()));
    let before = request_points(&*planner.mode);
    assert_eq!(before.len(), 8, "start, six control points, goal");

    // Delete the third control point, then insert one in a gap; a tilted
    // probe checks that orientations survive the file.
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1));
    let edits = [
        event(1.0, [260.8, -69.9, 425.0], tilt, Some(ProbeAction::Delete)),
        event(2.0, [255.0, 0.0, 440.0], UnitQuaternion::identity(), Some(ProbeAction::Insert)),
    ];
    for e in &edits {
        planner.mode.handle(e, &rpar_sdk::mode::ModeContext { robot: Some(&*planner.robot), interpolator: Some(&*planner.interpolator) }).unwrap();
        session.record(e);
    }
    let edited = request_points(&*planner.mode);
    assert_eq!(edited.len(), 8);
    assert_ne!(edited, before);
    assert!(edited.iter().any(|p| (p - Point3::new(0.255, 0.0, 0.44)).norm() < 1e-9), "inserted point present");
    let q = session.task.events[0].quat_wxyz.expect("tilt kept");
    assert!((UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.0, q.1, q.2, q.3)).angle_to(&tilt)) < 1e-12);
    assert_eq!(session.task.events[1].quat_wxyz, None, "identity is not written");

    // A mode parameter change is part of the session too.
    let radius = rpar_sdk::mode::ParamValue::Float(40.0);
    planner.mode.set_parameter("cylinder_radius", radius.clone()).unwrap();
    session.record_parameter(3.0, "cylinder_radius", radius.clone());

    let file = dir.join("edited.ron");
    session.save(&file).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    let (mut reopened, replanner) = Session::open(&file, &registry).unwrap();
    let replayed = request_points(&*replanner.mode);
    assert_eq!(replayed.len(), edited.len());
    for (a, b) in replayed.iter().zip(&edited) {
        assert!((a - b).norm() < 1e-12, "replayed state equals the edited one: {a} vs {b}");
    }
    assert_eq!(replanner.mode.current_step(), planner.mode.current_step());
    let param = |m: &dyn InteractionMode| m.parameters().into_iter().find(|p| p.name == "cylinder_radius").map(|p| p.value);
    assert_eq!(param(&*replanner.mode), Some(radius), "the parameter change was replayed");
    assert_eq!(reopened.to_ron().unwrap(), text, "save → open → save is the same file");
    reopened.save(&file).unwrap();
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn a_corrupted_session_is_a_located_error_and_the_autosave_is_found() {
    let dir = tmp("corrupt");
    let registry = builtin_registry(&repo_assets_root());
    let task = repo_assets_root().join("tasks/case1-pick-and-place.ron");
    let (mut session, _) = Session::open(&task, &registry).unwrap();
    let file = dir.join("work.ron");
    session.save(&file).unwrap();
    let autosaves = dir.join("autosave");
    let auto = session.autosave(&autosaves).unwrap();
    assert_eq!(auto, autosave_file(&autosaves, Some(&file)));

    // Truncate the saved session in the middle.
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, &text[..text.len() / 2]).unwrap();
    match Session::open(&file, &registry) {
        Err(SessionError::Invalid(PlanFailure::TaskSyntax { file: f, line, .. })) => {
            assert!(f.ends_with("work.ron"));
            assert!(line > 1);
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a truncated session must not open"),
    }
    let (found, _) = latest_autosave(&autosaves, Some(&file)).expect("autosave offered");
    assert_eq!(found, auto);
    assert!(Session::open(&found, &registry).is_ok(), "the autosave opens");
    assert!(latest_autosave(&autosaves, Some(&dir.join("other.ron"))).is_none());

    // An event whose quaternion is not unit is rejected with its index.
    let bad = text.replacen("events: [", "events: [(time_s: 0.5, tip_mm: Some((200.0, 0.0, 400.0)), quat_wxyz: Some((2.0, 0.0, 0.0, 0.0))),", 1);
    assert_ne!(bad, text);
    match Session::from_str(&bad, "bad.ron", &registry) {
        Err(SessionError::Invalid(PlanFailure::Event { index: 0, message, .. })) => assert!(message.contains("unit quaternion"), "{message}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a non-unit quaternion must not load"),
    }
    // A parameter the mode refuses is a located error too.
    let bad_param = text.replacen("events: [", "events: [(time_s: 0.5, set_parameter: Some((\"cfv_radius\", Float(-1.0)))),", 1);
    match Session::from_str(&bad_param, "bad.ron", &registry) {
        Err(SessionError::Invalid(PlanFailure::Event { index: 0, message, .. })) => assert!(message.contains("cfv_radius"), "{message}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a refused parameter must not load"),
    }
    // Missing files name the path.
    let missing = dir.join("nope.ron");
    let e = Session::open(&missing, &registry).err().expect("error");
    assert!(e.to_string().contains("nope.ron"), "{e}");
}

/// Case study I from a blank page: a task with no mode section, start and
/// goal placed, the free space demonstrated stroke by stroke (the strokes
/// of case I's sweep, sampled every 5 mm as a tracker would), case I's six
/// control points placed — planned like the shipped task, saved, and
/// `rpar plan` runs the saved file.
#[test]
fn a_blank_task_built_from_events_plans_and_its_file_runs() {
    use rpar_mode_pick_place::section::{CfvSpec, PickPlaceSection};
    use rpar_pipeline::plan::task::{ScriptedEvent, TaskFile};
    use rpar_sdk::mode::ParamValue;

    let registry = builtin_registry(&repo_assets_root());
    let case1: TaskFile = ron::from_str(&std::fs::read_to_string(repo_assets_root().join("tasks/case1-pick-and-place.ron")).unwrap()).unwrap();
    let section: PickPlaceSection = ron::from_str(case1.mode_section.get_ron()).unwrap();
    let CfvSpec::Sweep { radius_mm, strokes_mm, .. } = &section.cfv else { panic!("case I sweeps its CFV") };

    let mut task = TaskFile::blank("from scratch", "robot/scorbot-er7", "mode/pick-and-place");
    assert!(!task.has_section());
    let mut t = 0.0;
    let mut push = |task: &mut TaskFile, tip: Option<(f64, f64, f64)>, action: Option<ProbeAction>| {
        t += 0.05;
        task.events.push(ScriptedEvent { time_s: t, tip_mm: tip, action, quat_wxyz: None, set_parameter: None });
    };
    task.events.push(ScriptedEvent::parameter(0.0, "cfv_radius", ParamValue::Float(*radius_mm)));
    task.events.push(ScriptedEvent::parameter(0.0, "cylinder_radius", ParamValue::Float(30.0)));
    push(&mut task, Some(section.start_mm), Some(ProbeAction::Primary));
    push(&mut task, Some(section.goal_mm), Some(ProbeAction::Primary));
    push(&mut task, None, Some(ProbeAction::NextStep));
    for stroke in strokes_mm {
        push(&mut task, Some(stroke[0]), Some(ProbeAction::Primary));
        for w in stroke.windows(2) {
            let (a, b) = (Point3::new(w[0].0, w[0].1, w[0].2), Point3::new(w[1].0, w[1].1, w[1].2));
            let n = ((b - a).norm() / 5.0).ceil().max(1.0) as usize;
            for k in 1..=n {
                let p = a + (b - a) * (k as f64 / n as f64);
                push(&mut task, Some((p.x, p.y, p.z)), None);
            }
        }
        push(&mut task, None, Some(ProbeAction::Release));
    }
    push(&mut task, None, Some(ProbeAction::NextStep));
    for &c in &section.control_points_mm {
        push(&mut task, Some(c), Some(ProbeAction::Primary));
    }

    let (mut session, planner) = Session::new_task(&task, &registry).unwrap();
    assert!(session.path.is_none(), "a new task was never saved");
    assert_eq!(planner.mode.current_step(), 2, "creating control points");
    assert_eq!(request_points(&*planner.mode).len(), 8, "start, six control points, goal");
    let replan = planner.replan().unwrap();
    assert!(replan.samples.issues.is_empty(), "{:?}", replan.samples.issues.first());
    let (_, traj, _) = replan.plan.as_ref().expect("planned");
    // The same path as the shipped task (whose section also names an IK
    // seed and obstacles, which change neither the IK branch nor the timing here).
    let shipped = rpar_pipeline::plan::Planner::from_task(&repo_assets_root().join("tasks/case1-pick-and-place.ron"), &registry).unwrap().replan().unwrap();
    let shipped_t = shipped.plan.as_ref().unwrap().1.duration;
    assert!((traj.duration - shipped_t).abs() <= 1e-6 * shipped_t, "from scratch T = {} s, shipped {shipped_t} s", traj.duration);

    let dir = tmp("blank");
    let file = dir.join("from-scratch.ron");
    session.save(&file).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("mode_section: ()"), "a blank task says so");
    let report = rpar_pipeline::plan::run_plan(&file, &dir.join("out"), &registry).unwrap();
    assert!(report.checks.passed);
    assert!((report.duration_s.unwrap() - traj.duration).abs() < 1e-9, "rpar plan gives the editor's figure");
}
