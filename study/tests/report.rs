//! `report` on ten scripted participants × two tasks × two conditions,
//! checked against statistics computed here independently: means and
//! standard errors by their formulas, the t statistic's p-value by Simpson
//! integration of Student's density, Wilcoxon's exact p-value by
//! enumerating all 2ⁿ sign assignments.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpar_study::{Event, Operation, Outcome, Questionnaire, StudyTask, TrialLog, report};

/// Writes one scripted trial: steps with the given durations, points, a plan, completion.
fn write_trial(dir: &std::path::Path, participant: &str, task: StudyTask, condition: u32, steps: &[(&str, f64)], first_plan_ok: bool) -> f64 {
    let path = dir.join(format!("{participant}-{}-c{condition}.jsonl", task.slug()));
    let mut log = TrialLog::create(&path).expect("create");
    log.append(0.0, Event::TrialStart { participant: participant.into(), profile: format!("{}-c{condition}", task.slug()), profile_hash: "0".repeat(64), study_task: task, condition, task: "t.ron".into() }).expect("start");
    let mut t = 0.0;
    for (step, secs) in steps {
        log.append(t, Event::StepEntered { step: (*step).into() }).expect("enter");
        log.append(t + 0.1, Event::Operation { operation: Operation::CreatePoint, outcome: Outcome::Accepted }).expect("op");
        if condition == 1 {
            log.append(t + 0.2, Event::Operation { operation: Operation::MovePoint, outcome: Outcome::Refused { reason: "Moving control points is not part of this condition".into() } }).expect("op");
        }
        t += secs;
        log.append(t, Event::StepLeft { step: (*step).into() }).expect("leave");
    }
    log.append(t, Event::Plan { passed: first_plan_ok, duration_s: Some(2.5), failures: vec![], collisions: u32::from(!first_plan_ok) }).expect("plan");
    if !first_plan_ok {
        log.append(t, Event::Attempt { number: 2 }).expect("attempt");
        t += 5.0;
        log.append(t, Event::Plan { passed: true, duration_s: Some(2.4), failures: vec![], collisions: 0 }).expect("plan");
    }
    log.append(t, Event::Completed).expect("done");
    log.append(t, Event::TrialEnd { reason: "completed".into() }).expect("end");
    log.append(t + 30.0, Event::Questionnaire(Questionnaire { yes_no: [true, condition == 2, false], ratings: [4, 3, 5, 2, 4, 4, condition as u8 + 2], comments: String::new() })).expect("q");
    t
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn se(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64 / v.len() as f64).sqrt()
}

/// Two-sided p of Student's t with `nu` degrees of freedom by Simpson's rule on the density.
fn t_p(t: f64, nu: f64) -> f64 {
    let ln_gamma = |x: f64| {
        // Lanczos (g = 7), independent of statrs.
        let c = [0.999_999_999_999_809_9, 676.5203681218851, -1259.1392167224028, 771.323_428_777_653_1, -176.615_029_162_140_6, 12.507343278686905, -0.13857109526572012, 9.984_369_578_019_572e-6, 1.5056327351493116e-7];
        let x = x - 1.0;
        let mut a = c[0];
        for (i, ci) in c.iter().enumerate().skip(1) {
            a += ci / (x + i as f64);
        }
        let tt = x + 7.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * tt.ln() - tt + a.ln()
    };
    let k = (ln_gamma((nu + 1.0) / 2.0) - ln_gamma(nu / 2.0)).exp() / (nu * std::f64::consts::PI).sqrt();
    let f = |x: f64| k * (1.0 + x * x / nu).powf(-(nu + 1.0) / 2.0);
    let (a, b, n) = (0.0, t.abs(), 20_000);
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    1.0 - 2.0 * s * h / 3.0
}

/// Exact two-sided Wilcoxon p by enumerating sign assignments (no ties, no zeros).
fn wilcoxon_exact(d: &[f64]) -> (f64, f64) {
    let mut idx: Vec<usize> = (0..d.len()).collect();
    idx.sort_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()));
    let mut rank = vec![0.0; d.len()];
    for (r, &i) in idx.iter().enumerate() {
        rank[i] = (r + 1) as f64;
    }
    let w: f64 = (0..d.len()).filter(|&i| d[i] > 0.0).map(|i| rank[i]).sum();
    let total = (d.len() * (d.len() + 1)) as f64 / 2.0;
    let extreme = w.min(total - w);
    let n = d.len();
    let mut count = 0u64;
    for mask in 0u64..(1 << n) {
        let s: f64 = (0..n).filter(|i| mask >> i & 1 == 1).map(|i| (i + 1) as f64).sum();
        if s <= extreme + 1e-9 {
            count += 1;
        }
    }
    (w, (2.0 * count as f64 / (1u64 << n) as f64).min(1.0))
}

#[test]
fn ten_scripted_participants_reproduce_independent_statistics() {
    let dir = std::env::temp_dir().join(format!("rpar-study-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).expect("dir");
    let mut g = ChaCha8Rng::seed_from_u64(7);
    let mut times: std::collections::BTreeMap<(StudyTask, u32), Vec<f64>> = Default::default();
    for p in 1..=10 {
        let id = format!("P{p:02}");
        for task in [StudyTask::PickAndPlace, StudyTask::PathFollowing] {
            for condition in [1, 2] {
                let base = if condition == 1 { 60.0 } else { 45.0 };
                let steps: Vec<(&str, f64)> = match task {
                    StudyTask::PickAndPlace => vec![("set-start-goal", base * 0.2 + g.random_range(0.0..10.0)), ("create-control-points", base * 0.5 + g.random_range(0.0..20.0))],
                    StudyTask::PathFollowing => vec![
                        ("create-control-points", base * 0.3 + g.random_range(0.0..10.0)),
                        ("define-frame", 10.0 + g.random_range(0.0..5.0)),
                        ("orient-end-effector", base * 0.4 + g.random_range(0.0..15.0)),
                        ("modify", 5.0 + g.random_range(0.0..10.0)),
                    ],
                };
                let ok = !(condition == 1 && p % 4 == 0);
                let t = write_trial(&logs, &id, task, condition, &steps, ok);
                times.entry((task, condition)).or_default().push(t);
            }
        }
    }
    let out = dir.join("report");
    let r = report(&logs, &out).expect("report");
    assert_eq!(r.trials.len(), 40);
    for s in &r.summaries {
        let v = &times[&(s.study_task, s.condition)];
        let ttc = s.time_to_completion.expect("completed trials");
        assert!((ttc.mean - mean(v)).abs() < 1e-9 && (ttc.se - se(v)).abs() < 1e-9, "{ttc:?}");
        assert_eq!(s.completion_rate, 1.0);
        let expected_first = if s.condition == 1 { 0.8 } else { 1.0 };
        assert!((s.first_attempt_rate - expected_first).abs() < 1e-12);
        assert!((s.ratings[6].expect("rating 7").mean - f64::from(s.condition + 2)).abs() < 1e-12);
        assert_eq!(s.yes_share[1], Some(if s.condition == 2 { 1.0 } else { 0.0 }));
    }
    for c in &r.comparisons {
        assert_eq!(c.participants.len(), 10);
        let d: Vec<f64> = c.condition_1_s.iter().zip(&c.condition_2_s).map(|(a, b)| a - b).collect();
        let a = &times[&(c.study_task, 1)];
        assert_eq!(&c.condition_1_s, a, "pairs in participant order");
        let t = mean(&d) / se(&d);
        let tt = c.t_test.expect("t-test");
        assert!((tt.statistic - t).abs() < 1e-9, "{} vs {t}", tt.statistic);
        assert!((tt.p - t_p(t, 9.0)).abs() < 1e-6, "p = {} vs {}", tt.p, t_p(t, 9.0));
        let (w, p) = wilcoxon_exact(&d);
        let wx = c.wilcoxon.expect("wilcoxon");
        assert_eq!(wx.statistic, w);
        assert!((wx.p - p).abs() < 1e-12, "p = {} vs {p}", wx.p);
    }
    for name in ["trials.csv", "summary.csv", "steps.csv", "participant_steps.csv", "comparison.csv", "time_to_completion.svg", "steps_pick-and-place.svg", "participants_path-following.svg"] {
        let p = out.join(name);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(text.len() > 100, "{name} is nearly empty");
    }
    let trials_csv = std::fs::read_to_string(out.join("trials.csv")).expect("csv");
    assert_eq!(trials_csv.lines().count(), 41);
    assert!(trials_csv.contains("P04,pick-and-place,1,") && trials_csv.lines().any(|l| l.starts_with("P04,pick-and-place,1,") && l.contains(",2,false,")), "P04's condition-1 trial took 2 attempts");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn statistics_edge_cases() {
    use rpar_study::stats::{mean_se, paired_t, wilcoxon_signed_rank};
    assert!(mean_se(&[]).is_none());
    assert!(mean_se(&[3.0]).expect("one").se.is_nan());
    assert!(paired_t(&[1.0, 2.0], &[0.0, 1.0]).is_none(), "identical differences: t undefined");
    assert!(wilcoxon_signed_rank(&[1.0, 2.0], &[1.0, 2.0]).is_none());
    // Ties use the normal approximation: still a probability.
    let w = wilcoxon_signed_rank(&[1.0, 2.0, 3.0, 4.0], &[0.0, 1.0, 2.0, 5.0]).expect("ties");
    assert!(w.p > 0.0 && w.p <= 1.0);
}
