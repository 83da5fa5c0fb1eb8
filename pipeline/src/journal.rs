//! The crash-safe write-ahead journal of an editing session (issue 18).
//!
//! Beside a session file `dir/NAME` lives `dir/.NAME.journal` (a host may
//! put it elsewhere, e.g. for read-only shipped tasks), JSON lines:
//! a header naming the session file's content it continues (an FNV-1a hash
//! of the text), then one [`ScriptedEvent`] per line, each appended and
//! synced to disk ([`File::sync_data`]) before the editor acknowledges the
//! event. Saving the session starts a fresh journal on the saved text.
//! Opening a session whose journal holds events and continues the file's
//! present content replays them ([`Session::open_recovering`]): a crash (or
//! SIGKILL) loses nothing that was acknowledged. A journal of other content
//! (the file was changed elsewhere) is never applied.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::plan::task::ScriptedEvent;
use crate::session::{Session, SessionError};

/// The journal format's version.
pub const JOURNAL_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    journal: u32,
    /// FNV-1a 64 of the session file's text this journal continues (hex).
    base: String,
}

/// FNV-1a 64: a stable content hash (the same across builds and machines).
pub fn content_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The usual journal file of `session`: `.NAME.journal` in the same folder.
pub fn journal_path(session: &Path) -> PathBuf {
    let name = session.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
    session.with_file_name(format!(".{name}.journal"))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SessionError + '_ {
    move |source| SessionError::Io { path: path.display().to_string(), source }
}

/// A session's journal, appended to as events are accepted. The file is
/// created at the first event, so opening and closing a session without
/// edits leaves nothing beside it.
#[derive(Debug)]
pub struct Journal {
    file: Option<File>,
    path: PathBuf,
    base: String,
    events: usize,
}

impl Journal {
    /// A fresh journal in `file` continuing `base_text` (the session file's
    /// content as opened or saved); it replaces any old one at its first event.
    pub fn start(file: &Path, base_text: &str) -> Result<Self, SessionError> {
        Ok(Self { file: None, path: file.to_owned(), base: content_hash(base_text), events: 0 })
    }

    /// Continues the journal at `path` (after a recovery), appending.
    fn resume(path: &Path, base_text: &str, events: usize) -> Result<Self, SessionError> {
        let file = OpenOptions::new().append(true).open(path).map_err(io(path))?;
        Ok(Self { file: Some(file), path: path.to_owned(), base: content_hash(base_text), events })
    }

    fn file(&mut self) -> Result<&mut File, SessionError> {
        if self.file.is_none() {
            let mut file = File::create(&self.path).map_err(io(&self.path))?;
            let header = serde_json::to_string(&Header { journal: JOURNAL_VERSION, base: self.base.clone() }).map_err(|e| SessionError::Serialize(e.to_string()))?;
            writeln!(file, "{header}").map_err(io(&self.path))?;
            file.sync_all().map_err(io(&self.path))?;
            // The new directory entry must survive a crash too.
            if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty())
                && let Ok(d) = File::open(dir)
            {
                let _ = d.sync_all();
            }
            self.file = Some(file);
        }
        self.file.as_mut().ok_or_else(|| SessionError::Journal("the journal is not open".into()))
    }

    /// Appends `event` and syncs it to disk; only then is it safe.
    pub fn append(&mut self, event: &ScriptedEvent) -> Result<(), SessionError> {
        let line = serde_json::to_string(event).map_err(|e| SessionError::Serialize(e.to_string()))?;
        let path = self.path.clone();
        let file = self.file()?;
        writeln!(file, "{line}").map_err(io(&path))?;
        file.sync_data().map_err(io(&path))?;
        self.events += 1;
        Ok(())
    }

    /// Events appended since the journal (re)started, recovered ones included.
    pub fn events(&self) -> usize {
        self.events
    }

    /// The journal's file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Events a journal holds beyond its session file.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovery {
    /// The journal file.
    pub journal: PathBuf,
    /// Its events, in order.
    pub events: Vec<ScriptedEvent>,
    /// The last line was cut off (the crash came during a write): dropped.
    pub torn_tail: bool,
}

/// Why a journal cannot be used (it is kept, never applied).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{journal}:{line}: {reason}")]
pub struct JournalError {
    /// The journal file.
    pub journal: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// The journal in `file` if it continues `base_text` and holds events.
/// `Ok(None)`: no journal, an empty one, or one of other content.
pub fn pending_recovery(file: &Path, base_text: &str) -> Result<Option<Recovery>, JournalError> {
    let journal = file.to_owned();
    let Ok(text) = std::fs::read_to_string(&journal) else {
        return Ok(None);
    };
    let bad = |line: usize, reason: String| JournalError { journal: journal.display().to_string(), line, reason };
    let mut lines = text.split_inclusive('\n').enumerate();
    let Some((_, first)) = lines.next() else {
        return Ok(None);
    };
    let header: Header = serde_json::from_str(first.trim_end()).map_err(|e| bad(1, format!("not a journal header: {e}")))?;
    if header.journal != JOURNAL_VERSION {
        return Err(bad(1, format!("journal version {} (this build reads {JOURNAL_VERSION})", header.journal)));
    }
    if header.base != content_hash(base_text) {
        return Ok(None);
    }
    let mut events = Vec::new();
    let mut torn_tail = false;
    for (i, line) in lines {
        let complete = line.ends_with('\n');
        match serde_json::from_str::<ScriptedEvent>(line.trim_end()) {
            Ok(e) if complete => events.push(e),
            // Only the last line can be a write the crash cut off.
            _ if !complete => torn_tail = true,
            Ok(_) => unreachable!("complete handled above"),
            Err(e) => return Err(bad(i + 1, e.to_string())),
        }
    }
    Ok((!events.is_empty()).then_some(Recovery { journal, events, torn_tail }))
}

/// What [`Session::open_recovering`] recovered.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovered {
    /// Events replayed from the journal.
    pub events: usize,
    /// The journal's last line was cut off and dropped.
    pub torn_tail: bool,
    /// The journal file.
    pub journal: PathBuf,
}

impl Session {
    /// Opens `path` and replays the events of its journal (in `journal`,
    /// usually [`journal_path`]) when it continues the file; returns the session, its planner, the journal to append to
    /// from now on, and what was recovered. A journal that does not replay
    /// (its events are refused by the mode) is reported as an error and left
    /// untouched; the caller may open the file without it.
    pub fn open_recovering(path: &Path, journal: &Path, registry: &rpar_sdk::Registry) -> Result<(Self, crate::plan::Planner, Journal, Option<Recovered>), SessionError> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let file = path.display().to_string();
        let recovery = pending_recovery(journal, &text).map_err(|e| SessionError::Journal(e.to_string()))?;
        let Some(recovery) = recovery else {
            let (mut session, planner) = Self::from_str(&text, &file, registry)?;
            session.path = Some(path.to_owned());
            let journal = Journal::start(journal, &text)?;
            return Ok((session, planner, journal, None));
        };
        let (base, _) = Self::from_str(&text, &file, registry)?;
        let mut task = base.task.clone();
        task.events.extend(recovery.events.iter().cloned());
        let replayed = Self { task, path: Some(path.to_owned()) }.to_ron()?;
        let name = format!("{} with its journal {}", file, recovery.journal.display());
        let (mut session, planner) = Self::from_str(&replayed, &name, registry)?;
        session.path = Some(path.to_owned());
        let journal = Journal::resume(&recovery.journal, &text, recovery.events.len())?;
        Ok((session, planner, journal, Some(Recovered { events: recovery.events.len(), torn_tail: recovery.torn_tail, journal: recovery.journal })))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(t: f64) -> ScriptedEvent {
        ScriptedEvent { time_s: t, tip_mm: Some((200.0, 0.0, 300.0)), action: Some(rpar_sdk::ProbeAction::Primary), quat_wxyz: None, set_parameter: None }
    }

    #[test]
    fn appended_events_come_back_a_torn_tail_is_dropped_other_content_is_ignored() {
        let dir = std::env::temp_dir().join(format!("rpar-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let session = journal_path(&dir.join("task.ron"));
        let mut j = Journal::start(&session, "base text").unwrap();
        assert!(!session.exists(), "no file before the first event");
        assert_eq!(pending_recovery(&session, "base text").unwrap(), None, "no journal recovers nothing");
        for t in [1.0, 2.0, 3.0] {
            j.append(&event(t)).unwrap();
        }
        let r = pending_recovery(&session, "base text").unwrap().expect("three events");
        assert_eq!(r.events, vec![event(1.0), event(2.0), event(3.0)]);
        assert!(!r.torn_tail);
        assert_eq!(pending_recovery(&session, "the file changed since").unwrap(), None, "never applied to other content");
        // A write cut off by the crash.
        let mut f = OpenOptions::new().append(true).open(&session).unwrap();
        write!(f, "{{\"time_s\": 4.0, \"tip_").unwrap();
        let r = pending_recovery(&session, "base text").unwrap().expect("still three");
        assert!(r.torn_tail && r.events.len() == 3);
        // A corrupt complete line is an error naming the line.
        std::fs::write(&session, format!("{}\n{}\nnot json\n", serde_json::to_string(&Header { journal: 1, base: content_hash("b") }).unwrap(), serde_json::to_string(&event(1.0)).unwrap())).unwrap();
        let e = pending_recovery(&session, "b").unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
