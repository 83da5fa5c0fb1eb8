//! Editing sessions: a task file plus everything the user did since.
//!
//! A session *is* a task file ([`TaskFile`]): the providers, the mode's
//! section as it was opened, the probe events the mode accepted since
//! (appended to `events`, so loading replays them into the same state), and
//! the planning and simulation settings as last changed. `rpar plan` runs a
//! saved session like any task. Files are written atomically (temporary
//! file + rename), so a crash never leaves half a session; the editor keeps
//! an autosave next to none of the user's files, in [`autosave_dir`].

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use rpar_sdk::{ProbeEvent, Registry};

use crate::plan::task::{ScriptedEvent, TaskFile};
use crate::plan::{PlanFailure, Planner};

/// An editing session.
#[derive(Clone, Debug)]
pub struct Session {
    /// The task with the accepted events appended.
    pub task: TaskFile,
    /// Where it was opened from or last saved to.
    pub path: Option<PathBuf>,
}

/// Why a session could not be opened or written.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The file does not parse or does not replay (see the inner error for
    /// the line, column or event).
    #[error("{0}")]
    Invalid(#[from] PlanFailure),
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Serialising failed (a value RON cannot write).
    #[error("writing the session: {0}")]
    Serialize(String),
    /// The session's journal cannot be read (see [`crate::journal`]).
    #[error("journal: {0}")]
    Journal(String),
}

impl Session {
    /// Opens a task or session file: parses it, creates the providers from
    /// `registry` and replays the events. Returns the session and its
    /// planner (providers + the mode in the replayed state).
    pub fn open(path: &Path, registry: &Registry) -> Result<(Self, Planner), SessionError> {
        let text = std::fs::read_to_string(path).map_err(|source| SessionError::Io { path: path.display().to_string(), source })?;
        let (mut session, planner) = Self::from_str(&text, &path.display().to_string(), registry)?;
        session.path = Some(path.to_owned());
        Ok((session, planner))
    }

    /// As [`open`](Self::open), from the file's text (`file` names it in errors).
    pub fn from_str(text: &str, file: &str, registry: &Registry) -> Result<(Self, Planner), SessionError> {
        let planner = Planner::from_task_str(text, file, registry)?;
        Ok((Self { task: planner.file.clone(), path: None }, planner))
    }

    /// A new, never saved session of `task` (e.g. [`TaskFile::blank`], or a
    /// template's task without its events), opened as its file would be.
    pub fn new_task(task: &TaskFile, registry: &Registry) -> Result<(Self, Planner), SessionError> {
        let text = Self { task: task.clone(), path: None }.to_ron()?;
        Self::from_str(&text, &format!("the new task {:?}", task.name), registry)
    }

    /// Appends an event the mode accepted.
    pub fn record(&mut self, event: &ProbeEvent) {
        self.task.events.push(ScriptedEvent::from_event(event));
    }

    /// Appends a mode parameter change the mode accepted.
    pub fn record_parameter(&mut self, time_s: f64, name: &str, value: rpar_sdk::mode::ParamValue) {
        self.task.events.push(ScriptedEvent::parameter(time_s, name, value));
    }

    /// The session as RON text (the task-file format).
    pub fn to_ron(&self) -> Result<String, SessionError> {
        let pretty = ron::ser::PrettyConfig::new().depth_limit(3).struct_names(true);
        let mut text = String::from("// rpar editing session (a task file: `rpar plan` runs it, `rpar edit` opens it).\n");
        text.push_str(&ron::ser::to_string_pretty(&self.task, pretty).map_err(|e| SessionError::Serialize(e.to_string()))?);
        text.push('\n');
        Ok(text)
    }

    /// Writes the session to `path` atomically and remembers the path.
    pub fn save(&mut self, path: &Path) -> Result<(), SessionError> {
        write_atomic(path, &self.to_ron()?)?;
        self.path = Some(path.to_owned());
        Ok(())
    }

    /// Writes the autosave copy into `dir` (see [`autosave_file`]).
    pub fn autosave(&self, dir: &Path) -> Result<PathBuf, SessionError> {
        let file = autosave_file(dir, self.path.as_deref());
        write_atomic(&file, &self.to_ron()?)?;
        Ok(file)
    }
}

/// Writes `text` to `path` through a temporary file in the same folder and
/// a rename: readers see the old or the new file, never a partial one.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), SessionError> {
    let io = |source| SessionError::Io { path: path.display().to_string(), source };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// The autosave folder: `$RPAR_AUTOSAVE_DIR`, else
/// `$XDG_STATE_HOME/rpar/autosave`, else `~/.local/state/rpar/autosave`.
pub fn autosave_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("RPAR_AUTOSAVE_DIR") {
        return PathBuf::from(d);
    }
    let state = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))
        .unwrap_or_else(std::env::temp_dir);
    state.join("rpar/autosave")
}

/// The autosave file of a session: `<stem>.autosave.ron` in `dir`, after
/// the session file's name (`untitled` for a session never saved).
pub fn autosave_file(dir: &Path, session: Option<&Path>) -> PathBuf {
    let stem = session.and_then(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "untitled".into());
    dir.join(format!("{stem}.autosave.ron"))
}

/// The newest autosave in `dir` that belongs to `session` (or any, with
/// `None`), with its modification time.
pub fn latest_autosave(dir: &Path, session: Option<&Path>) -> Option<(PathBuf, SystemTime)> {
    let wanted = session.map(|s| autosave_file(dir, Some(s)));
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".autosave.ron"))
        .filter(|p| wanted.as_ref().is_none_or(|w| w == p))
        .filter_map(|p| std::fs::metadata(&p).and_then(|m| m.modified()).ok().map(|t| (p, t)))
        .max_by_key(|(_, t)| *t)
}
