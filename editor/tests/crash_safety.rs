//! Crash-safe sessions (issue 18): a child `rpar edit` driven headless
//! places control points one per step; it is killed with SIGKILL after N
//! acknowledged events. Reopening the session replays exactly those N from
//! its journal; reopening again still has them; saving folds them into the
//! file and empties the journal.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use rpar_pipeline::journal::journal_path;
use rpar_pipeline::session::Session;

const POINTS_MM: [[f64; 3]; 6] = [[206.8, -173.6, 380.0], [218.4, -158.7, 418.0], [260.8, -69.9, 425.0], [260.8, 69.9, 425.0], [218.4, 158.7, 418.0], [206.8, 173.6, 380.0]];
const KILL_AFTER: usize = 4;

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-crash-safety-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

/// Case study I without its control points: the session opens at
/// "create control points".
fn bare_task() -> String {
    let text = std::fs::read_to_string(rpar_pipeline::plan::repo_assets_root().join("tasks/case1-pick-and-place.ron")).expect("task");
    let start = text.find("control_points_mm: [").expect("points");
    let end = start + text[start..].find(']').expect("end") + 1;
    format!("{}control_points_mm: []{}", &text[..start], &text[end..])
}

#[test]
fn a_session_killed_after_n_events_reopens_with_exactly_those_n() {
    let dir = scratch();
    let task = dir.join("session.ron");
    std::fs::write(&task, bare_task()).expect("write task");
    let script = dir.join("script.jsonl");
    let lines: Vec<String> = POINTS_MM.iter().map(|p| format!("{{\"tip_mm\": [{}, {}, {}], \"action\": \"Primary\"}}", p[0], p[1], p[2])).collect();
    std::fs::write(&script, lines.join("\n")).expect("write script");

    let mut child = Command::new(env!("CARGO_BIN_EXE_rpar"))
        .arg("edit")
        .arg(&task)
        .arg("--headless-script")
        .arg(&script)
        .env("RPAR_AUTOSAVE_DIR", dir.join("autosave"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn rpar edit");
    let mut stdin = child.stdin.take().expect("stdin");
    // The child's lines through a channel, so a silent child fails the test
    // after a minute instead of hanging it.
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let stdout = BufReader::new(child.stdout.take().expect("stdout"));
    std::thread::spawn(move || {
        for line in stdout.lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut next = |what: &str| match rx.recv_timeout(std::time::Duration::from_secs(120)) {
        Ok(line) => line,
        Err(e) => {
            let _ = child.kill();
            panic!("no {what} from the child: {e}");
        }
    };
    assert_eq!(next("ready line"), "ready 0", "a fresh journal");
    for n in 1..=KILL_AFTER {
        writeln!(stdin, "step").expect("pace the child");
        stdin.flush().expect("flush");
        assert_eq!(next("acknowledgement"), format!("accepted {n}"), "step {n}");
    }
    // The child waits for the next step: no event is in flight.
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("wait");
    assert!(!status.success(), "killed, not exited: {status:?}");

    let registry = rpar_builtins::builtin_registry(&rpar_pipeline::plan::repo_assets_root());
    let on_disk = std::fs::read_to_string(&task).expect("task");
    assert_eq!(on_disk, bare_task(), "the session file itself was never written");
    let (session, planner, journal, recovered) = Session::open_recovering(&task, &journal_path(&task), &registry).expect("reopens");
    let recovered = recovered.expect("the journal is replayed");
    assert_eq!(recovered.events, KILL_AFTER, "exactly the acknowledged events");
    assert!(!recovered.torn_tail);
    assert_eq!(session.task.events.len(), KILL_AFTER);
    let points = planner.mode.path_request().expect("a path").points;
    assert_eq!(points.len(), KILL_AFTER + 2, "start, the recovered control points, goal");
    for (p, want) in points[1..=KILL_AFTER].iter().zip(&POINTS_MM) {
        assert!((p * 1e3 - nalgebra::Point3::from(*want)).norm() < 1e-6, "{p} vs {want:?}");
    }
    assert_eq!(journal.events(), KILL_AFTER);
    drop(journal);

    // Reopened again (e.g. a second crash before saving): still there.
    let (_, _, _, again) = Session::open_recovering(&task, &journal_path(&task), &registry).expect("reopens");
    assert_eq!(again.map(|r| r.events), Some(KILL_AFTER));

    // Saved: the events are in the file, the journal restarts empty.
    let (mut session, _, _, _) = Session::open_recovering(&task, &journal_path(&task), &registry).expect("reopens");
    session.save(&task).expect("save");
    let saved = std::fs::read_to_string(&task).expect("saved");
    rpar_pipeline::journal::Journal::start(&journal_path(&task), &saved).expect("fresh journal");
    let (session, _, _, none) = Session::open_recovering(&task, &journal_path(&task), &registry).expect("reopens");
    assert!(none.is_none(), "nothing left to recover");
    assert_eq!(session.task.events.len(), KILL_AFTER);
    assert!(journal_path(&task).exists(), "the old journal stays until the next event replaces it");
    let _ = std::fs::remove_dir_all(&dir);
}
