//! The report of `rpar plan` (`report.json`) and its summaries of the
//! simulation and the §4.5.3 loop.

use rpar_sdk::mode::{IssueReason, MotionCheck, MotionIssue};
use serde::{Deserialize, Serialize};

use crate::simulate::{Halt, SimReport};
use crate::tuning::{Outcome, TuningReport};

/// One failed check, located on the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IssueReport {
    /// Spline segment (0: start → first control point, …).
    pub segment: usize,
    /// Last spline segment the range reaches.
    pub segment_end: usize,
    /// Path parameter range.
    pub s_start: f64,
    /// End of the range.
    pub s_end: f64,
    /// Why.
    pub reason: IssueReason,
    /// One line for people.
    pub description: String,
}

/// The checks part of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ChecksReport {
    /// No issue at all.
    pub passed: bool,
    /// Samples checked.
    pub samples: usize,
    /// Every offending range.
    pub issues: Vec<IssueReport>,
}

/// One rung of the κ ladder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KappaRow {
    /// κ_τ.
    pub kappa_tau: f64,
    /// κ_v.
    pub kappa_v: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Certified lower bound (s).
    pub lower_bound_s: Option<f64>,
    /// Energy E_opt (s).
    pub energy: f64,
}

/// The simulation part of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimSummary {
    /// Ran to the end without m_u > 1.
    pub completed: bool,
    /// max m_u.
    pub max_mu: f64,
    /// Joint (0-based) of max m_u.
    pub max_mu_joint: usize,
    /// The halt, if any.
    pub halt: Option<String>,
    /// Largest EE deviation (mm); `None` when only the halt is known.
    pub max_ee_deviation_mm: Option<f64>,
    /// Control steps simulated.
    pub steps: usize,
    /// κ_τ of the simulated plan.
    pub kappa_tau: f64,
}

/// A halt (m_u > 1) in plain numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HaltReport {
    /// Time (s).
    pub time_s: f64,
    /// Joint, 1-based as on the robot.
    pub joint: usize,
    /// `torque` or `velocity`.
    pub constraint: String,
    /// The simulated value (N·m or rad/s).
    pub value: f64,
    /// The bound it exceeded.
    pub bound: f64,
    /// m_u at the halt.
    pub mu: f64,
}

/// One attempt of the §4.5.3 loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttemptReport {
    /// κ_τ of the plan.
    pub kappa_tau: f64,
    /// Try at this κ (1-based).
    pub try_index: usize,
    /// Kp used.
    pub kp: Vec<f64>,
    /// Kd used.
    pub kd: Vec<f64>,
    /// Planned duration (s), when the plan succeeded.
    pub duration_s: Option<f64>,
    /// `completed`, `halted`, `collides` (completed, but the executed
    /// motion violates a check) or `plan-failed`.
    pub outcome: String,
    /// max m_u (completed) or m_u at the halt.
    pub max_mu: Option<f64>,
    /// Largest EE deviation (mm), completed runs.
    pub max_ee_deviation_mm: Option<f64>,
    /// The halt, if any.
    pub halt: Option<HaltReport>,
    /// One line for people.
    pub description: String,
}

/// The §4.5.3 loop in the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuningSummary {
    /// Some attempt completed with m_u ≤ 1.
    pub completed: bool,
    /// κ_τ of the completed attempt.
    pub kappa_tau: Option<f64>,
    /// Its duration (s).
    pub duration_s: Option<f64>,
    /// Its gains.
    pub kp: Option<Vec<f64>>,
    /// Its gains.
    pub kd: Option<Vec<f64>>,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptReport>,
    /// One line: the result, or that no κ of the ladder completed.
    pub result: String,
}

/// One violation of the executed (simulated) motion, located in time and
/// on the planned path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutionIssueReport {
    /// Time range (s).
    pub t_start_s: f64,
    /// End of the time range (s).
    pub t_end_s: f64,
    /// Planned path parameter range the motion was meant to be on.
    pub s_start: f64,
    /// End of that range.
    pub s_end: f64,
    /// Spline segment of `s_start` (as in the checks).
    pub segment: usize,
    /// Why.
    pub reason: IssueReason,
    /// The offending link (robot numbering, 0 = base; the last link carries
    /// the tool model).
    pub link: usize,
    /// Largest depth (mm): outside the CFV, or into the obstacle / link.
    pub depth_mm: f64,
    /// Time of the largest depth (s).
    pub t_deepest_s: f64,
    /// One line for people.
    pub description: String,
}

/// The check of the executed (simulated) motion of the reported
/// simulation: the planned path's checks, on where the robot really goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutionReport {
    /// No violation.
    pub collision_free: bool,
    /// Configurations checked (control steps and interpolated ones; 0: the
    /// mode checks no motion).
    pub states: usize,
    /// Smallest margin inside the CFV over the motion (mm; negative: it left).
    pub volume_margin_mm: Option<f64>,
    /// Smallest margin inside the CFV of the planned path at the same
    /// configurations' references (mm), for comparison.
    pub planned_volume_margin_mm: Option<f64>,
    /// Smallest distance to an obstacle (mm).
    pub obstacle_clearance_mm: Option<f64>,
    /// Every violation.
    pub issues: Vec<ExecutionIssueReport>,
    /// One line for people.
    pub summary: String,
}

/// The report of an executed motion's check (`stamps`: the segment
/// boundaries; `planned`: the same check of the reference motion).
pub fn execution_report(check: &MotionCheck, planned: Option<&MotionCheck>, stamps: &[f64]) -> ExecutionReport {
    let mm = |v: Option<f64>| v.map(|m| m * 1e3);
    let issues: Vec<ExecutionIssueReport> = check
        .issues
        .iter()
        .map(|i| ExecutionIssueReport {
            t_start_s: i.t_start,
            t_end_s: i.t_end,
            s_start: i.s_start,
            s_end: i.s_end,
            segment: super::segment_of(stamps, i.s_start),
            reason: i.reason.clone(),
            link: i.link,
            depth_mm: i.depth * 1e3,
            t_deepest_s: i.t_deepest,
            description: motion_issue_text(i),
        })
        .collect();
    let summary = if check.states == 0 {
        "the mode checks no executed motion".to_owned()
    } else if let Some(worst) = check.issues.iter().max_by(|a, b| a.depth.total_cmp(&b.depth)) {
        format!("the executed motion violates {} check(s); deepest: {}", check.issues.len(), motion_issue_text(worst))
    } else {
        let mut parts = vec![format!("the executed motion is collision-free ({} configurations checked", check.states)];
        if let Some(m) = check.volume_margin {
            parts.push(format!("≥ {:.2} mm inside the CFV", m * 1e3));
        }
        if let Some(c) = check.obstacle_clearance {
            parts.push(format!("≥ {:.1} mm from obstacles", c * 1e3));
        }
        parts.join(", ") + ")"
    };
    ExecutionReport {
        collision_free: check.issues.is_empty(),
        states: check.states,
        volume_margin_mm: mm(check.volume_margin),
        planned_volume_margin_mm: planned.and_then(|p| mm(p.volume_margin)),
        obstacle_clearance_mm: mm(check.obstacle_clearance),
        issues,
        summary,
    }
}

/// One line about an execution violation.
pub fn motion_issue_text(i: &MotionIssue) -> String {
    format!(
        "t = {:.3} … {:.3} s (s = {:.3} … {:.3}): link {}: {}, {:.2} mm deep at t = {:.3} s",
        i.t_start,
        i.t_end,
        i.s_start,
        i.s_end,
        i.link,
        i.reason,
        i.depth * 1e3,
        i.t_deepest
    )
}

/// `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PlanReport {
    /// Task name.
    pub task: String,
    /// Providers used, by kind.
    pub providers: Vec<String>,
    /// Points of the path request (m), start … goal.
    pub points: Vec<[f64; 3]>,
    /// Cartesian path length (m).
    pub path_length_m: f64,
    /// Checks.
    pub checks: ChecksReport,
    /// N.
    pub segments: usize,
    /// κ_τ, κ_v of the reported trajectory.
    pub kappa: (f64, f64),
    /// Optimised duration t_opt (s).
    pub duration_s: Option<f64>,
    /// Certified lower bound (s).
    pub lower_bound_s: Option<f64>,
    /// T*, the time-optimal duration of the same discretised problem (s).
    #[serde(default)]
    pub t_star_s: Option<f64>,
    /// E_opt.
    pub energy: Option<f64>,
    /// Largest EE speed on the grid (m/s).
    pub max_ee_speed_m_s: Option<f64>,
    /// Largest joint speed on the grid (rad/s).
    pub max_joint_speed: Option<f64>,
    /// Largest |τ| at the midpoints (N·m).
    pub max_abs_torque: Option<f64>,
    /// The final simulation: the completed run of the tuning loop, or the
    /// last halt (or the single run when the loop is off).
    pub simulation: Option<SimSummary>,
    /// The check of the reported simulation's executed motion.
    #[serde(default)]
    pub execution: Option<ExecutionReport>,
    /// Where no trajectory exists, when the optimiser proved it.
    #[serde(default)]
    pub infeasible: Option<super::context::InfeasibleStretch>,
    /// The §4.5.3 tuning loop (attempts and result).
    pub tuning: Option<TuningSummary>,
    /// κ_τ of the trajectory written to the program files (the one the
    /// simulation validated when the loop completed).
    pub program_kappa_tau: Option<f64>,
    /// max m_u (simulation).
    pub max_mu: Option<f64>,
    /// The κ ladder.
    pub kappa_table: Vec<KappaRow>,
    /// Files written (relative to the output folder).
    pub files: Vec<String>,
    /// Programs not written, with the reason (a placeholder controller calibration).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub programs_skipped: Vec<String>,
    /// Figures the mode reports through
    /// [`InteractionMode::report_metrics`] (e.g. `tracking_mean_mm` of a
    /// traced curve against the task's ground truth).
    #[serde(default)]
    pub mode_metrics: std::collections::BTreeMap<String, f64>,
}


/// One line about an issue reason ([`IssueReason`]'s `Display`).
pub fn reason_text(r: &IssueReason) -> String {
    r.to_string()
}

pub(crate) fn sim_summary(sim: &SimReport, kappa_tau: f64) -> SimSummary {
    let (k, _) = sim.mu.iter().enumerate().fold((0, 0.0), |b, (i, &m)| if m > b.1 { (i, m) } else { b });
    SimSummary {
        completed: sim.completed(),
        max_mu: sim.max_mu(),
        max_mu_joint: sim.mu_joint.get(k).copied().unwrap_or(0),
        halt: sim.halt.as_ref().map(|h| h.to_string()),
        max_ee_deviation_mm: Some(sim.max_ee_deviation_mm()),
        steps: sim.steps(),
        kappa_tau,
    }
}

pub(crate) fn halt_summary(h: &Halt, kappa_tau: f64) -> SimSummary {
    SimSummary {
        completed: false,
        max_mu: h.mu,
        max_mu_joint: h.joint,
        halt: Some(h.to_string()),
        max_ee_deviation_mm: None,
        steps: h.step + 1,
        kappa_tau,
    }
}

pub(crate) fn halt_report(h: &Halt) -> HaltReport {
    HaltReport { time_s: h.time, joint: h.joint + 1, constraint: h.constraint.to_string(), value: h.value, bound: h.bound, mu: h.mu }
}

pub(crate) fn tuning_summary(t: &TuningReport) -> TuningSummary {
    let attempts: Vec<AttemptReport> = t
        .attempts
        .iter()
        .map(|a| {
            let head = format!("κ_τ = {}, try {}", a.kappa_tau, a.try_index);
            let (outcome, max_mu, ee, halt, description) = match &a.outcome {
                Outcome::Completed { max_mu, max_ee_deviation_mm } => (
                    "completed",
                    Some(*max_mu),
                    Some(*max_ee_deviation_mm),
                    None,
                    format!("{head}: completed, max m_u {max_mu:.3}, max EE deviation {max_ee_deviation_mm:.2} mm"),
                ),
                Outcome::Halted(h) => ("halted", Some(h.mu), None, Some(halt_report(h)), format!("{head}: {h}")),
                Outcome::Collides { issue, count, max_mu, max_ee_deviation_mm } => (
                    "collides",
                    Some(*max_mu),
                    Some(*max_ee_deviation_mm),
                    None,
                    format!("{head}: completed with max m_u {max_mu:.3} but the executed motion violates {count} check(s); deepest: {}", motion_issue_text(issue)),
                ),
                Outcome::PlanFailed(e) => ("plan-failed", None, None, None, format!("{head}: no plan: {e}")),
            };
            AttemptReport {
                kappa_tau: a.kappa_tau,
                try_index: a.try_index,
                kp: a.gains.kp.clone(),
                kd: a.gains.kd.clone(),
                duration_s: a.duration,
                outcome: outcome.into(),
                max_mu,
                max_ee_deviation_mm: ee,
                halt,
                description,
            }
        })
        .collect();
    let result = match &t.tuned {
        Some(x) => format!(
            "completed at κ_τ = {} (T = {:.3} s) after {} attempts: max m_u {:.3} ≤ 1, max EE deviation {:.2} mm",
            x.kappa_tau,
            x.trajectory.duration,
            attempts.len(),
            x.report.max_mu(),
            x.report.max_ee_deviation_mm()
        ),
        None if t.attempts.iter().any(|a| matches!(a.outcome, Outcome::Collides { .. })) => format!(
            "no setting of the ladder executes collision-free in {} attempts; last: {}",
            attempts.len(),
            attempts.last().map(|a| a.description.as_str()).unwrap_or("none")
        ),
        None => format!(
            "no κ_τ of the ladder completed in {} attempts; last: {}",
            attempts.len(),
            attempts.last().map(|a| a.description.as_str()).unwrap_or("none")
        ),
    };
    TuningSummary {
        completed: t.tuned.is_some(),
        kappa_tau: t.tuned.as_ref().map(|x| x.kappa_tau),
        duration_s: t.tuned.as_ref().map(|x| x.trajectory.duration),
        kp: t.tuned.as_ref().map(|x| x.gains.kp.clone()),
        kd: t.tuned.as_ref().map(|x| x.gains.kd.clone()),
        attempts,
        result,
    }
}
