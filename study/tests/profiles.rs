//! The shipped profiles load; a mutated one gives an error that says where.

use std::path::{Path, PathBuf};

use rpar_study::{LoadedProfile, Operation, Panel, ProfileError, StudyProfile, StudyTask};

fn profiles_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/profiles")
}

#[test]
fn the_shipped_profiles_load_and_differ_as_the_thesis_conditions_do() {
    for task in ["pick-and-place", "path-following"] {
        let c1 = LoadedProfile::load(&profiles_dir().join(format!("{task}-condition-1-limited.ron"))).expect("condition 1");
        let c2 = LoadedProfile::load(&profiles_dir().join(format!("{task}-condition-2-full.ron"))).expect("condition 2");
        assert_eq!(c1.profile.study_task, c2.profile.study_task);
        assert_eq!((c1.profile.condition, c2.profile.condition), (1, 2));
        assert!(c1.task.is_file() && c1.task == c2.task, "both conditions run the same prepared task");
        assert_eq!(c1.hash.len(), 64);
        assert_ne!(c1.hash, c2.hash);
        // Condition 1: ten points, no modification, no orientation adjustment.
        let p1 = &c1.profile;
        assert_eq!(p1.control_points, Some(10));
        for op in [Operation::MovePoint, Operation::InsertPoint, Operation::DeletePoint, Operation::ModifyOrientation, Operation::ChangeProvider, Operation::ChangeParameter] {
            let refusal = p1.check(op).expect_err("refused in condition 1");
            assert!(refusal.reason.contains("not part of this condition"), "{}", refusal.reason);
        }
        assert!(p1.check_point_count(9).is_ok());
        assert!(p1.check_point_count(10).expect_err("the eleventh point").reason.contains("exactly 10"));
        // Condition 2 allows them, still locks providers and parameters.
        let p2 = &c2.profile;
        for op in [Operation::MovePoint, Operation::InsertPoint, Operation::DeletePoint, Operation::ModifyOrientation] {
            assert!(p2.check(op).is_ok(), "{op:?}");
        }
        assert!(p2.check(Operation::ChangeProvider).is_err() && p2.check(Operation::ChangeParameter).is_err());
        assert!(p2.check_point_count(25).is_ok());
        assert!(p2.shows(Panel::Trajectory) && !p1.shows(Panel::Trajectory) && !p1.shows(Panel::Plugins));
        let expected = if task == "pick-and-place" { StudyTask::PickAndPlace } else { StudyTask::PathFollowing };
        assert_eq!(p1.study_task, expected);
    }
}

#[test]
fn mutated_profiles_give_located_errors() {
    let text = std::fs::read_to_string(profiles_dir().join("pick-and-place-condition-1-limited.ron")).expect("read");
    let cases: [(&str, &str, &[&str]); 6] = [
        ("control_points: Some(10)", "control_points: Some(ten)", &["p.ron:19:", "integer"]),
        ("\"mode\": \"mode/pick-and-place\"", "\"mode\": \"mode/path-following\"", &["providers.mode", "pick-and-place"]),
        ("\"robot\": \"robot/scorbot-er7\"", "\"robot\": \"optimizer/scorbot-er7\"", &["providers.robot", "not a robot provider"]),
        ("training_s: 300.0", "training_s: -1.0", &["training_s"]),
        ("allowed: [", "colour: 3, allowed: [", &["p.ron:", "colour"]),
        ("control_points: Some(10)", "control_points: Some(0)", &["control_points", "at least 1"]),
    ];
    for (from, to, needles) in cases {
        assert!(text.contains(from), "{from}");
        let e = StudyProfile::from_ron(&text.replacen(from, to, 1), "p.ron").expect_err("refused").to_string();
        for n in needles {
            assert!(e.contains(n), "{e:?} should mention {n:?}");
        }
    }
    let dir = std::env::temp_dir().join(format!("rpar-profile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("p.ron");
    std::fs::write(&path, &text).expect("write");
    match LoadedProfile::load(&path) {
        Err(ProfileError::Invalid { field, .. }) => assert_eq!(field, "task", "the task file is resolved against the profile's folder"),
        other => panic!("expected a missing task file, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(dir);
}
