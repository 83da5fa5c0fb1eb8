//! # rpar-study
//!
//! User studies of AR robot programming as the thesis ran one (§6.6,
//! Table C-1, Appendix C): condition [`profile`]s that fix the task, the
//! providers, the panels and the allowed operations; crash-safe trial
//! [`log`]s; per-trial measures ([`trial`]); and the [`report`] with its
//! [`stats`] (mean ± SE, paired t-test, Wilcoxon signed-rank), CSV tables and
//! SVG plots. Bevy-free: the editor records into it, `rpar study report`
//! reads it.

pub mod classify;
pub mod log;
pub mod profile;
pub mod report;
pub mod stats;
pub mod trial;

pub use classify::classify;
pub use log::{COMMENTS_QUESTION, RATED_QUESTIONS, YES_NO_QUESTIONS, Event, Outcome, Questionnaire, ReadLog, Record, TrialLog, read_log};
pub use profile::{LoadedProfile, Operation, Panel, ProfileError, Refusal, StudyProfile, StudyTask};
pub use report::{Report, report};
pub use trial::Trial;
