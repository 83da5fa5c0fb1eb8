//! Bad task files and impossible requests (issue 7): clear errors with the
//! location, and the mode/session left unchanged.
#![allow(missing_docs, clippy::unwrap_used)]

use std::sync::Arc;

use rpar_pipeline::plan::{PlanFailure, Planner, repo_assets_root};
use rpar_sdk::mode::ModeContext;
use rpar_sdk::{Frame, InteractionMode, Pose, ProbeAction, ProbeEvent};

fn case1_text() -> String {
    std::fs::read_to_string(repo_assets_root().join("tasks/case1-pick-and-place.ron")).unwrap()
}

/// 1-based (line, column) of the first occurrence of `needle`.
fn locate(text: &str, needle: &str) -> (usize, usize) {
    let o = text.find(needle).unwrap_or_else(|| panic!("{needle:?} not in the text"));
    let before = &text[..o];
    (before.matches('\n').count() + 1, before.rsplit('\n').next().unwrap().chars().count() + 1)
}

fn load(text: &str) -> Result<Planner, PlanFailure> {
    Planner::from_task_str(text, "task.ron", &rpar_builtins::builtin_registry(&repo_assets_root()))
}

fn err(text: &str) -> PlanFailure {
    match load(text) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn syntax_error_names_file_line_and_column() {
    let text = case1_text().replace("segments: 200,", "segments: 200 ],");
    let (line, col) = locate(&text, "200 ]");
    let col = col + "200 ".len();
    let e = err(&text);
    println!("{e}");
    match &e {
        PlanFailure::TaskSyntax { file, line: l, column, .. } => {
            assert_eq!(file, "task.ron");
            assert_eq!(*l, line);
            assert_eq!(*column, col, "the column of the stray `]`");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().starts_with(&format!("task.ron:{line}:")), "{e}");
}

#[test]
fn wrong_task_field_names_the_field_and_its_location() {
    // A misspelt field is an error, not silently ignored.
    let text = case1_text().replace("plan: (segments", "plan: (segmnets");
    let (line, _) = locate(&text, "segmnets");
    let e = err(&text);
    println!("{e}");
    assert!(matches!(&e, PlanFailure::TaskSyntax { line: l, .. } if *l == line), "{e:?}");
    assert!(e.to_string().contains("segmnets"), "{e}");
    // A value of the wrong type.
    let text = case1_text().replace("segments: 200", "segments: \"many\"");
    let (line, _) = locate(&text, "\"many\"");
    let e = err(&text);
    println!("{e}");
    assert!(matches!(&e, PlanFailure::TaskSyntax { line: l, .. } if *l == line), "{e:?}");
}

#[test]
fn wrong_mode_section_field_is_located_in_the_file() {
    let text = case1_text().replace("goal_mm:", "gaol_mm:");
    let (line, _) = locate(&text, "gaol_mm");
    let e = err(&text);
    println!("{e}");
    match &e {
        PlanFailure::ModeSection { line: l, message, .. } => {
            assert_eq!(*l, line, "{e}");
            assert!(message.contains("gaol_mm"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

fn section_error(text: &str) -> (Option<String>, String) {
    match err(text) {
        PlanFailure::ModeSection { field, message, .. } => (field, message),
        other => panic!("expected a mode-section error, got {other}"),
    }
}

#[test]
fn unreachable_start_is_refused_with_the_field() {
    let text = case1_text().replace("start_mm: (206.8, -173.6, 320.0)", "start_mm: (1500.0, 0.0, 320.0)");
    let (field, message) = section_error(&text);
    println!("{field:?}: {message}");
    assert_eq!(field.as_deref(), Some("start_mm"));
    assert!(message.contains("unreachable"), "{message}");
}

#[test]
fn empty_cfv_is_refused() {
    let t = case1_text();
    let a = t.find("cfv: Sweep(").unwrap();
    let b = a + t[a..].find("]),\n").unwrap() + "]),\n".len();
    let text = format!("{}cfv: Spheres(radius_mm: 45.0, centres_mm: []),\n{}", &t[..a], &t[b..]);
    let (field, message) = section_error(&text);
    println!("{field:?}: {message}");
    assert_eq!(field.as_deref(), Some("cfv"));
    assert!(message.contains("empty"), "{message}");
}

#[test]
fn control_point_outside_the_cfv_is_refused() {
    // Control point 2 moved down over the block: reachable, but the arc of the
    // CFV only holds the cylinder with E above z ≈ 410 mm.
    let t = case1_text();
    let a = t.find("control_points_mm: [").unwrap();
    let cp2 = t[a..].split("), (").nth(2).unwrap().to_owned();
    let text = t.replacen(&cp2, "270.0, 0.0, 340.0", 1);
    let (field, message) = section_error(&text);
    println!("{field:?}: {message}");
    assert_eq!(field.as_deref(), Some("control_points_mm[2]"));
    assert!(message.contains("leaves the CFV"), "{message}");
}

/// What the mode shows of its state: step, path points, overlay tooltips.
type Snapshot = (usize, Option<Vec<nalgebra::Point3<f64>>>, Vec<Option<String>>);

fn snapshot(mode: &dyn InteractionMode) -> Snapshot {
    let ov = mode.overlay();
    (mode.current_step(), mode.path_request().map(|r| r.points), ov.items.iter().map(|i| i.tooltip.clone()).collect())
}

fn tip(x: f64, y: f64, z: f64, action: Option<ProbeAction>) -> ProbeEvent {
    ProbeEvent {
        time: 0.0,
        tip: Some(Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(x, y, z))),
        action,
    }
}

#[test]
fn refused_sections_and_edits_leave_the_mode_unchanged() {
    let mut planner = load(&case1_text()).unwrap();
    let robot = Arc::clone(&planner.robot);
    let ctx = ModeContext { robot: Some(&*robot), interpolator: None };
    let before = snapshot(&*planner.mode);
    assert_eq!(before.1.as_ref().map(Vec::len), Some(8));

    // Bad sections: syntax, wrong field, empty CFV, unreachable start.
    let good = {
        let t = case1_text();
        let a = t.find("PickPlaceSection(").unwrap();
        let b = t.find("\n    ),\n").unwrap() + "\n    )".len();
        t[a..b].to_owned()
    };
    let bad = [
        good.replacen("start_mm: (", "start_mm: ((", 1),
        good.replace("goal_mm:", "gaol_mm:"),
        good.replace("start_mm: (206.8, -173.6, 320.0)", "start_mm: (1500.0, 0.0, 320.0)"),
        good.replace("radius_mm: 45.0", "radius_mm: -1.0"),
    ];
    for b in &bad {
        let e = planner.mode.load_task_section(b, &ctx).expect_err("refused");
        println!("section refused: {e:?}");
        assert_eq!(snapshot(&*planner.mode), before);
    }
    // The good section still loads (so the refusals were about the edits).
    planner.mode.load_task_section(&good, &ctx).unwrap();
    assert_eq!(snapshot(&*planner.mode), before);

    // Impossible edits in the modify step: insert / move to a point outside the
    // CFV, and an unreachable one; the undo history is untouched too.
    let outside = tip(0.27, 0.0, 0.34, Some(ProbeAction::Insert));
    let far = tip(1.5, 0.0, 0.3, Some(ProbeAction::Primary));
    for e in [outside, far] {
        let r = planner.mode.handle(&e, &ctx);
        println!("edit refused: {r:?}");
        assert!(r.is_err());
        assert_eq!(snapshot(&*planner.mode).1, before.1);
    }
    assert!(planner.mode.handle(&tip(0.0, 0.0, 0.0, Some(ProbeAction::Undo)), &ctx).is_err(), "no edit to undo");
    assert_eq!(snapshot(&*planner.mode).1, before.1);
}

#[test]
fn refused_scripted_event_names_the_event() {
    // The inserted point over the block is outside the CFV.
    let text = case1_text().replace(
        "    events: [],",
        "    events: [ScriptedEvent(time_s: 1.5, tip_mm: Some((270.0, 0.0, 340.0)), action: Some(Insert))],",
    );
    let e = err(&text);
    println!("{e}");
    assert!(matches!(&e, PlanFailure::Event { index: 0, .. }), "{e:?}");
    assert!(e.to_string().contains("t = 1.5 s") && e.to_string().contains("CFV"), "{e}");
}
