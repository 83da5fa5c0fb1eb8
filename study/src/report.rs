//! `rpar study report`: every trial log of a folder read back, summarised
//! per task × condition (time to completion mean ± SE, Fig. 6.20/6.21;
//! per-step min/mean/max, Fig. 6.23; per-participant step times, Fig. 6.22;
//! first-attempt success, collisions, completion, questionnaire), the
//! conditions compared per task over the participants who completed both
//! (paired t-test and Wilcoxon signed-rank), written as CSV tables and SVG plots.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::log::read_log;
use crate::profile::StudyTask;
use crate::stats::{MeanSe, TestResult, mean_se, paired_t, wilcoxon_signed_rank};
use crate::trial::Trial;

/// One task × condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Study task.
    pub study_task: StudyTask,
    /// Condition.
    pub condition: u32,
    /// Trials.
    pub trials: usize,
    /// Completed trials / trials.
    pub completion_rate: f64,
    /// Time to completion over completed trials (s).
    pub time_to_completion: Option<MeanSe>,
    /// First-attempt successes / trials.
    pub first_attempt_rate: f64,
    /// Collisions per trial.
    pub collisions: Option<MeanSe>,
    /// Attempts per trial.
    pub attempts: Option<MeanSe>,
    /// Seconds per step id (min, mean, max over trials that visited it).
    pub steps: BTreeMap<String, MeanSe>,
    /// Mean of each of the seven ratings over answered questionnaires.
    pub ratings: Vec<Option<MeanSe>>,
    /// Share of "yes" for each of the three questions.
    pub yes_share: Vec<Option<f64>>,
}

/// The paired comparison of conditions 1 and 2 on one task.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Study task.
    pub study_task: StudyTask,
    /// Participants who completed the task under both conditions, sorted.
    pub participants: Vec<String>,
    /// Time to completion under condition 1, per participant (s).
    pub condition_1_s: Vec<f64>,
    /// Under condition 2.
    pub condition_2_s: Vec<f64>,
    /// Paired t-test of condition 1 − condition 2.
    pub t_test: Option<TestResult>,
    /// Wilcoxon signed-rank test of the same differences.
    pub wilcoxon: Option<TestResult>,
}

fn mean_text(m: &Option<MeanSe>, unit: &str) -> String {
    match m {
        Some(m) if m.n >= 2 => format!("{:.1} ± {:.1}{unit} (n = {})", m.mean, m.se, m.n),
        Some(m) => format!("{:.1}{unit} (n = 1)", m.mean),
        None => "–".into(),
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} condition {}: {} trials, {:.0} % completed, time to completion {}, first-attempt success {:.0} %, collisions {}",
            self.study_task.slug(),
            self.condition,
            self.trials,
            100.0 * self.completion_rate,
            mean_text(&self.time_to_completion, " s"),
            100.0 * self.first_attempt_rate,
            mean_text(&self.collisions, ""),
        )
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} paired participants", self.study_task.slug(), self.participants.len())?;
        if let Some(t) = &self.t_test {
            write!(f, ", paired t = {:.3} (p = {:.4})", t.statistic, t.p)?;
        }
        if let Some(w) = &self.wilcoxon {
            write!(f, ", Wilcoxon W+ = {:.1} (p = {:.4})", w.statistic, w.p)?;
        }
        Ok(())
    }
}

/// Everything `rpar study report` computed.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Every trial read.
    pub trials: Vec<Trial>,
    /// Logs that ended in a torn line (their complete records were used).
    pub torn: Vec<PathBuf>,
    /// Per task × condition.
    pub summaries: Vec<Summary>,
    /// Per task.
    pub comparisons: Vec<Comparison>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A folder or file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// Which.
        path: PathBuf,
        /// What happened.
        message: String,
    },
    /// A log is unreadable or not a trial.
    #[error("{0}")]
    Log(String),
    /// No trial logs found.
    #[error("{0}: no trial logs (*.jsonl)")]
    Empty(PathBuf),
}

fn io(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Io { path: path.to_owned(), message: e.to_string() }
}

/// Reads every `*.jsonl` trial log in `dir` (not recursive).
pub fn read_trials(dir: &Path) -> Result<(Vec<Trial>, Vec<PathBuf>), ReportError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).map_err(|e| io(dir, e))?.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "jsonl")).collect();
    files.sort();
    if files.is_empty() {
        return Err(ReportError::Empty(dir.to_owned()));
    }
    let mut trials = Vec::new();
    let mut torn = Vec::new();
    for f in files {
        let log = read_log(&f).map_err(|e| ReportError::Log(e.to_string()))?;
        if log.torn_tail {
            torn.push(f.clone());
        }
        trials.push(Trial::from_records(&log.records, &f).map_err(|e| ReportError::Log(e.to_string()))?);
    }
    Ok((trials, torn))
}

/// Summaries and comparisons of `trials`.
pub fn analyse(trials: &[Trial]) -> (Vec<Summary>, Vec<Comparison>) {
    let groups: BTreeSet<(StudyTask, u32)> = trials.iter().map(|t| (t.study_task, t.condition)).collect();
    let summaries = groups
        .iter()
        .map(|&(task, condition)| {
            let g: Vec<&Trial> = trials.iter().filter(|t| t.study_task == task && t.condition == condition).collect();
            let n = g.len() as f64;
            let ttc: Vec<f64> = g.iter().filter_map(|t| t.time_to_completion_s).collect();
            let steps_ids: BTreeSet<&String> = g.iter().flat_map(|t| t.step_s.keys()).collect();
            let steps = steps_ids
                .into_iter()
                .filter_map(|s| mean_se(&g.iter().filter_map(|t| t.step_s.get(s).copied()).collect::<Vec<_>>()).map(|m| (s.clone(), m)))
                .collect();
            let answered: Vec<_> = g.iter().filter_map(|t| t.questionnaire.as_ref()).collect();
            Summary {
                study_task: task,
                condition,
                trials: g.len(),
                completion_rate: g.iter().filter(|t| t.completed).count() as f64 / n,
                time_to_completion: mean_se(&ttc),
                first_attempt_rate: g.iter().filter(|t| t.first_attempt_success).count() as f64 / n,
                collisions: mean_se(&g.iter().map(|t| f64::from(t.collisions)).collect::<Vec<_>>()),
                attempts: mean_se(&g.iter().map(|t| f64::from(t.attempts)).collect::<Vec<_>>()),
                steps,
                ratings: (0..7).map(|i| mean_se(&answered.iter().map(|q| f64::from(q.ratings[i])).collect::<Vec<_>>())).collect(),
                yes_share: (0..3).map(|i| (!answered.is_empty()).then(|| answered.iter().filter(|q| q.yes_no[i]).count() as f64 / answered.len() as f64)).collect(),
            }
        })
        .collect();
    let tasks: BTreeSet<StudyTask> = trials.iter().map(|t| t.study_task).collect();
    let comparisons = tasks
        .into_iter()
        .map(|task| {
            let time = |p: &str, c: u32| trials.iter().find(|t| t.study_task == task && t.condition == c && t.participant == p).and_then(|t| t.time_to_completion_s);
            let people: BTreeSet<&str> = trials.iter().filter(|t| t.study_task == task).map(|t| t.participant.as_str()).collect();
            let both: Vec<(&str, f64, f64)> = people.into_iter().filter_map(|p| Some((p, time(p, 1)?, time(p, 2)?))).collect();
            let a: Vec<f64> = both.iter().map(|x| x.1).collect();
            let b: Vec<f64> = both.iter().map(|x| x.2).collect();
            Comparison {
                study_task: task,
                participants: both.iter().map(|x| x.0.to_owned()).collect(),
                t_test: paired_t(&a, &b),
                wilcoxon: wilcoxon_signed_rank(&a, &b),
                condition_1_s: a,
                condition_2_s: b,
            }
        })
        .collect();
    (summaries, comparisons)
}

fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.6}")).unwrap_or_default()
}

/// Reads `dir`, analyses it and writes the tables and plots into `out`.
pub fn report(dir: &Path, out: &Path) -> Result<Report, ReportError> {
    let (trials, torn) = read_trials(dir)?;
    let (summaries, comparisons) = analyse(&trials);
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let mut written = Vec::new();
    let mut write = |name: &str, text: String| -> Result<(), ReportError> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| io(&p, e))?;
        written.push(p);
        Ok(())
    };
    let mut s = String::from("participant,task,condition,profile,profile_hash,completed,time_to_completion_s,attempts,first_attempt_success,collisions,control_points,refusals\n");
    for t in &trials {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            t.participant, t.study_task.slug(), t.condition, t.profile, t.profile_hash, t.completed, opt(t.time_to_completion_s), t.attempts, t.first_attempt_success, t.collisions, t.control_points, t.refusals
        );
    }
    write("trials.csv", s)?;
    let mut s = String::from("task,condition,trials,completion_rate,ttc_mean_s,ttc_se_s,ttc_min_s,ttc_max_s,first_attempt_rate,collisions_mean,attempts_mean");
    for i in 1..=7 {
        let _ = write!(s, ",rating{i}_mean");
    }
    for i in 1..=3 {
        let _ = write!(s, ",yes{i}_share");
    }
    s.push('\n');
    for m in &summaries {
        let t = m.time_to_completion;
        let _ = write!(
            s,
            "{},{},{},{:.6},{},{},{},{},{:.6},{},{}",
            m.study_task.slug(),
            m.condition,
            m.trials,
            m.completion_rate,
            opt(t.map(|x| x.mean)),
            opt(t.map(|x| x.se)),
            opt(t.map(|x| x.min)),
            opt(t.map(|x| x.max)),
            m.first_attempt_rate,
            opt(m.collisions.map(|x| x.mean)),
            opt(m.attempts.map(|x| x.mean))
        );
        for r in &m.ratings {
            let _ = write!(s, ",{}", opt(r.map(|x| x.mean)));
        }
        for y in &m.yes_share {
            let _ = write!(s, ",{}", opt(*y));
        }
        s.push('\n');
    }
    write("summary.csv", s)?;
    let mut s = String::from("task,condition,step,n,min_s,mean_s,max_s\n");
    for m in &summaries {
        for (step, v) in &m.steps {
            let _ = writeln!(s, "{},{},{step},{},{:.6},{:.6},{:.6}", m.study_task.slug(), m.condition, v.n, v.min, v.mean, v.max);
        }
    }
    write("steps.csv", s)?;
    let mut s = String::from("participant,task,condition,step,seconds\n");
    for t in &trials {
        for (step, v) in &t.step_s {
            let _ = writeln!(s, "{},{},{},{step},{v:.6}", t.participant, t.study_task.slug(), t.condition);
        }
    }
    write("participant_steps.csv", s)?;
    let mut s = String::from("task,pairs,cond1_mean_s,cond2_mean_s,t,t_p,wilcoxon_w_plus,wilcoxon_p\n");
    for c in &comparisons {
        let mean = |v: &[f64]| mean_se(v).map(|m| m.mean);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            c.study_task.slug(),
            c.participants.len(),
            opt(mean(&c.condition_1_s)),
            opt(mean(&c.condition_2_s)),
            opt(c.t_test.map(|t| t.statistic)),
            opt(c.t_test.map(|t| t.p)),
            opt(c.wilcoxon.map(|t| t.statistic)),
            opt(c.wilcoxon.map(|t| t.p))
        );
    }
    write("comparison.csv", s)?;
    let p = out.join("time_to_completion.svg");
    plot_completion(&summaries, &p).map_err(|e| io(&p, e))?;
    written.push(p);
    for task in summaries.iter().map(|m| m.study_task).collect::<BTreeSet<_>>() {
        let p = out.join(format!("steps_{}.svg", task.slug()));
        plot_steps(&summaries, task, &p).map_err(|e| io(&p, e))?;
        written.push(p);
        let p = out.join(format!("participants_{}.svg", task.slug()));
        plot_participants(&trials, task, &p).map_err(|e| io(&p, e))?;
        written.push(p);
    }
    Ok(Report { trials, torn, summaries, comparisons, written })
}

type PlotResult = Result<(), Box<dyn std::error::Error>>;

const COLOURS: [RGBColor; 4] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40)];

/// Fig. 6.20/6.21: mean time to completion ± SE per task × condition.
fn plot_completion(summaries: &[Summary], path: &Path) -> PlotResult {
    let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let bars: Vec<(String, f64, f64)> = summaries.iter().filter_map(|m| m.time_to_completion.map(|t| (format!("{} C{}", m.study_task.slug(), m.condition), t.mean, if t.se.is_finite() { t.se } else { 0.0 }))).collect();
    let top = bars.iter().map(|b| b.1 + b.2).fold(1.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption("Time to completion (mean ± SE)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..bars.len().max(1) as f64 - 0.5, 0.0..top)?;
    let labels: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(bars.len().max(1))
        .x_label_formatter(&|x| category(&labels, *x))
        .y_desc("s")
        .draw()?;
    for (i, (_, mean, se)) in bars.iter().enumerate() {
        let x = i as f64;
        chart.draw_series(std::iter::once(Rectangle::new([(x - 0.3, 0.0), (x + 0.3, *mean)], COLOURS[i % 4].filled())))?;
        chart.draw_series(std::iter::once(PathElement::new(vec![(x, mean - se), (x, mean + se)], BLACK.stroke_width(2))))?;
    }
    root.present()?;
    Ok(())
}

/// The label of the category at integer position `x` (tick labels elsewhere stay empty).
fn category(labels: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 { labels.get(i as usize).cloned().unwrap_or_default() } else { String::new() }
}

/// Fig. 6.23: per-step min / mean / max for each condition of a task.
fn plot_steps(summaries: &[Summary], task: StudyTask, path: &Path) -> PlotResult {
    let root = SVGBackend::new(path, (820, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let ms: Vec<&Summary> = summaries.iter().filter(|m| m.study_task == task).collect();
    let steps: Vec<String> = ms.iter().flat_map(|m| m.steps.keys().cloned()).collect::<BTreeSet<_>>().into_iter().collect();
    let top = ms.iter().flat_map(|m| m.steps.values().map(|v| v.max)).fold(1.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: time per step (min–max, mean)", task.slug()), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..steps.len().max(1) as f64 - 0.5, 0.0..top)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(steps.len().max(1))
        .x_label_formatter(&|x| category(&steps, *x))
        .y_desc("s")
        .draw()?;
    let width = 0.7 / ms.len().max(1) as f64;
    for (k, m) in ms.iter().enumerate() {
        let colour = COLOURS[k % 4];
        let pts: Vec<(f64, &MeanSe)> = steps.iter().enumerate().filter_map(|(i, s)| m.steps.get(s).map(|v| (i as f64 - 0.35 + width * (k as f64 + 0.5), v))).collect();
        chart
            .draw_series(pts.iter().map(|(x, v)| Rectangle::new([(x - width * 0.35, v.min), (x + width * 0.35, v.max)], colour.mix(0.35).filled())))?
            .label(format!("condition {}", m.condition))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
        chart.draw_series(pts.iter().map(|(x, v)| Circle::new((*x, v.mean), 4, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// Fig. 6.22: each participant's time per step, one line per participant and condition.
fn plot_participants(trials: &[Trial], task: StudyTask, path: &Path) -> PlotResult {
    let root = SVGBackend::new(path, (820, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let ts: Vec<&Trial> = trials.iter().filter(|t| t.study_task == task).collect();
    let steps: Vec<String> = ts.iter().flat_map(|t| t.step_s.keys().cloned()).collect::<BTreeSet<_>>().into_iter().collect();
    let top = ts.iter().flat_map(|t| t.step_s.values().copied()).fold(1.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: time per step and participant", task.slug()), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.2..(steps.len().max(1) as f64 - 0.8), 0.0..top)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(steps.len().max(1))
        .x_label_formatter(&|x| steps.get(x.round() as usize).filter(|_| (x - x.round()).abs() < 0.01).cloned().unwrap_or_default())
        .y_desc("s")
        .draw()?;
    for t in &ts {
        let colour = COLOURS[(t.condition as usize + 3) % 4];
        let line: Vec<(f64, f64)> = steps.iter().enumerate().filter_map(|(i, s)| t.step_s.get(s).map(|v| (i as f64, *v))).collect();
        chart.draw_series(LineSeries::new(line, colour.mix(0.7).stroke_width(1)))?;
    }
    root.present()?;
    Ok(())
}
