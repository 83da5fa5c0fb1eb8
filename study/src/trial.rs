//! One trial's measures, read off its log: time to completion, completion,
//! attempts, first-attempt success, collisions, control points, refusals,
//! the time spent in each workflow step (Table C-1) and the questionnaire.

use std::collections::BTreeMap;
use std::path::Path;

use crate::log::{Event, Outcome, Questionnaire, Record};
use crate::profile::{Operation, StudyTask};

/// The measures of one trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// Anonymised participant id.
    pub participant: String,
    /// Study task.
    pub study_task: StudyTask,
    /// Condition number.
    pub condition: u32,
    /// Profile name.
    pub profile: String,
    /// Profile hash.
    pub profile_hash: String,
    /// Whether the completion rule was met.
    pub completed: bool,
    /// Time from the start to completion (s), when completed.
    pub time_to_completion_s: Option<f64>,
    /// Attempts (1 + `Attempt` events).
    pub attempts: u32,
    /// The first plan passed every check and no second attempt was needed.
    pub first_attempt_success: bool,
    /// Collisions of the last plan (§6.6: path or swept end-effector outside the CFV).
    pub collisions: u32,
    /// Control points at the end (created + inserted − deleted).
    pub control_points: i64,
    /// Operations refused.
    pub refusals: u32,
    /// Seconds spent in each workflow step (summed over visits).
    pub step_s: BTreeMap<String, f64>,
    /// Part II of the questionnaire, if answered.
    pub questionnaire: Option<Questionnaire>,
}

/// Why a log is not a trial.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct TrialError {
    /// The log.
    pub file: String,
    /// What is missing or inconsistent.
    pub message: String,
}

impl Trial {
    /// Reads the measures off `records` (`file` names the log in errors).
    pub fn from_records(records: &[Record], file: &Path) -> Result<Self, TrialError> {
        let err = |message: String| TrialError { file: file.display().to_string(), message };
        let Some(Record { event: Event::TrialStart { participant, profile, profile_hash, study_task, condition, .. }, t: t0, .. }) = records.first() else {
            return Err(err("the first record is not trial-start".into()));
        };
        let mut trial = Trial {
            participant: participant.clone(),
            study_task: *study_task,
            condition: *condition,
            profile: profile.clone(),
            profile_hash: profile_hash.clone(),
            completed: false,
            time_to_completion_s: None,
            attempts: 1,
            first_attempt_success: false,
            collisions: 0,
            control_points: 0,
            refusals: 0,
            step_s: BTreeMap::new(),
            questionnaire: None,
        };
        let mut open: BTreeMap<String, f64> = BTreeMap::new();
        let mut first_plan: Option<bool> = None;
        for r in &records[1..] {
            match &r.event {
                Event::TrialStart { .. } => return Err(err(format!("record {}: a second trial-start", r.seq))),
                Event::StepEntered { step } => {
                    open.insert(step.clone(), r.t);
                }
                Event::StepLeft { step } => {
                    let since = open.remove(step).ok_or_else(|| err(format!("record {}: step {step:?} left but never entered", r.seq)))?;
                    *trial.step_s.entry(step.clone()).or_default() += r.t - since;
                }
                Event::Operation { operation, outcome } => match outcome {
                    Outcome::Accepted => match operation {
                        Operation::CreatePoint | Operation::InsertPoint => trial.control_points += 1,
                        Operation::DeletePoint => trial.control_points -= 1,
                        _ => {}
                    },
                    Outcome::Refused { .. } => trial.refusals += 1,
                },
                Event::Plan { passed, collisions, .. } => {
                    first_plan.get_or_insert(*passed);
                    trial.collisions = *collisions;
                }
                Event::Attempt { number } => trial.attempts = trial.attempts.max(*number),
                Event::Completed => {
                    if !trial.completed {
                        trial.completed = true;
                        trial.time_to_completion_s = Some(r.t - t0);
                    }
                }
                Event::TrialEnd { .. } => {
                    // Steps still open end with the trial.
                    for (step, since) in std::mem::take(&mut open) {
                        *trial.step_s.entry(step).or_default() += r.t - since;
                    }
                }
                Event::Questionnaire(q) => {
                    q.validate().map_err(|e| err(format!("record {}: questionnaire: {e}", r.seq)))?;
                    trial.questionnaire = Some(q.clone());
                }
            }
        }
        trial.first_attempt_success = first_plan == Some(true) && trial.attempts == 1;
        Ok(trial)
    }
}
