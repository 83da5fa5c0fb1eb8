//! The panels driven as a user drives them: `egui_kittest` finds widgets by
//! their accessible label (AccessKit) and clicks, types and presses keys; the
//! panels draw from a real headless session (the demo task, or a new blank
//! one), the editor's own systems apply what they queued, and the tests
//! assert on the session's state and files, not on pixels.

use std::path::{Path, PathBuf};
use std::time::Duration;

use bevy::prelude::*;
use bevy_egui::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::{Queryable, by};
use nalgebra::Point3;

use crate::headless::ScriptedProbe;
use crate::interaction::{ModeFeedback, PendingActions, PendingParameters, WorkflowStep};
use crate::panels::{WorkflowView, workflow_contents};
use crate::plan_view::Playback;
use crate::planning_panels::export::{ExportPanel, export_contents};
use crate::planning_panels::session::{NewTaskChoices, SessionPanel, session_contents};
use crate::planning_panels::simulation::simulation_contents;
use crate::planning_panels::trajectory::{TrajectoryPanel, trajectory_contents};
use crate::planning_panels::{PanelAction, PanelActions, PlanningPanelsPlugin};
use crate::replan::{PlanJob, PlanJobBuilder, PlanOutcome, PlanState};
use crate::session::EditorSession;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-panel-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The headless session of `task` with the planning panels' resources and
/// their action system (their egui systems never run headless: the
/// harness draws the same contents instead).
fn session(task: &Path, dir: &Path) -> (App, ScriptedProbe) {
    let (mut app, probe) = crate::headless::headless_session_app(task, &dir.join("autosave")).expect("headless session");
    app.add_plugins(PlanningPanelsPlugin);
    app.update();
    (app, probe)
}

fn demo() -> PathBuf {
    crate::assets::assets_root().join("tasks/demo-pick-and-place.ron")
}

/// Updates until the plan of the newest request is published.
fn settle(app: &mut App) {
    for _ in 0..4000 {
        app.update();
        let s = app.world().resource::<PlanState>();
        if !s.is_running() && s.current.as_ref().is_some_and(|(g, _)| *g == s.requested) {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("the plan did not finish");
}

fn current(app: &App) -> Option<&PlanOutcome> {
    app.world().resource::<PlanState>().current.as_ref().and_then(|(_, r)| r.as_ref().ok())
}

/// A harness drawing `draw` from the app's world, tall enough for a panel.
fn harness<'a>(app: App, mut draw: impl FnMut(&mut egui::Ui, &mut World) + 'a) -> Harness<'a, App> {
    Harness::builder().with_size([520.0, 1400.0]).build_ui_state(move |ui, app: &mut App| draw(ui, app.world_mut()), app)
}

/// Applies what the panel queued, then redraws: three editor frames (the
/// action, the mode's answer, the workflow state's transition).
fn apply(h: &mut Harness<'_, App>) {
    for _ in 0..3 {
        h.state_mut().update();
    }
    h.run();
}

/// Whether some text on screen contains `text` (labels carry their text as
/// their accessible value, buttons as their label).
fn shows(h: &Harness<'_, App>, text: &str) -> bool {
    h.query_all(by().predicate(move |n| n.value().is_some_and(|v| v.contains(text)) || n.label().is_some_and(|l| l.contains(text)))).next().is_some()
}

fn draw_trajectory(ui: &mut egui::Ui, world: &mut World) {
    world.resource_scope(|world, mut panel: Mut<TrajectoryPanel>| {
        world.resource_scope(|world, mut actions: Mut<PanelActions>| {
            trajectory_contents(ui, &mut panel, world.resource::<EditorSession>(), world.resource::<PlanState>(), &mut actions);
        });
    });
}

fn draw_simulation(ui: &mut egui::Ui, world: &mut World) {
    world.resource_scope(|world, mut actions: Mut<PanelActions>| {
        simulation_contents(ui, world.resource::<EditorSession>(), world.resource::<PlanState>(), world.resource::<Playback>(), &mut actions);
    });
}

#[test]
fn the_trajectory_panel_changes_kappa_and_the_ladder_and_shows_the_new_plan() {
    let dir = temp_dir("trajectory");
    let (mut app, _) = session(&demo(), &dir);
    settle(&mut app);
    let before = current(&app).and_then(|o| o.duration).expect("the demo plans");
    let mut h = harness(app, draw_trajectory);
    assert!(shows(&h, "Unified outputs") && shows(&h, &format!("T = {before:.4} s")), "the demo's plan is shown");

    // κ_τ: open the first combo box and pick 0.631.
    h.get_all_by_role(egui::accesskit::Role::ComboBox).next().expect("κ_τ combo").click();
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::Button, "0.631").click();
    h.run();
    assert_eq!(h.state().world().resource::<PanelActions>().0, vec![PanelAction::SetKappa { tau: 0.631, v: 2.51 }]);
    apply(&mut h);
    let es = h.state().world().resource::<EditorSession>();
    assert_eq!(es.session.as_ref().map(|s| s.task.plan.kappa_tau), Some(0.631));
    assert!(es.dirty, "a changed κ is an unsaved change");
    assert!(shows(&h, "out of date") || shows(&h, "planning"), "the old plan is marked while the new one computes");
    settle(h.state_mut());
    h.run();
    let after = current(h.state()).and_then(|o| o.duration).expect("re-planned");
    assert!(after < before, "a smaller κ_τ is faster: {after} vs {before}");
    assert!(shows(&h, &format!("T = {after:.4} s")), "the panel shows the new plan");

    // The ladder checkbox.
    h.get_by_label("solve the ladder").click();
    h.run();
    apply(&mut h);
    assert!(!h.state().world().resource::<EditorSession>().ladder);
}

/// A job of 40 ladder rungs of 25 ms each that honours a cancel, so the
/// test (not the machine's speed) decides when the cancel lands.
fn slow_ladder_job(world: &World) -> Option<PlanJob> {
    let generation = world.resource::<ModeFeedback>().path_generation;
    Some(Box::new(move |progress: &rpar_pipeline::Progress| {
        progress.stage("κ_τ ladder", 40);
        let mut rungs = 0;
        while rungs < 40 && !progress.is_cancelled() {
            std::thread::sleep(Duration::from_millis(25));
            rungs += 1;
            progress.advance();
        }
        let cancelled = (rungs < 40).then(|| format!("κ_τ ladder: {rungs} of 40 rungs solved"));
        Ok(PlanOutcome { summary: format!("generation {generation}: {rungs} rungs"), cancelled, ..PlanOutcome::default() })
    }))
}

#[test]
fn a_long_ladder_shows_its_progress_and_cancel_keeps_what_it_solved() {
    let dir = temp_dir("cancel");
    let (mut app, _) = session(&demo(), &dir);
    settle(&mut app);
    app.insert_resource(PlanJobBuilder(std::sync::Arc::new(slow_ladder_job)));
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::Replan);
    app.update();
    app.update();
    assert!(app.world().resource::<PlanState>().is_running());
    let mut h = harness(app, draw_trajectory);
    // Wait for a few rungs, redrawing as the editor does.
    for _ in 0..400 {
        apply(&mut h);
        if h.state().world().resource::<PlanState>().progress().is_some_and(|p| p.done >= 3) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    h.run();
    assert!(shows(&h, "κ_τ ladder") && shows(&h, "/40"), "the bar says what runs and how far");
    h.get_by_label("Cancel").click();
    h.run();
    apply(&mut h);
    assert!(h.state().world().resource::<PlanState>().cancelling() || !h.state().world().resource::<PlanState>().is_running());
    for _ in 0..400 {
        apply(&mut h);
        if !h.state().world().resource::<PlanState>().is_running() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let outcome = current(h.state()).expect("what finished is published");
    let cut = outcome.cancelled.clone().expect("marked as cut short");
    assert!(cut.starts_with("κ_τ ladder: ") && !cut.starts_with("κ_τ ladder: 40"), "{cut}");
    h.run();
    assert!(shows(&h, "cancelled — κ_τ ladder"), "the panel says what the cancel cut short");
    // Not restarted by itself; Re-plan runs it again.
    for _ in 0..10 {
        apply(&mut h);
    }
    assert!(!h.state().world().resource::<PlanState>().is_running());
    h.get_by_label("Re-plan").click();
    h.run();
    apply(&mut h);
    h.state_mut().update();
    assert!(h.state().world().resource::<PlanState>().is_running(), "Re-plan starts a job");
}

#[test]
fn the_simulation_panel_plays_steps_and_edits_gains() {
    let dir = temp_dir("simulation");
    let (mut app, _) = session(&demo(), &dir);
    settle(&mut app);
    let mut h = harness(app, draw_simulation);
    assert!(shows(&h, "completed"), "the demo's simulation completed");
    h.get_by_label("▶ play").click();
    h.run();
    apply(&mut h);
    let p = h.state().world().resource::<Playback>();
    assert!(p.active && p.playing);
    h.get_by_label("⏸ pause").click();
    h.run();
    apply(&mut h);
    assert!(!h.state().world().resource::<Playback>().playing);
    let t0 = h.state().world().resource::<Playback>().time;
    h.get_by_label("⏭ step").click();
    h.run();
    apply(&mut h);
    let t1 = h.state().world().resource::<Playback>().time;
    assert!(t1 > t0, "one control period forward: {t0} → {t1}");

    // Kp of joint 1: focusing its field opens it for typing (the old value
    // selected), the new value replaces it, Enter commits.
    let kp_before = h.state().world().resource::<EditorSession>().session.as_ref().and_then(|s| s.task.simulation.kp.clone()).expect("the demo's gains");
    let kp0 = format!("{}", kp_before[0]);
    let field = h.query_all(by().role(egui::accesskit::Role::SpinButton).value(&kp0)).next().expect("the field of Kp of joint 1");
    field.click();
    h.run();
    h.get(by().role(egui::accesskit::Role::SpinButton).predicate(|n| n.is_focused())).type_text("150");
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    let queued = h.state().world().resource::<PanelActions>().0.clone();
    let Some(PanelAction::SetGains { kp, kd }) = queued.last() else { panic!("no gains queued: {queued:?}") };
    assert_eq!(kp[0], 150.0);
    assert_eq!(&kp[1..], &kp_before[1..]);
    let kd = kd.clone();
    apply(&mut h);
    let sim = &h.state().world().resource::<EditorSession>().session.as_ref().expect("session").task.simulation;
    assert_eq!(sim.kp.as_ref().map(|k| k[0]), Some(150.0));
    assert_eq!(sim.kd.as_ref(), Some(&kd));
}

#[test]
fn the_export_panel_writes_the_program_named_in_its_file_field() {
    let dir = temp_dir("export");
    let (mut app, _) = session(&demo(), &dir);
    settle(&mut app);
    let out = dir.join("demo.json");
    app.world_mut().resource_mut::<ExportPanel>().path = out.display().to_string();
    let mut h = harness(app, |ui, world| {
        let robot = world.resource::<crate::providers::Providers>().robot();
        world.resource_scope(|world, mut panel: Mut<ExportPanel>| {
            export_contents(ui, &mut panel, world.resource::<EditorSession>(), world.resource::<PlanState>(), robot, None);
        });
    });
    // Pick the JSON samples format, then export.
    h.get_all_by_role(egui::accesskit::Role::ComboBox).next().expect("format").click();
    h.run();
    h.get_by_label_contains("(.json)").click();
    h.run();
    h.get_by_label("Export").click();
    h.run();
    assert!(out.is_file(), "{} written", out.display());
    let text = std::fs::read_to_string(&out).expect("read");
    assert!(text.contains("\"format\": \"rpar.time-sampled\"") && text.contains("kappa_tau: 2.51"), "the demo's trajectory as JSON samples: {}", &text[..text.len().min(200)]);
    assert!(shows(&h, "demo.json"), "the panel names the file written");
}

fn draw_session(ui: &mut egui::Ui, world: &mut World, choices: &NewTaskChoices) {
    world.resource_scope(|world, mut panel: Mut<SessionPanel>| {
        world.resource_scope(|world, mut actions: Mut<PanelActions>| {
            session_contents(ui, &mut panel, world.resource::<EditorSession>(), 0.0, choices, &mut actions);
        });
    });
}

fn draw_workflow(ui: &mut egui::Ui, world: &mut World) {
    let providers = world.resource::<crate::providers::Providers>();
    let (steps, parameters) = {
        let m = providers.mode.as_ref().expect("mode").lock().expect("mode lock");
        (m.steps(), m.parameters())
    };
    let view = WorkflowView {
        steps,
        current: world.resource::<State<WorkflowStep>>().get().0,
        parameters,
        last_error: world.resource::<ModeFeedback>().last_error.clone(),
        probe: crate::panels::probe_line(world.resource::<crate::interaction::ProbeState>()),
        guidance: None,
    };
    world.resource_scope(|world, mut pending: Mut<PendingParameters>| {
        world.resource_scope(|_, mut actions: Mut<PendingActions>| workflow_contents(ui, &view, &mut actions.0, &mut pending));
    });
}

/// Case study I's demonstration strokes (mm), read from the shipped task.
fn case1_strokes() -> Vec<Vec<(f64, f64, f64)>> {
    let text = std::fs::read_to_string(crate::assets::assets_root().join("tasks/case1-pick-and-place.ron")).expect("case I");
    let start = text.find("strokes_mm: ").expect("a sweep") + "strokes_mm: ".len();
    let mut depth = 0;
    let end = start
        + text[start..]
            .char_indices()
            .find(|&(_, c)| {
                depth += match c {
                    '[' => 1,
                    ']' => -1,
                    _ => 0,
                };
                depth == 0
            })
            .expect("closed")
            .0
        + 1;
    ron::from_str(&text[start..end]).expect("strokes")
}

fn mm(p: (f64, f64, f64)) -> Point3<f64> {
    Point3::new(p.0 * 1e-3, p.1 * 1e-3, p.2 * 1e-3)
}

/// From a blank page by the panels alone: New task, then every workflow
/// step by its button (the probe moved as the virtual probe's keys would),
/// planned, and "Save as task" writes a file `rpar plan` runs.
#[test]
fn a_new_task_is_built_with_the_workflow_buttons_planned_and_saved_as_a_task() {
    let dir = temp_dir("new-task");
    let (app, probe) = session(&demo(), &dir);
    let choices = {
        let world = app.world();
        NewTaskChoices::gather(&world.resource::<crate::providers::ProviderRegistry>().0, world.resource::<crate::providers::Providers>(), &crate::assets::assets_root().join("tasks"))
    };
    assert!(choices.modes.iter().any(|m| m == "mode/pick-and-place") && choices.robots.iter().any(|r| r == "robot/scorbot-er7"));
    let mut h = harness(app, move |ui, world| {
        draw_session(ui, world, &choices);
        ui.separator();
        draw_workflow(ui, world);
    });

    // New task: blank page, the active mode and robot preselected.
    h.get_by_label("New task").click();
    h.run();
    h.get_by_label("Create").click();
    h.run();
    apply(&mut h);
    {
        let es = h.state().world().resource::<EditorSession>();
        let s = es.session.as_ref().expect("a new session");
        assert!(s.path.is_none() && s.task.events.is_empty() && !s.task.has_section(), "blank and never saved");
        assert_eq!((s.task.mode.as_str(), s.task.robot.as_str()), ("mode/pick-and-place", "robot/scorbot-er7"));
    }
    h.run();
    assert!(shows(&h, "▶ 1. Start and goal") && shows(&h, "Primary [Space]"), "the first step and its key: {:#?}", h.root());

    let click = |h: &mut Harness<'_, App>, label: &str, at: Option<(f64, f64, f64)>| {
        if let Some(p) = at {
            probe.set(Some(mm(p)));
            h.state_mut().update();
        }
        h.run();
        h.get_by_label(label).click();
        h.run();
        apply(h);
        let error = h.state().world().resource::<ModeFeedback>().last_error.clone();
        assert!(error.is_none(), "{label} at {at:?}: {error:?}");
    };
    let step = |h: &Harness<'_, App>| h.state().world().resource::<State<WorkflowStep>>().get().0;
    click(&mut h, "Primary [Space]", Some((206.8, -173.6, 320.0)));
    click(&mut h, "Primary [Space]", Some((206.8, 173.6, 320.0)));
    click(&mut h, "Next step ▶ [PageDown]", None);
    assert_eq!(step(&h), 1, "demonstrate the free space");
    // The parameters: CFV sphere radius 45 mm and the gripped cylinder's 30 mm, as in case I.
    h.state_mut().world_mut().resource_mut::<PendingParameters>().0.extend([
        ("cfv_radius".to_owned(), rpar_sdk::mode::ParamValue::Float(45.0)),
        ("cylinder_radius".to_owned(), rpar_sdk::mode::ParamValue::Float(30.0)),
    ]);
    apply(&mut h);
    for stroke in case1_strokes() {
        click(&mut h, "Primary [Space]", Some(stroke[0]));
        for w in stroke.windows(2) {
            let (a, b) = (mm(w[0]), mm(w[1]));
            let n = ((b - a).norm() / 5e-3).ceil().max(1.0) as usize;
            for k in 1..=n {
                probe.set(Some(a + (b - a) * (k as f64 / n as f64)));
                h.state_mut().update();
            }
        }
        click(&mut h, "Release [R]", None);
    }
    click(&mut h, "Next step ▶ [PageDown]", None);
    assert_eq!(step(&h), 2, "create control points");
    for p in [(218.4, -158.7, 418.0), (260.8, 0.0, 425.0), (218.4, 158.7, 418.0)] {
        click(&mut h, "Primary [Space]", Some(p));
    }
    settle(h.state_mut());
    let outcome = current(h.state()).expect("planned");
    let t = outcome.duration.expect("a trajectory");
    assert!(outcome.replan.as_ref().is_some_and(|r| r.samples.issues.is_empty()), "{}", outcome.summary);
    assert!(outcome.simulation().is_some_and(|s| s.completed()) || outcome.tuning.is_some(), "{}", outcome.summary);

    // Save as task, and `rpar plan` runs the file.
    let file = dir.join("from-the-panels.ron");
    h.get_by_role(egui::accesskit::Role::TextInput).focus();
    h.run();
    h.get_by_role(egui::accesskit::Role::TextInput).type_text(&file.display().to_string());
    h.run();
    h.get_by_label("Save as task").click();
    h.run();
    apply(&mut h);
    assert!(file.is_file(), "{}", h.state().world().resource::<EditorSession>().status.clone().unwrap_or_default());
    assert!(!h.state().world().resource::<EditorSession>().dirty);
    let registry = crate::builtins::builtin_registry(&crate::assets::assets_root());
    let report = rpar_pipeline::plan::run_plan(&file, &dir.join("plan"), &registry).expect("rpar plan runs the saved task");
    assert!(report.checks.passed);
    assert!((report.duration_s.expect("duration") - t).abs() <= 1e-9 * t, "the same plan as in the editor");
}

/// "New task" from a template: the template's section and settings, none of
/// its events or its cell, never saved; it plans at once (the template
/// names its control points).
#[test]
fn a_new_task_from_a_template_keeps_its_section_and_drops_its_events() {
    let dir = temp_dir("template");
    let (mut app, _) = session(&demo(), &dir);
    let template = crate::assets::assets_root().join("tasks/case2-s-curve.ron");
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::NewTask(crate::session::NewTask { mode: String::new(), robot: String::new(), template: Some(template.clone()) }));
    app.update();
    let es = app.world().resource::<EditorSession>();
    let s = es.session.as_ref().expect("a session");
    let original: rpar_pipeline::plan::task::TaskFile = ron::from_str(&std::fs::read_to_string(&template).expect("template")).expect("parse");
    assert!(s.path.is_none() && s.task.events.is_empty() && s.task.cell.is_none());
    assert_eq!(s.task.mode, original.mode);
    assert_eq!(s.task.mode_section.get_ron(), original.mode_section.get_ron());
    assert_eq!(s.task.plan, original.plan);
    assert_eq!(s.task.name, "new task from case2-s-curve");
    // Unsaved work is autosaved before a new task replaces it.
    app.world_mut().resource_mut::<EditorSession>().dirty = true;
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::NewTask(crate::session::NewTask { mode: String::new(), robot: String::new(), template: Some(template.clone()) }));
    app.update();
    let status = app.world().resource::<EditorSession>().status.clone().unwrap_or_default();
    let kept = status.split("unsaved changes are in ").nth(1).map(PathBuf::from).expect("the autosave is named");
    let autosaved: rpar_pipeline::plan::task::TaskFile = ron::from_str(&std::fs::read_to_string(&kept).expect("autosave written")).expect("a task");
    assert_eq!(autosaved.name, "new task from case2-s-curve", "the replaced session, as it was");
    // So is it before another file is opened in its place.
    app.world_mut().resource_mut::<EditorSession>().dirty = true;
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::Open(template.clone()));
    app.update();
    let status = app.world().resource::<EditorSession>().status.clone().unwrap_or_default();
    assert!(status.starts_with("opened ") && status.contains("unsaved changes are in "), "{status}");
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::NewTask(crate::session::NewTask { mode: String::new(), robot: String::new(), template: Some(template.clone()) }));
    app.update();
    // A broken template changes nothing and says why.
    let broken = dir.join("broken.ron");
    std::fs::write(&broken, "Task(robot: ").expect("write");
    app.world_mut().resource_mut::<PanelActions>().0.push(PanelAction::NewTask(crate::session::NewTask { mode: String::new(), robot: String::new(), template: Some(broken) }));
    app.update();
    let es = app.world().resource::<EditorSession>();
    assert_eq!(es.session.as_ref().map(|s| s.task.name.as_str()), Some("new task from case2-s-curve"));
    assert!(es.status.as_deref().is_some_and(|m| m.starts_with("no new task: ") && m.contains("broken.ron:1:")), "{:?}", es.status);
}
