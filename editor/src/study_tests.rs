//! Scripted participants (thesis §6.6): headless editor sessions locked to
//! each shipped condition profile, driven by probe poses and key presses;
//! the trial logs must hold exactly the scripted operations, condition 1
//! refusing (and logging) point modification and orientation adjustment,
//! condition 2 allowing them.

use std::path::PathBuf;
use std::time::Duration;

use bevy::prelude::*;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rpar_study::{Event, LoadedProfile, Operation, Outcome, Questionnaire, Trial, read_log};

use crate::headless::ScriptedProbe;
use crate::interaction::ModeFeedback;
use crate::replan::PlanState;
use crate::study::{StudyCommand, StudyCommands, StudyRun, TrialPhase, start_trial};

struct Participant {
    app: App,
    probe: ScriptedProbe,
    log: PathBuf,
    /// Every message the session showed, in order (for failure output).
    messages: Vec<String>,
}

fn mm(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x * 1e-3, y * 1e-3, z * 1e-3)
}

impl Participant {
    fn start(profile: &str, id: &str) -> Self {
        let root = crate::assets::assets_root();
        let profile = LoadedProfile::load(&root.join("profiles").join(profile)).expect("profile loads");
        let dir = std::env::temp_dir().join(format!("rpar-study-{}-{id}-{}", std::process::id(), profile.profile.name));
        let _ = std::fs::remove_dir_all(&dir);
        let (mut app, probe) = crate::headless::headless_session_app(&profile.task, &dir.join("autosave")).expect("session app");
        let log = dir.join(format!("{id}.jsonl"));
        start_trial(&mut app, profile, id, &log).expect("trial starts");
        app.update();
        Self { app, probe, log, messages: Vec::new() }
    }

    fn at(&mut self, p: Point3<f64>, axis: Option<Vector3<f64>>) {
        let r = axis.map_or(UnitQuaternion::identity(), |a| UnitQuaternion::rotation_between(&Vector3::z(), &a).expect("axis"));
        self.probe.set_pose(Some(Isometry3::from_parts(p.coords.into(), r)));
        self.app.update();
    }

    fn press(&mut self, key: KeyCode) {
        self.app.world_mut().resource_mut::<ModeFeedback>().last_error = None;
        crate::headless::tap_key(&mut self.app, key);
        if let Some(e) = self.last_error() {
            self.messages.push(format!("{key:?}: {e}"));
        }
    }

    fn last_error(&self) -> Option<String> {
        self.app.world().resource::<ModeFeedback>().last_error.clone()
    }

    /// Updates until the plan of the newest request is published, or until
    /// it is clear no job starts (the mode has nothing to plan yet).
    fn settle(&mut self) {
        let mut idle = 0;
        for _ in 0..4000 {
            self.app.update();
            let s = self.app.world().resource::<PlanState>();
            if !s.is_running() && s.current.as_ref().is_some_and(|(g, _)| *g == s.requested) {
                self.app.update(); // the study logs the plan in PostUpdate
                return;
            }
            idle = if s.is_running() { 0 } else { idle + 1 };
            if idle > 20 {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        panic!("the plan did not finish");
    }

    fn finish(&mut self, answers: Questionnaire) -> Vec<Event> {
        eprintln!("what the session said: {:#?}", self.messages);
        let run = self.app.world().resource::<StudyRun>().clone();
        if run.phase() == TrialPhase::Running {
            self.app.world_mut().resource_mut::<StudyCommands>().0.push(StudyCommand::Finish);
            self.app.update();
        }
        assert_eq!(run.phase(), TrialPhase::Questionnaire);
        self.app.world_mut().resource_mut::<StudyCommands>().0.push(StudyCommand::Submit(answers));
        self.app.update();
        assert_eq!(run.phase(), TrialPhase::Finished);
        let read = read_log(&self.log).expect("log reads");
        assert!(!read.torn_tail);
        read.records.into_iter().map(|r| r.event).collect()
    }
}

fn operations(events: &[Event]) -> Vec<(Operation, bool)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Operation { operation, outcome } => Some((*operation, *outcome == Outcome::Accepted)),
            _ => None,
        })
        .collect()
}

fn answers() -> Questionnaire {
    Questionnaire { yes_no: [false, true, false], ratings: [2, 1, 3, 2, 2, 3, 1], comments: "scripted".into() }
}

/// Points of case study I's path (Fig. 6.3), `n` of them at equal arc length.
fn pick_and_place_points(n: usize) -> Vec<Point3<f64>> {
    let poly = [(206.8, -173.6, 380.0), (218.4, -158.7, 418.0), (260.8, -69.9, 425.0), (260.8, 69.9, 425.0), (218.4, 158.7, 418.0), (206.8, 173.6, 380.0)].map(|(x, y, z)| mm(x, y, z));
    let lengths: Vec<f64> = poly.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let total: f64 = lengths.iter().sum();
    (0..n)
        .map(|k| {
            let mut s = total * k as f64 / (n - 1) as f64;
            for (i, l) in lengths.iter().enumerate() {
                if s <= *l || i == lengths.len() - 1 {
                    return poly[i] + (poly[i + 1] - poly[i]) * (s / l).min(1.0);
                }
                s -= l;
            }
            unreachable!()
        })
        .collect()
}

impl Participant {
    /// Presses `key` with the probe at `p`, then waits for the plan of
    /// the new state, so every plan result — and with it the completion
    /// rule — is deterministic.
    fn press_at(&mut self, p: Point3<f64>, axis: Option<Vector3<f64>>, key: KeyCode) {
        self.at(p, axis);
        self.press(key);
        self.settle();
    }

    fn running(&self) -> bool {
        self.app.world().resource::<StudyRun>().phase() == TrialPhase::Running
    }
}

fn refusal_reasons(events: &[Event]) -> Vec<&str> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Operation { outcome: Outcome::Refused { reason }, .. } => Some(reason.as_str()),
            _ => None,
        })
        .collect()
}

fn trial_of(p: &Participant) -> Trial {
    Trial::from_records(&read_log(&p.log).expect("log").records, &p.log).expect("a trial")
}

#[test]
fn pick_and_place_condition_1_refuses_modification_and_completes_with_ten_points() {
    let mut p = Participant::start("pick-and-place-condition-1-limited.ron", "P01");
    let points = pick_and_place_points(10);
    for q in &points[..9] {
        p.press_at(*q, None, KeyCode::Space);
    }
    assert!(p.running(), "nine points cannot complete a ten-point condition");
    p.press(KeyCode::PageDown); // to "modify"
    p.press_at(points[4], None, KeyCode::Delete);
    p.press_at(points[2] + Vector3::new(-0.003, 0.0, 0.0), None, KeyCode::Space);
    p.press(KeyCode::PageUp); // back to "create control points"
    p.press_at(points[9], None, KeyCode::Space);
    let trial = trial_of(&p);
    let events = p.finish(answers());
    let Event::TrialStart { profile_hash, participant, condition, .. } = &events[0] else { panic!("{:?}", events[0]) };
    assert_eq!((participant.as_str(), *condition), ("P01", 1));
    assert_eq!(profile_hash.len(), 64);
    let mut expected = vec![(Operation::CreatePoint, true); 9];
    expected.extend([(Operation::DeletePoint, false), (Operation::MovePoint, false), (Operation::CreatePoint, true)]);
    assert_eq!(operations(&events), expected);
    let reasons = refusal_reasons(&events);
    assert!(reasons[0].starts_with("Deleting control points is not part of this condition"), "{reasons:?}");
    assert!(reasons[1].starts_with("Moving control points is not part of this condition"), "{reasons:?}");
    assert!(events.iter().any(|e| matches!(e, Event::StepEntered { step } if step == "modify")));
    // The tenth point's plan passed: the completion rule ended the trial.
    assert!(trial.completed, "{events:#?}");
    assert!(matches!(events.iter().find(|e| matches!(e, Event::TrialEnd { .. })), Some(Event::TrialEnd { reason }) if reason == "completed"));
    assert_eq!(trial.control_points, 10);
    assert_eq!(trial.refusals, 2);
    assert!(trial.time_to_completion_s.is_some_and(|t| t > 0.0));
    assert_eq!(trial_of(&p).questionnaire, Some(answers()));
}

#[test]
fn pick_and_place_condition_2_allows_modification() {
    let mut p = Participant::start("pick-and-place-condition-2-full.ron", "P02");
    let points = pick_and_place_points(10);
    // A point beside the start: the path from it to the goal cuts through
    // the obstacle, so the plan fails and the trial goes on.
    p.press_at(points[1], None, KeyCode::Space);
    let first_passed = trial_of(&p).first_attempt_success;
    assert!(p.running() && !first_passed, "one point cannot make the arch over the obstacle");
    p.press(KeyCode::PageDown); // to "modify": move the point, then delete it
    p.press_at(points[1] + Vector3::new(-0.003, 0.0, 0.0), None, KeyCode::Space);
    p.press_at(points[1] + Vector3::new(-0.003, 0.0, 0.0), None, KeyCode::Delete);
    p.press(KeyCode::PageUp);
    let mut placed = 0;
    for q in &points {
        if !p.running() {
            break;
        }
        p.press_at(*q, None, KeyCode::Space);
        placed += 1;
    }
    let trial = trial_of(&p);
    let events = p.finish(answers());
    let mut expected = vec![(Operation::CreatePoint, true), (Operation::MovePoint, true), (Operation::DeletePoint, true)];
    expected.extend(vec![(Operation::CreatePoint, true); placed]);
    assert_eq!(operations(&events), expected);
    assert_eq!(trial.refusals, 0);
    assert_eq!(trial.control_points, placed as i64);
    assert!(trial.completed, "the case study's points make a passing plan: {events:#?}");
    // A failed plan followed by a point edit is a new attempt.
    assert!(trial.attempts >= 2, "{events:#?}");
    assert!(events.iter().any(|e| matches!(e, Event::Attempt { number: 2 })));
}

/// Case study II's S-curve on its cylinder (§6.4): the point at x (mm) and
/// a tool axis into the surface, tilted along x as in the case's script.
fn s_curve(x: f64) -> (Point3<f64>, Vector3<f64>) {
    let y = 40.0 * (2.0 * std::f64::consts::PI * (x - 205.0) / 100.0).sin();
    let z = 50.0 + (250.0f64 * 250.0 - y * y).sqrt();
    let normal = Vector3::new(0.0, y, z - 50.0).normalize();
    let tilt = (-15.0 + 0.2 * (x - 205.0)).to_radians();
    (mm(x, y, z), (Vector3::x() * tilt.sin() - normal * tilt.cos()).normalize())
}

/// Eight picks and one more, a deletion while creating, the frame, every
/// orientation with an undo before the last: what condition 1 refuses and
/// condition 2 allows. The mode itself places the curve's start and end.
fn path_following_trial(profile: &str, id: &str) -> (Vec<Event>, Trial) {
    let mut p = Participant::start(profile, id);
    let before = p.app.world().resource::<crate::Providers>().mode.as_ref().expect("mode").lock().expect("lock").edit_state();
    assert_eq!(before.control_points.len(), 2, "the study task opens at creation with the curve's ends");
    for k in 1..=8 {
        let (q, _) = s_curve(205.0 + 100.0 * f64::from(k) / 9.0);
        p.press_at(q, None, KeyCode::Space);
    }
    let (extra, _) = s_curve(210.0);
    p.press_at(extra, None, KeyCode::Space);
    let (fourth, _) = s_curve(205.0 + 100.0 * 4.0 / 9.0);
    p.press_at(fourth, None, KeyCode::Delete);
    p.press(KeyCode::PageDown); // to "define frame"
    p.press_at(mm(205.0, 0.0, 380.0), None, KeyCode::Space);
    let cps = p.app.world().resource::<crate::Providers>().mode.as_ref().expect("mode").lock().expect("lock").edit_state().control_points;
    let orient = |p: &mut Participant, c: &Point3<f64>| {
        let (_, axis) = s_curve(c.x * 1e3);
        p.press_at(*c, Some(axis), KeyCode::Space);
    };
    for c in &cps[..cps.len() - 1] {
        orient(&mut p, c);
    }
    // Take back the last orientation (condition 2 then sets it again).
    {
        let mut keys = p.app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        keys.press(KeyCode::ControlLeft);
    }
    p.press(KeyCode::KeyZ);
    p.app.world_mut().resource_mut::<ButtonInput<KeyCode>>().release(KeyCode::ControlLeft);
    p.settle();
    let redefine = p.app.world().resource::<crate::Providers>().mode.as_ref().expect("mode").lock().expect("lock").edit_state().orientations.iter().filter(|o| o.is_none()).count() > 1;
    if redefine {
        orient(&mut p, &cps[cps.len() - 2]);
    }
    orient(&mut p, &cps[cps.len() - 1]);
    let trial = trial_of(&p);
    (p.finish(answers()), trial)
}

#[test]
fn path_following_condition_1_refuses_orientation_adjustment() {
    let (events, trial) = path_following_trial("path-following-condition-1-limited.ron", "P03");
    let mut expected = vec![(Operation::CreatePoint, true); 8];
    expected.extend([(Operation::CreatePoint, false), (Operation::DeletePoint, false)]);
    expected.extend(vec![(Operation::DefineOrientation, true); 9]);
    expected.push((Operation::ModifyOrientation, false));
    expected.push((Operation::DefineOrientation, true));
    assert_eq!(operations(&events), expected, "{events:#?}");
    let reasons = refusal_reasons(&events);
    assert!(reasons[0].contains("exactly 10 control points"), "{reasons:?}");
    assert!(reasons[2].starts_with("Modifying end-effector orientations is not part of this condition"), "{reasons:?}");
    assert!(events.iter().any(|e| matches!(e, Event::StepEntered { step } if step == "define-frame")));
    assert_eq!(trial.refusals, 3);
    assert_eq!(trial.control_points, 8, "created by the participant");
    assert!(trial.completed, "ten points, every orientation set: the plan passes — {events:#?}");
}

#[test]
fn path_following_condition_2_allows_orientation_adjustment() {
    let (events, trial) = path_following_trial("path-following-condition-2-full.ron", "P04");
    let mut expected = vec![(Operation::CreatePoint, true); 9];
    expected.push((Operation::DeletePoint, true));
    expected.extend(vec![(Operation::DefineOrientation, true); 9]);
    expected.extend([(Operation::ModifyOrientation, true), (Operation::DefineOrientation, true), (Operation::DefineOrientation, true)]);
    assert_eq!(operations(&events), expected, "{events:#?}");
    assert_eq!(trial.refusals, 0);
    assert!(trial.completed, "every orientation set: the plan passes — {events:#?}");
}

#[test]
fn locked_requests_are_refused_and_logged() {
    let mut p = Participant::start("pick-and-place-condition-1-limited.ron", "P05");
    {
        let mut es = p.app.world_mut().resource_mut::<crate::session::EditorSession>();
        es.robot_request = Some(("robot/ur5".into(), Default::default()));
        es.save_request = Some(None);
    }
    p.app.world_mut().resource_mut::<crate::planning_panels::PanelActions>().0.push(crate::planning_panels::PanelAction::SetKappa { tau: 2.0, v: 2.0 });
    p.app.update();
    let ids = p.app.world().resource::<crate::Providers>().ids.clone();
    assert_eq!(ids.get(&rpar_sdk::ProviderKind::Robot).map(|i| i.as_str()), Some("robot/scorbot-er7"), "the robot did not change");
    assert!(p.app.world().resource::<crate::planning_panels::PanelActions>().0.is_empty());
    // The export panel's button asks the trial first.
    let run = p.app.world().resource::<StudyRun>().clone();
    assert!(run.request(Operation::Export).unwrap_err().starts_with("Exporting programs is not part of this condition"));
    // Back to the demonstration step: a new stroke would change the prepared CFV.
    p.press(KeyCode::PageUp);
    p.press_at(mm(250.0, 0.0, 400.0), None, KeyCode::Space);
    let events = p.finish(answers());
    let ops = operations(&events);
    assert_eq!(ops, vec![(Operation::ChangeParameter, false), (Operation::Save, false), (Operation::ChangeProvider, false), (Operation::Export, false), (Operation::ChangeTaskSetup, false)]);
    assert!(events.iter().any(|e| matches!(e, Event::StepEntered { step } if step == "demonstrate-cfv")));
}
