//! Why `rpar plan` failed: what, and where.



use super::*;

/// Why `rpar plan` failed: what, and where.
#[derive(Debug, thiserror::Error)]
pub enum PlanFailure {
    /// The path passes its checks but no timing meets the robot's bounds
    /// on a stretch of it (`report.json` is still written).
    #[error("{file}: {stretch}")]
    Infeasible {
        /// The task file.
        file: String,
        /// Where and why.
        stretch: super::context::InfeasibleStretch,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The task file is not valid RON for the task format.
    #[error("{file}:{line}:{column}: {message}")]
    TaskSyntax {
        /// The task file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A provider could not be created.
    #[error("{file}: {what}: {message}")]
    Provider {
        /// The task file.
        file: String,
        /// Which field (`robot`, `mode`, …).
        what: &'static str,
        /// The registry's message.
        message: String,
    },
    /// The mode refused its section.
    #[error("{file}:{line}:{column}: mode_section{}: {message}", .field.as_ref().map(|f| format!(".{f}")).unwrap_or_default())]
    ModeSection {
        /// The task file.
        file: String,
        /// 1-based line (of the error, or of the section).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The offending field.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A scripted event was refused (the mode is left as before that event).
    #[error("{file}: events[{index}] (t = {time} s): {message}")]
    Event {
        /// The task file.
        file: String,
        /// Index of the event.
        index: usize,
        /// Its time (s).
        time: f64,
        /// The mode's error.
        message: String,
    },
    /// The mode has no path to plan yet.
    #[error("the mode has no path to plan (need start, goal and a complete workflow)")]
    NoPath,
    /// A pipeline stage failed.
    #[error("{stage}: {message}")]
    Stage {
        /// `fit`, `sample`, `joint-path`, `optimise`, `simulate`, `export`, `plot`.
        stage: &'static str,
        /// What went wrong.
        message: String,
    },
    /// The path failed the mode's checks; `report.json` lists them.
    #[error("path checks failed: {}", .issues.iter().map(|i| i.description.clone()).collect::<Vec<_>>().join("; "))]
    Checks {
        /// Every offending range.
        issues: Vec<IssueReport>,
        /// The report (with the checks) that was written.
        report: Box<PlanReport>,
    },
}

pub(crate) fn stage(stage: &'static str) -> impl Fn(&dyn std::fmt::Display) -> PlanFailure {
    move |e| PlanFailure::Stage { stage, message: e.to_string() }
}
