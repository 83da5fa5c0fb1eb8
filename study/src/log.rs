//! Trial logs: append-only JSON Lines, one [`Record`] per line, each
//! written, flushed and synced to disk before [`TrialLog::append`] returns —
//! a record that was acknowledged survives a killed editor. A reader takes
//! every complete line and reports a torn last line instead of failing.

use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::profile::{Operation, StudyTask};

/// Per-step categories of Table C-1 (orientation planning) plus the
/// workflow steps of either task, by the mode's step id.
pub type StepId = String;

/// What happened, as logged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum Event {
    /// The trial began.
    TrialStart {
        /// Anonymised participant id (e.g. `P07`); no personal data.
        participant: String,
        /// The profile's name.
        profile: String,
        /// BLAKE3 of the profile file.
        profile_hash: String,
        /// Study task.
        study_task: StudyTask,
        /// Condition number.
        condition: u32,
        /// The task file.
        task: PathBuf,
    },
    /// A workflow step was entered.
    StepEntered {
        /// The mode's step id.
        step: StepId,
    },
    /// A workflow step was left.
    StepLeft {
        /// The mode's step id.
        step: StepId,
    },
    /// The participant tried an operation.
    Operation {
        /// Which.
        operation: Operation,
        /// Accepted, or refused and why.
        outcome: Outcome,
    },
    /// A plan finished.
    Plan {
        /// Every check passed.
        passed: bool,
        /// Trajectory duration (s), when one was found.
        duration_s: Option<f64>,
        /// Failed checks, one sentence each.
        failures: Vec<String>,
        /// Collisions as §6.6 counts them: a path segment outside the CFV,
        /// or the swept end-effector leaving it along the path.
        collisions: u32,
    },
    /// A new attempt: a failed plan followed by re-creating points.
    Attempt {
        /// 1-based attempt number.
        number: u32,
    },
    /// The task's completion rule was met.
    Completed,
    /// The trial ended.
    TrialEnd {
        /// Why: `confirmed`, `completed`, `abandoned`, …
        reason: String,
    },
    /// The questionnaire after the trial (Appendix C, Part II).
    Questionnaire(Questionnaire),
}

/// The result of an operation.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "kebab-case")]
pub enum Outcome {
    /// Carried out.
    Accepted,
    /// Refused by the profile or the mode.
    Refused {
        /// The sentence the participant saw.
        reason: String,
    },
}

/// The three yes/no questions of Appendix C, Part II.
pub const YES_NO_QUESTIONS: [&str; 3] = [
    "Do you have experience of operating an industrial robot?",
    "Do you have experience of robot path and task planning (e.g. arc welding, material handling)?",
    "Have you used any other AR-based system?",
];

/// The seven rated questions of Appendix C, Part II (1 easy … 5 difficult).
pub const RATED_QUESTIONS: [&str; 7] = [
    "Is it easy to understand the probe manipulations that guide the virtual end-effector?",
    "Is it easy to select control points with the probe?",
    "Is it easy to modify control points (insert a point into the list, delete one)?",
    "Is it easy to define the coordinate frame at the first control point?",
    "Is it easy to select the end-effector orientation at each control point?",
    "Is it easy to modify the end-effector orientation at a control point of interest?",
    "Is it easy to learn and use this AR-based system for robot path planning?",
];

/// The closing free-text question of Appendix C, Part II.
pub const COMMENTS_QUESTION: &str = "Comments, and suggestions to improve the system (display, interaction device, interaction mechanism)";

/// Appendix C Part II: three yes/no answers, seven 1–5 ratings, comments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Questionnaire {
    /// The three yes/no questions, in order.
    pub yes_no: [bool; 3],
    /// The seven ratings, 1 (easy) … 5 (difficult), as the thesis scored them.
    pub ratings: [u8; 7],
    /// Free comments (empty if none).
    pub comments: String,
}

impl Questionnaire {
    /// Checks the ratings are 1–5.
    pub fn validate(&self) -> Result<(), String> {
        match self.ratings.iter().position(|r| !(1..=5).contains(r)) {
            Some(i) => Err(format!("rating {} is {}; ratings are 1–5", i + 1, self.ratings[i])),
            None => Ok(()),
        }
    }
}

/// One line of a log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// 0-based position in the log.
    pub seq: u64,
    /// Seconds since the trial started.
    pub t: f64,
    /// What happened.
    #[serde(flatten)]
    pub event: Event,
}

/// Why a log could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be opened, written or synced.
    #[error("{path}: {source}")]
    Io {
        /// The log.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A complete line is not a record (not a torn write: a corrupt file).
    #[error("{path}:{line}: not a trial record: {message}")]
    Corrupt {
        /// The log.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What the JSON reader said.
        message: String,
    },
    /// A time stamp is negative, not finite, beyond a year, or goes backwards.
    #[error("{path}: record {seq}: time {t} s is not within 0 s … a year or precedes the previous record")]
    BadTime {
        /// The log.
        path: PathBuf,
        /// The record.
        seq: u64,
        /// Its time.
        t: f64,
    },
}

/// The longest time a record may carry (s): a year, far beyond any trial,
/// so differences of times stay finite.
pub const MAX_TRIAL_S: f64 = 3.2e7;

/// An open trial log.
pub struct TrialLog {
    file: File,
    path: PathBuf,
    next: u64,
    last_t: f64,
}

impl TrialLog {
    /// Creates `path` (never overwrites: a trial's data is never lost).
    pub fn create(path: &Path) -> Result<Self, LogError> {
        let io = |source| LogError::Io { path: path.to_owned(), source };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = OpenOptions::new().create_new(true).append(true).open(path).map_err(io)?;
        Ok(Self { file, path: path.to_owned(), next: 0, last_t: 0.0 })
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `event` at time `t` and syncs it to disk; returns its record.
    pub fn append(&mut self, t: f64, event: Event) -> Result<Record, LogError> {
        if !(t <= MAX_TRIAL_S && t >= self.last_t) {
            return Err(LogError::BadTime { path: self.path.clone(), seq: self.next, t });
        }
        let record = Record { seq: self.next, t, event };
        let mut line = serde_json::to_vec(&record).map_err(|e| LogError::Io { path: self.path.clone(), source: std::io::Error::other(e) })?;
        line.push(b'\n');
        let io = |source| LogError::Io { path: self.path.clone(), source };
        self.file.write_all(&line).map_err(io)?;
        self.file.flush().map_err(io)?;
        self.file.sync_data().map_err(io)?;
        self.next += 1;
        self.last_t = t;
        Ok(record)
    }
}

/// A log as read back.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadLog {
    /// Every complete record, in order.
    pub records: Vec<Record>,
    /// The file ended in a partial line (a write cut off by a crash).
    pub torn_tail: bool,
}

/// Reads `path`: every complete line must be a record with increasing
/// `seq` and non-decreasing time; a last line without its newline is a torn
/// write and left out.
pub fn read_log(path: &Path) -> Result<ReadLog, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io { path: path.to_owned(), source })?;
    let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let torn_tail = complete < bytes.len();
    let mut records: Vec<Record> = Vec::new();
    for (i, line) in bytes[..complete].split(|b| *b == b'\n').enumerate() {
        if line.is_empty() {
            continue;
        }
        let r: Record = serde_json::from_slice(line).map_err(|e| LogError::Corrupt { path: path.to_owned(), line: i + 1, message: e.to_string() })?;
        let expected = records.len() as u64;
        if r.seq != expected {
            return Err(LogError::Corrupt { path: path.to_owned(), line: i + 1, message: format!("record number {} where {expected} was due", r.seq) });
        }
        if !((0.0..=MAX_TRIAL_S).contains(&r.t) && records.last().is_none_or(|p| r.t >= p.t)) {
            return Err(LogError::BadTime { path: path.to_owned(), seq: r.seq, t: r.t });
        }
        records.push(r);
    }
    Ok(ReadLog { records, torn_tail })
}
