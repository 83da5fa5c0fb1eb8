//! Trial logs survive a killed writer: a child process appends records and
//! reports each acknowledged one; SIGKILL mid-way leaves a log that reads
//! back to (at least) its last acknowledged record.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use rpar_study::{Event, Operation, Outcome, StudyTask, TrialLog, read_log};

const CHILD_VAR: &str = "RPAR_STUDY_LOG_CHILD";

/// The writer, run in a child process by the test below.
#[test]
fn child_writer() {
    let Some(path) = std::env::var_os(CHILD_VAR) else { return };
    let mut log = TrialLog::create(std::path::Path::new(&path)).expect("create");
    log.append(0.0, Event::TrialStart { participant: "P01".into(), profile: "p".into(), profile_hash: "h".into(), study_task: StudyTask::PickAndPlace, condition: 1, task: "t.ron".into() }).expect("start");
    for k in 1.. {
        let outcome = if k % 3 == 0 { Outcome::Refused { reason: "Moving control points is not part of this condition".into() } } else { Outcome::Accepted };
        let r = log.append(f64::from(k) * 0.01, Event::Operation { operation: Operation::CreatePoint, outcome }).expect("append");
        println!("acked {}", r.seq);
    }
}

#[test]
fn a_killed_trial_keeps_every_acknowledged_record() {
    let dir = std::env::temp_dir().join(format!("rpar-log-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("P01-trial.jsonl");
    let mut child = Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "child_writer", "--nocapture", "--test-threads", "1"])
        .env(CHILD_VAR, &path)
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the writer");
    let mut last = None;
    for line in BufReader::new(child.stdout.take().expect("stdout")).lines() {
        let line = line.expect("line");
        if let Some(n) = line.strip_prefix("acked ") {
            last = Some(n.parse::<u64>().expect("number"));
            if last == Some(200) {
                break;
            }
        }
    }
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    let acked = last.expect("the writer acknowledged records");
    let log = read_log(&path).expect("the log reads back");
    assert!(log.records.len() as u64 > acked, "{} records, {acked} acknowledged", log.records.len());
    for (i, r) in log.records.iter().enumerate() {
        assert_eq!(r.seq, i as u64);
    }
    // A torn last line is reported and left out; the rest still reads.
    let mut bytes = std::fs::read(&path).expect("read");
    bytes.extend_from_slice(b"{\"seq\":99999,\"t\":1");
    std::fs::write(&path, &bytes).expect("write");
    let torn = read_log(&path).expect("reads");
    assert!(torn.torn_tail && torn.records.len() == log.records.len());
    // A corrupt complete line is an error with its line number.
    bytes.extend_from_slice(b"\n");
    std::fs::write(&path, &bytes).expect("write");
    let e = read_log(&path).expect_err("corrupt").to_string();
    assert!(e.contains(&format!(":{}:", log.records.len() + 1)), "{e}");
    // A log is never overwritten.
    assert!(TrialLog::create(&path).is_err());
    let _ = std::fs::remove_dir_all(dir);
}
