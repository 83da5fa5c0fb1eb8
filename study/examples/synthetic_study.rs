//! Writes the trial logs of a synthetic study — ten participants, both tasks,
//! both conditions, step times drawn from seeded distributions — to try
//! `rpar study report` and to draw the README's figures. Not data of real
//! participants.
//!
//! `cargo run -p rpar-study --example synthetic_study -- OUT_DIR`

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpar_study::{Event, Operation, Outcome, Questionnaire, StudyTask, TrialLog};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).ok_or("usage: synthetic_study OUT_DIR")?;
    let out = std::path::Path::new(&out);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let steps = |task: StudyTask| match task {
        StudyTask::PickAndPlace => vec!["create-control-points", "modify", "plan"],
        StudyTask::PathFollowing => vec!["create-control-points", "define-frame", "orient-end-effector", "modify"],
    };
    for p in 1..=10 {
        let participant = format!("P{p:02}");
        let skill: f64 = rng.random_range(0.8..1.25);
        for task in [StudyTask::PickAndPlace, StudyTask::PathFollowing] {
            for condition in [1u32, 2] {
                let name = format!("{}-condition-{condition}", task.slug());
                let mut log = TrialLog::create(&out.join(format!("{participant}_{name}_synthetic.jsonl")))?;
                log.append(0.0, Event::TrialStart { participant: participant.clone(), profile: name, profile_hash: "synthetic".into(), study_task: task, condition, task: "synthetic".into() })?;
                let mut t = 0.0;
                // The limited condition is slower (no modification: points re-created instead).
                let factor = if condition == 1 { 1.35 } else { 1.0 };
                for step in steps(task) {
                    log.append(t, Event::StepEntered { step: step.into() })?;
                    let secs = skill * factor * rng.random_range(20.0..70.0);
                    for k in 0..4 {
                        log.append(t + secs * f64::from(k) / 5.0, Event::Operation { operation: Operation::CreatePoint, outcome: Outcome::Accepted })?;
                    }
                    if condition == 1 && step == "modify" {
                        log.append(t + secs * 0.9, Event::Operation { operation: Operation::MovePoint, outcome: Outcome::Refused { reason: "Moving control points is not part of this condition".into() } })?;
                    }
                    t += secs;
                    log.append(t, Event::StepLeft { step: step.into() })?;
                }
                let first_ok = rng.random_bool(if condition == 1 { 0.5 } else { 0.8 });
                log.append(t, Event::Plan { passed: first_ok, duration_s: Some(2.3), failures: vec![], collisions: u32::from(!first_ok) })?;
                if !first_ok {
                    log.append(t, Event::Attempt { number: 2 })?;
                    t += skill * factor * rng.random_range(15.0..40.0);
                    log.append(t, Event::Plan { passed: true, duration_s: Some(2.4), failures: vec![], collisions: 0 })?;
                }
                log.append(t, Event::Completed)?;
                log.append(t, Event::TrialEnd { reason: "completed".into() })?;
                let rating = |r: &mut ChaCha8Rng| r.random_range(1..=3u8) + u8::from(condition == 1);
                let ratings = [rating(&mut rng), rating(&mut rng), rating(&mut rng), rating(&mut rng), rating(&mut rng), rating(&mut rng), rating(&mut rng)];
                log.append(t + 60.0, Event::Questionnaire(Questionnaire { yes_no: [rng.random_bool(0.3), rng.random_bool(0.4), rng.random_bool(0.2)], ratings, comments: String::new() }))?;
            }
        }
    }
    println!("wrote 40 synthetic trial logs to {}", out.display());
    Ok(())
}
