//! A full pick-and-place session in a headless app (MinimalPlugins), driven
//! by injected probe poses and key presses: demonstrate a CFV, create the
//! control points, delete and insert one, plan, simulate, export, save —
//! asserting the entities, states and files at each step.

use std::time::Duration;

use bevy::prelude::*;
use nalgebra::Point3;
use rpar_pipeline::session::Session;
use rpar_sdk::Shape;

use crate::headless::ScriptedProbe;
use crate::interaction::{ModeFeedback, WorkflowStep};
use crate::overlay_view::{ActiveOverlay, OverlayEntity};
use crate::plan_view::Playback;
use crate::replan::PlanState;
use crate::robot_view::{LinkHighlight, RobotConfiguration};
use crate::session::EditorSession;

fn mm(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x * 1e-3, y * 1e-3, z * 1e-3)
}

struct Harness {
    app: App,
    probe: ScriptedProbe,
    dir: std::path::PathBuf,
}

impl Harness {
    fn new(task_text: &str, name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rpar-editor-session-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let task = dir.join("task.ron");
        std::fs::write(&task, task_text).unwrap();
        let (app, probe) = crate::headless::headless_session_app(&task, &dir.join("autosave")).unwrap();
        assert!(app.world().resource::<EditorSession>().load_failure.is_none(), "{:?}", app.world().resource::<EditorSession>().load_failure);
        Self { app, probe, dir }
    }

    fn move_to(&mut self, p: Point3<f64>) {
        self.probe.set(Some(p));
        self.app.update();
    }

    fn press(&mut self, key: KeyCode) {
        crate::headless::tap_key(&mut self.app, key);
    }

    fn step(&self) -> usize {
        self.app.world().resource::<State<WorkflowStep>>().get().0
    }

    fn last_error(&self) -> Option<String> {
        self.app.world().resource::<ModeFeedback>().last_error.clone()
    }

    fn item_len(&self, id: &str) -> Option<usize> {
        self.app.world().resource::<ActiveOverlay>().overlay.items.iter().find(|i| i.id == id).map(|i| match &i.shape {
            Shape::Points(p) | Shape::Polyline(p) => p.len(),
            Shape::Spheres { centres, .. } => centres.len(),
            _ => 0,
        })
    }

    fn entities(&mut self, id: &str) -> usize {
        let world = self.app.world_mut();
        let mut q = world.query::<&OverlayEntity>();
        q.iter(world).filter(|e| e.id == id).count()
    }

    fn request_points(&self) -> Vec<Point3<f64>> {
        let providers = self.app.world().resource::<crate::Providers>();
        let mode = providers.mode.as_ref().unwrap().lock().unwrap();
        mode.path_request().map(|r| r.points).unwrap_or_default()
    }

    /// Updates until the plan of the newest request is published.
    fn settle_plan(&mut self) {
        for _ in 0..3000 {
            self.app.update();
            let s = self.app.world().resource::<PlanState>();
            if !s.is_running() && s.current.as_ref().is_some_and(|(g, _)| *g == s.requested) {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        panic!("the plan did not finish");
    }
}

/// Case study I without control points: the session starts at "create control points".
fn task_without_points() -> String {
    let text = std::fs::read_to_string(crate::assets::assets_root().join("tasks/case1-pick-and-place.ron")).unwrap();
    let start = text.find("control_points_mm: [").unwrap();
    let end = start + text[start..].find(']').unwrap() + 1;
    format!("{}control_points_mm: []{}", &text[..start], &text[end..])
}

const CONTROL_POINTS_MM: [(f64, f64, f64); 6] =
    [(206.8, -173.6, 380.0), (218.4, -158.7, 418.0), (260.8, -69.9, 425.0), (260.8, 69.9, 425.0), (218.4, 158.7, 418.0), (206.8, 173.6, 380.0)];

#[test]
fn a_full_pick_and_place_session() {
    let mut h = Harness::new(&task_without_points(), "full");
    assert_eq!(h.step(), 2, "a task with start, goal and CFV but no points opens at 'create control points'");
    let cfv_before = h.item_len("cfv").expect("the task's CFV is shown");
    assert_eq!(h.entities("cfv"), 1, "the CFV is drawn as one surface");

    // Demonstrate more free space: back to the demonstration step, one stroke.
    h.press(KeyCode::PageUp);
    assert_eq!(h.step(), 1, "{:?}", h.last_error());
    h.move_to(mm(255.0, -40.0, 430.0));
    h.press(KeyCode::Space);
    for k in 0..=16 {
        h.move_to(mm(255.0, -40.0 + 5.0 * f64::from(k), 430.0));
    }
    h.press(KeyCode::KeyR);
    assert_eq!(h.item_len("demonstration"), Some(17), "the stroke's samples are shown");
    h.press(KeyCode::PageDown);
    assert_eq!(h.step(), 2, "{:?}", h.last_error());
    assert_eq!(h.item_len("cfv"), Some(cfv_before + 17), "the stroke joined the CFV");
    assert_eq!(h.entities("cfv"), 1);
    assert_eq!(h.entities("demonstration"), 0);

    // Control points.
    let generation0 = h.app.world().resource::<ModeFeedback>().path_generation;
    for &(x, y, z) in &CONTROL_POINTS_MM {
        h.move_to(mm(x, y, z));
        h.press(KeyCode::Space);
        assert!(h.last_error().is_none(), "{:?}", h.last_error());
    }
    assert_eq!(h.item_len("control-points"), Some(6));
    assert_eq!(h.entities("control-points"), 6, "one entity per control point");
    assert_eq!(h.app.world().resource::<ModeFeedback>().path_generation, generation0 + 6);
    let placed = h.request_points();
    assert_eq!(placed.len(), 8);

    // Modify: delete the third point, insert it again in its gap.
    h.press(KeyCode::PageDown);
    assert_eq!(h.step(), 3, "{:?}", h.last_error());
    let (x, y, z) = CONTROL_POINTS_MM[2];
    h.move_to(mm(x, y, z));
    assert_eq!(h.item_len("selection"), Some(1), "the nearest point is highlighted");
    h.press(KeyCode::Delete);
    assert_eq!(h.item_len("control-points"), Some(5), "{:?}", h.last_error());
    assert_eq!(h.entities("control-points"), 5);
    h.move_to(mm(x, y, z));
    h.press(KeyCode::Insert);
    assert_eq!(h.item_len("control-points"), Some(6), "{:?}", h.last_error());
    let modified = h.request_points();
    for (a, b) in modified.iter().zip(&placed) {
        assert!((a - b).norm() < 1e-12, "the point came back to its place");
    }

    // Plan: the background job publishes a checked, optimised, simulated result.
    h.settle_plan();
    let outcome = {
        let s = h.app.world().resource::<PlanState>();
        s.current.as_ref().unwrap().1.clone().expect("plan succeeded")
    };
    let traj = outcome.trajectory().expect("the path passed its checks").clone();
    assert!(traj.duration > 0.5 && traj.duration < 20.0, "T = {}", traj.duration);
    assert!(outcome.replan.as_ref().unwrap().samples.issues.is_empty());
    assert_eq!(outcome.ladder.len(), 5, "the κ_τ ladder was solved");
    let ladder: Vec<f64> = outcome.ladder.iter().map(|(_, t)| t.as_ref().unwrap().duration).collect();
    assert!(ladder.windows(2).all(|w| w[0] < w[1]), "larger κ_τ, longer trajectory: {ladder:?}");
    let sim = outcome.simulation().expect("simulated").clone();
    // At the task's κ_τ the plain PD + gravity controller halts early on
    // torque (the §4.5.3 loop of `rpar plan` would re-plan): the summary
    // says so and playback shows the halting link.
    assert!(sim.steps() > 0);
    if let Some(halt) = &sim.halt {
        assert!(outcome.summary.contains("simulation halted"), "{}", outcome.summary);
        assert!(halt.mu > 1.0);
        // The §4.5.3 loop ran in the background and found what completes.
        let tuning = outcome.tuning.as_ref().expect("the loop ran on the halt");
        let tuned = tuning.tuned.as_ref().expect("the loop found a trajectory that completes");
        assert!(tuned.report.completed() && tuned.report.max_mu() <= 1.0);
        let hint = crate::planning_panels::loop_hint(tuning);
        assert!(hint.text.contains(&format!("κ_τ = {}", tuned.kappa_tau)), "{}", hint.text);
    }
    h.press(KeyCode::PageDown);
    assert_eq!(h.step(), 4, "{:?}", h.last_error());

    // Simulate: playback moves the robot along the simulated joint values.
    h.press(KeyCode::PageDown);
    assert_eq!(h.step(), 5);
    h.app.world_mut().resource_mut::<Playback>().restart();
    h.app.world_mut().resource_mut::<Playback>().playing = false;
    h.app.world_mut().resource_mut::<Playback>().time = 0.5 * traj.duration;
    h.app.update();
    let k = ((0.5 * traj.duration / sim.period).floor() as usize).min(sim.steps() - 1);
    let q = h.app.world().resource::<RobotConfiguration>().0.clone();
    for (a, b) in q.iter().zip(sim.q.row(k)) {
        assert!((a - b).abs() < 0.05, "robot drawn at the simulated configuration: {q:?} vs {:?}", sim.q.row(k));
    }
    let hot = h.app.world().resource::<LinkHighlight>().0.expect("the link of largest m_u is highlighted");
    assert_eq!(hot.0, sim.mu_joint[k] + 1);

    // Export: the program of the current trajectory, a real file.
    h.press(KeyCode::PageDown);
    assert_eq!(h.step(), 6);
    // Through the export dialog's function, on the current outcome.
    let robot = h.app.world().resource::<crate::Providers>().robot().unwrap();
    let format = robot.exporters().first().map(|e| e.format().to_owned()).expect("the robot has an exporter");
    let program = h.dir.join("program.acl");
    // The shipped ACL calibration is a placeholder: refused unless allowed.
    let refused = crate::planning_panels::export_current(&outcome, robot.as_ref(), &format, &program, 0.01, &rpar_pipeline::ExportMeta::default());
    assert!(refused.is_err_and(|e| e.contains("placeholder")) && !program.exists());
    let meta = rpar_pipeline::ExportMeta { allow_placeholder_calibration: true, ..Default::default() };
    let report = crate::planning_panels::export_current(&outcome, robot.as_ref(), &format, &program, 0.01, &meta).unwrap();
    assert_eq!(report.path, program);
    assert_eq!(report.samples, (traj.duration / 0.01).ceil() as usize + 1, "{report:?}");
    let text = std::fs::read_to_string(&program).unwrap();
    assert_eq!(text.len(), report.bytes);
    assert!(text.len() > 100);

    // A mode parameter changed from the panel is applied, recorded and replayed.
    h.app.world_mut().resource_mut::<crate::interaction::PendingParameters>().0.push(("cylinder_radius".into(), rpar_sdk::mode::ParamValue::Float(28.0)));
    h.app.update();
    assert!(h.last_error().is_none() || !h.last_error().unwrap().starts_with("parameter"), "{:?}", h.last_error());

    // Save, and reopen: the same path request and step.
    let saved = h.dir.join("saved.ron");
    h.app.world_mut().resource_mut::<EditorSession>().save_request = Some(Some(saved.clone()));
    h.app.update();
    assert!(!h.app.world().resource::<EditorSession>().dirty);
    let registry = crate::builtins::builtin_registry(&crate::assets::assets_root());
    let (session, planner) = Session::open(&saved, &registry).unwrap();
    assert!(session.task.events.len() >= 6 + 2 + 16, "the accepted events were recorded: {}", session.task.events.len());
    assert_eq!(planner.mode.current_step(), 6);
    let radius = planner.mode.parameters().into_iter().find(|p| p.name == "cylinder_radius").map(|p| p.value);
    assert_eq!(radius, Some(rpar_sdk::mode::ParamValue::Float(28.0)), "the parameter change was saved and replayed");
    let reopened = planner.mode.path_request().unwrap().points;
    assert_eq!(reopened.len(), modified.len());
    for (a, b) in reopened.iter().zip(&modified) {
        assert!((a - b).norm() < 1e-9);
    }
}

#[test]
fn a_corrupted_session_reports_and_offers_the_autosave() {
    let mut h = Harness::new(&task_without_points(), "corrupt");
    h.move_to(mm(206.8, -173.6, 380.0));
    h.press(KeyCode::Space);
    // Force an autosave now.
    {
        let mut es = h.app.world_mut().resource_mut::<EditorSession>();
        es.last_autosave = None;
    }
    h.app.update();
    let auto = h.app.world().resource::<EditorSession>().last_autosave.clone().expect("autosaved").0;
    assert!(auto.is_file());
    // The task file gets corrupted; opening it again fails with a located
    // error and offers the autosave; the session in memory is kept.
    let task = h.dir.join("task.ron");
    std::fs::write(&task, "Task(name: \"broken\", robot: ").unwrap();
    let points_before = h.request_points();
    h.app.world_mut().resource_mut::<EditorSession>().open_request = Some(task.clone());
    h.app.update();
    let es = h.app.world().resource::<EditorSession>();
    let failure = es.load_failure.clone().expect("the failure is reported");
    assert_eq!(failure.path, task);
    assert!(failure.message.contains("task.ron:1:"), "{}", failure.message);
    assert_eq!(failure.autosave.as_deref(), Some(auto.as_path()));
    assert_eq!(h.request_points(), points_before, "no user data lost");
    // Taking the autosave restores the edit.
    h.app.world_mut().resource_mut::<EditorSession>().open_request = Some(auto);
    h.app.update();
    assert!(h.app.world().resource::<EditorSession>().load_failure.is_none());
    assert_eq!(h.request_points(), points_before);
}

/// A robot model saved from the robot panel is applied to the live session:
/// the same events replayed on it; a broken model changes nothing.
#[cfg(feature = "robot-serial")]
#[test]
fn a_saved_robot_model_is_applied_to_the_session() {
    let text = std::fs::read_to_string(crate::assets::assets_root().join("tasks/case1-pick-and-place.ron")).unwrap();
    let mut h = Harness::new(&text, "use-robot");
    let before = h.request_points();
    let robot_before = h.app.world().resource::<crate::Providers>().robot().unwrap();
    let model = h.dir.join("my-robot.ron");
    std::fs::copy(crate::assets::assets_root().join("robots/scorbot-er7/robot.ron"), &model).unwrap();
    h.app.world_mut().resource_mut::<EditorSession>().robot_request = crate::planning_panels::robot_request_for(&crate::builtins::builtin_registry(&crate::assets::assets_root()), &model);
    h.app.update();
    let es = h.app.world().resource::<EditorSession>();
    assert_eq!(es.status.as_deref(), Some("now planning with robot/serial-chain"), "{:?}", es.status);
    assert_eq!(es.session.as_ref().unwrap().task.robot, "robot/serial-chain");
    let providers = h.app.world().resource::<crate::Providers>();
    assert!(!std::sync::Arc::ptr_eq(&providers.robot().unwrap(), &robot_before), "a new robot instance");
    assert_eq!(providers.id(rpar_sdk::ProviderKind::Robot).map(|i| i.as_str()), Some("robot/serial-chain"));
    assert_eq!(h.request_points(), before, "the mode state was replayed");

    // A model that does not load: the status says so, the session stays.
    let broken = h.dir.join("broken.ron");
    std::fs::write(&broken, "DhRobot(name: ").unwrap();
    h.app.world_mut().resource_mut::<EditorSession>().robot_request = crate::planning_panels::robot_request_for(&crate::builtins::builtin_registry(&crate::assets::assets_root()), &broken);
    h.app.update();
    let es = h.app.world().resource::<EditorSession>();
    assert!(es.status.as_deref().is_some_and(|s| s.starts_with("robot not applied")), "{:?}", es.status);
    assert_eq!(es.session.as_ref().unwrap().task.robot_options.get("path").map(String::as_str), Some(model.display().to_string().as_str()));
    assert_eq!(h.request_points(), before);
}

/// Providers written outside `plugins/` (the workspace tests' toy plugin)
/// drive the editor session by id exactly like the built-ins: the probe
/// places waypoints, the background re-plan runs on the toy robot,
/// interpolator and optimiser.
#[test]
fn a_session_on_third_party_providers() {
    let dir = std::env::temp_dir().join(format!("rpar-editor-session-{}-toy", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("task.ron");
    std::fs::write(
        &task,
        r#"Task(
    name: "toy",
    robot: "robot/toy-planar",
    mode: "mode/toy-waypoints",
    interpolator: Some("interp/toy-polyline"),
    optimizer: Some("optimizer/toy-constant"),
    mode_section: ToyWaypoints(points_mm: [(450.0, 0.0, 0.0)]),
    plan: (segments: 40, ladder: false),
    simulation: (skip: true),
)"#,
    )
    .unwrap();
    let (app, probe) = crate::headless::headless_session_app_with(&task, &dir.join("autosave"), &[&rpar_workspace_tests::toy::ToyPlugin]).unwrap();
    let mut h = Harness { app, probe, dir };
    assert!(h.app.world().resource::<EditorSession>().load_failure.is_none(), "{:?}", h.app.world().resource::<EditorSession>().load_failure);
    let providers = h.app.world().resource::<crate::Providers>();
    for (kind, id) in [
        (rpar_sdk::ProviderKind::Robot, "robot/toy-planar"),
        (rpar_sdk::ProviderKind::Mode, "mode/toy-waypoints"),
        (rpar_sdk::ProviderKind::Interpolator, "interp/toy-polyline"),
        (rpar_sdk::ProviderKind::Optimizer, "optimizer/toy-constant"),
    ] {
        assert_eq!(providers.id(kind).map(|i| i.as_str()), Some(id));
    }
    for p in [mm(300.0, 250.0, 0.0), mm(0.0, 420.0, 0.0)] {
        h.move_to(p);
        h.press(KeyCode::Space);
        assert!(h.last_error().is_none(), "{:?}", h.last_error());
    }
    assert_eq!(h.request_points().len(), 3);
    assert_eq!(h.item_len("waypoints"), Some(3), "the toy mode's overlay is drawn");
    h.settle_plan();
    let state = h.app.world().resource::<PlanState>();
    let outcome = crate::plan_view::current_outcome(state).unwrap_or_else(|| panic!("{:?}", state.current));
    let traj = outcome.trajectory().expect("planned by the toy optimiser");
    assert!(traj.duration > 0.0 && traj.lower_bound.is_none());
    assert!(traj.qd.iter_rows().flatten().all(|v| v.abs() <= 1.5 + 1e-9), "within the toy arm's 1.5 rad/s");
    let _ = std::fs::remove_dir_all(&h.dir);
}

/// Issue 18: a probe replay with drop-outs, flicker and a one-frame
/// wrong-pose spike drives a session whose robot follows the probe: the
/// robot holds while the pose is stale, never jumps, the probe is shown
/// stale, and an action on a stale pose is refused.
#[test]
fn tracker_drop_outs_flicker_and_a_spike_never_move_the_robot() {
    let mut h = Harness::new(&task_without_points(), "drop-outs");
    // 30 Hz frames, so the probe's stamps are deterministic.
    h.app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(Duration::from_millis(33)));
    h.app.world_mut().resource_mut::<Playback>().active = false;
    let stale = |h: &Harness| h.app.world().resource::<crate::interaction::ProbeState>().pose.as_ref().map(|p| p.stale);
    let config = |h: &Harness| h.app.world().resource::<RobotConfiguration>().0.clone();
    let step = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let base = mm(230.0, -120.0, 400.0);
    // (probe position or drop-out, what the probe must be shown as)
    let mut script: Vec<(Option<Point3<f64>>, bool)> = Vec::new();
    for k in 0..10 {
        script.push((Some(base + nalgebra::Vector3::new(0.0, 0.002 * f64::from(k), 0.0)), false));
    }
    let here = base + nalgebra::Vector3::new(0.0, 0.018, 0.0);
    script.extend((0..5).map(|_| (None, true))); // drop-out
    for k in 0..6 {
        script.push(if k % 2 == 0 { (Some(here), false) } else { (None, true) }); // flicker
    }
    script.push((Some(here + nalgebra::Vector3::new(0.0, 0.35, 0.0)), true)); // a wrong pose, 0.35 m off
    script.push((Some(here), false));
    script.extend((0..3).map(|_| (Some(here), false)));
    h.move_to(base);
    h.move_to(base);
    let mut previous = config(&h);
    assert!(!previous.is_empty(), "the robot follows the probe");
    for (frame, (pose, shown_stale)) in script.iter().enumerate() {
        h.probe.set(*pose);
        h.app.update();
        assert_eq!(stale(&h), Some(*shown_stale), "frame {frame}: probe shown stale = {shown_stale}");
        let now = config(&h);
        let jump = step(&now, &previous);
        assert!(jump < 0.05, "frame {frame}: the robot jumped by {jump} rad");
        if *shown_stale {
            assert_eq!(now, previous, "frame {frame}: the robot holds while the pose is stale");
        }
        previous = now;
    }
    // An action in the frame of a spike is refused, not applied to it.
    let points = h.item_len("control-points");
    h.app.world_mut().resource_mut::<ModeFeedback>().last_error = None;
    h.probe.set(Some(here + nalgebra::Vector3::new(0.0, 0.35, 0.0)));
    h.app.world_mut().resource_mut::<crate::interaction::PendingActions>().0.push(rpar_sdk::ProbeAction::Primary);
    h.app.update();
    assert_eq!(stale(&h), Some(true));
    assert_eq!(h.item_len("control-points"), points, "no control point at a held-back pose");
    assert!(h.last_error().is_some_and(|e| e.contains("not tracked")), "{:?}", h.last_error());
}

/// Issue 20: the task `rpar edit` opens by default plans a trajectory whose
/// simulation completes within the limits: no halt, no error in the summary.
#[test]
fn the_default_run_opens_on_a_plan_that_executes() {
    let default = crate::cli::edit_task(&crate::cli::EditArgs::default(), &crate::assets::assets_root()).expect("a default task");
    assert!(default.ends_with("tasks/demo-pick-and-place.ron"), "{}", default.display());
    let text = std::fs::read_to_string(&default).expect("the default task");
    let mut h = Harness::new(&text, "default-run");
    h.settle_plan();
    let outcome = {
        let s = h.app.world().resource::<PlanState>();
        s.current.as_ref().expect("planned").1.clone().expect("the plan succeeded")
    };
    let sim = outcome.simulation().expect("simulated");
    assert!(sim.halt.is_none() && sim.completed(), "halted: {:?} ({})", sim.halt, outcome.summary);
    assert!(sim.max_mu() <= 1.0, "max m_u {}", sim.max_mu());
    assert!(!outcome.summary.contains("halted"), "{}", outcome.summary);
    let t_end = (sim.steps() - 1) as f64 * sim.period;
    assert!(t_end < 10.0 && t_end >= outcome.trajectory().expect("trajectory").duration - 0.011, "the simulated run covers the plan: {t_end} s");
}
