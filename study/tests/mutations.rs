//! Structure-aware mutation of the study's readers — condition profiles and
//! trial logs (and the report over a folder of logs): truncations, byte
//! flips, extreme numbers (NaN, ±inf, ±1e308, huge integers), deleted and
//! duplicated lines, values of the wrong type. Every input gives a typed
//! error or a value whose numbers are finite; nothing panics. Deterministic
//! seeds, 1500 inputs per reader.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rpar_workspace_tests::mutation::mutate;
use rpar_study::{Event, LoadedProfile, Operation, Outcome, Questionnaire, StudyProfile, StudyTask, Trial, TrialLog, read_log, report};

const INPUTS: usize = 1500;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-study-mutations-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

#[test]
fn mutated_profiles_give_typed_errors_never_panics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/profiles");
    let originals: Vec<String> = ["pick-and-place-condition-1-limited.ron", "path-following-condition-2-full.ron"].iter().map(|f| std::fs::read_to_string(dir.join(f)).expect("profile")).collect();
    let work = scratch("profiles");
    // The task path must resolve from the scratch folder as from assets/profiles.
    std::fs::create_dir_all(work.join("../tasks")).ok();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let (mut ok, mut err) = (0, 0);
    for k in 0..INPUTS {
        let text = mutate(&originals[k % 2], &mut rng);
        let parsed = catch_unwind(AssertUnwindSafe(|| StudyProfile::from_ron(&text, "p.ron"))).unwrap_or_else(|_| panic!("input {k} panicked:\n{text}"));
        match parsed {
            Ok(p) => {
                ok += 1;
                assert!(p.training_s.is_finite() && p.training_s >= 0.0, "input {k}: training {}", p.training_s);
                assert!(p.control_points != Some(0));
            }
            Err(e) => {
                err += 1;
                assert!(e.to_string().starts_with("p.ron"), "input {k}: the error names the file: {e}");
            }
        }
        let file = work.join("p.ron");
        std::fs::write(&file, text.as_bytes()).expect("write");
        let _loaded = catch_unwind(AssertUnwindSafe(|| LoadedProfile::load(&file))).unwrap_or_else(|_| panic!("input {k} panicked in load"));
    }
    assert!(ok > 0 && err > INPUTS / 2, "{ok} accepted, {err} refused: the mutations reach both sides");
}

fn sample_log(dir: &Path) -> PathBuf {
    let path = dir.join("P01_sample.jsonl");
    let mut log = TrialLog::create(&path).expect("log");
    log.append(0.0, Event::TrialStart { participant: "P01".into(), profile: "c1".into(), profile_hash: "h".into(), study_task: StudyTask::PathFollowing, condition: 1, task: "t.ron".into() }).expect("start");
    log.append(0.5, Event::StepEntered { step: "create-control-points".into() }).expect("enter");
    for t in [1.0, 2.0, 3.0] {
        log.append(t, Event::Operation { operation: Operation::CreatePoint, outcome: Outcome::Accepted }).expect("op");
    }
    log.append(3.5, Event::Operation { operation: Operation::MovePoint, outcome: Outcome::Refused { reason: "no".into() } }).expect("op");
    log.append(4.0, Event::StepLeft { step: "create-control-points".into() }).expect("leave");
    log.append(4.0, Event::Plan { passed: false, duration_s: Some(2.5), failures: vec!["s 0.1–0.2: out".into()], collisions: 1 }).expect("plan");
    log.append(5.0, Event::Attempt { number: 2 }).expect("attempt");
    log.append(6.0, Event::Plan { passed: true, duration_s: Some(2.4), failures: vec![], collisions: 0 }).expect("plan");
    log.append(6.0, Event::Completed).expect("done");
    log.append(6.0, Event::TrialEnd { reason: "completed".into() }).expect("end");
    log.append(9.0, Event::Questionnaire(Questionnaire { yes_no: [true, false, true], ratings: [1, 2, 3, 4, 5, 1, 2], comments: "ok".into() })).expect("q");
    path
}

#[test]
fn mutated_logs_read_to_typed_errors_or_finite_measures() {
    let dir = scratch("logs");
    let original = std::fs::read_to_string(sample_log(&dir)).expect("read");
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let (mut ok, mut err) = (0, 0);
    for k in 0..INPUTS {
        let text = mutate(&original, &mut rng);
        let file = dir.join("m.jsonl");
        std::fs::write(&file, text.as_bytes()).expect("write");
        let read = catch_unwind(|| read_log(&file)).unwrap_or_else(|_| panic!("input {k} panicked:\n{text}"));
        let Ok(read) = read else {
            err += 1;
            continue;
        };
        let trial = catch_unwind(AssertUnwindSafe(|| Trial::from_records(&read.records, &file))).unwrap_or_else(|_| panic!("input {k} panicked in the measures:\n{text}"));
        let Ok(t) = trial else {
            err += 1;
            continue;
        };
        ok += 1;
        assert!(t.time_to_completion_s.is_none_or(|v| v.is_finite() && v >= 0.0), "input {k}: time {:?}\n{text}", t.time_to_completion_s);
        assert!(t.step_s.values().all(|v| v.is_finite() && *v >= 0.0), "input {k}: steps {:?}\n{text}", t.step_s);
        if let Some(q) = &t.questionnaire {
            assert!(q.validate().is_ok(), "input {k}: a questionnaire with ratings outside 1–5 was accepted: {q:?}");
        }
        // The report over a folder holding this log never panics either.
        let folder = scratch("report-input");
        std::fs::write(folder.join("a.jsonl"), text.as_bytes()).expect("write");
        let out = folder.join("out");
        catch_unwind(|| report(&folder, &out)).unwrap_or_else(|_| panic!("input {k} panicked in the report:\n{text}")).ok();
    }
    assert!(ok > 0 && err > 0, "{ok} read, {err} refused");
}
