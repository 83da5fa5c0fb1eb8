//! Checking an executed motion (a simulated trajectory, issue 18) the way a
//! planned path is checked: the mode's check runs at every control step and
//! at configurations interpolated between steps, so that no link origin (and
//! no point of the tool, `tool_reach` from the flange) moves more than
//! `max_step` between two checks. Failures merge into time ranges per
//! reason, each with its deepest violation.

use nalgebra::Isometry3;
use rpar_sdk::mode::{IssueReason, Motion, MotionCheck, MotionIssue};
use rpar_sdk::robot::LinkPoses;
use rpar_sdk::{ModeError, RobotModel};

/// The most configurations interpolated between two control steps.
pub const MAX_PIECES: usize = 256;

/// One failed check at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Why.
    pub reason: IssueReason,
    /// The offending link (dof = the last link, which carries the tool).
    pub link: usize,
    /// Depth (m, ≥ 0).
    pub depth: f64,
}

/// What a mode's check found at one configuration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateCheck {
    /// Failed checks.
    pub violations: Vec<Violation>,
    /// Margin inside the CFV (m), when checked.
    pub volume_margin: Option<f64>,
    /// Distance to the nearest obstacle (m), when there are obstacles.
    pub obstacle_clearance: Option<f64>,
}

/// How finely a motion is walked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionWalk {
    /// The largest motion of a checked point between checks (m), e.g. half
    /// the CFV sphere radius.
    pub max_step: f64,
    /// How far the tool model reaches from the end-effector origin (m): its
    /// points move by up to `tool_reach` × the rotation angle.
    pub tool_reach: f64,
}

fn rejected(m: String) -> ModeError {
    ModeError::Rejected(m)
}

/// The largest displacement of a checked point between two configurations.
fn displacement(a: &LinkPoses, b: &LinkPoses, tool_reach: f64) -> f64 {
    let origin = |x: &Isometry3<f64>, y: &Isometry3<f64>| (x.translation.vector - y.translation.vector).norm();
    let links = a.links.iter().zip(&b.links).map(|(x, y)| origin(x, y)).fold(0.0, f64::max);
    let ee = origin(&a.end_effector, &b.end_effector) + tool_reach * a.end_effector.rotation.angle_to(&b.end_effector.rotation);
    links.max(ee)
}

/// The smaller of two optional margins; a missing one does not count.
pub fn min_of(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

struct Run {
    issue: MotionIssue,
    last: usize,
}

/// Walks `motion` (see the module doc) and calls `check` at every checked
/// configuration with its link frames; the runs of failures become
/// [`MotionIssue`]s. A motion whose sizes disagree or that holds a
/// non-finite value is refused with an error saying where.
pub fn check_motion(
    robot: &dyn RobotModel,
    motion: &Motion,
    walk: MotionWalk,
    mut check: impl FnMut(&LinkPoses, &mut StateCheck) -> Result<(), ModeError>,
) -> Result<MotionCheck, ModeError> {
    let n = motion.t.len();
    if motion.s.len() != n || motion.q.rows() != n || motion.q.ndof() != robot.dof() {
        return Err(rejected(format!(
            "motion of {n} times, {} path parameters and a {} × {} joint table for a {}-joint robot",
            motion.s.len(),
            motion.q.rows(),
            motion.q.ndof(),
            robot.dof()
        )));
    }
    if let Some((row, joint, value)) = motion.q.first_non_finite() {
        return Err(rejected(format!("motion q[{row}][{joint}] = {value}")));
    }
    if let Some(k) = (0..n).find(|&k| !(motion.t[k].is_finite() && motion.s[k].is_finite()) || (k > 0 && motion.t[k] < motion.t[k - 1])) {
        return Err(rejected(format!("motion time or path parameter {k} is not finite or not increasing")));
    }
    if !(walk.max_step.is_finite() && walk.max_step > 0.0 && walk.tool_reach.is_finite() && walk.tool_reach >= 0.0) {
        return Err(rejected(format!("motion walk step {} m / tool reach {} m", walk.max_step, walk.tool_reach)));
    }
    let fk = |q: &[f64]| robot.fk(q).map_err(|e| rejected(format!("fk: {e}")));
    let mut out = MotionCheck::default();
    let mut runs: Vec<Run> = Vec::new();
    let mut state = StateCheck::default();
    let mut q = vec![0.0; robot.dof()];
    let mut previous: Option<LinkPoses> = None;
    let mut index = 0usize;
    let mut between: LinkPoses;
    for k in 0..n {
        let here = fk(motion.q.row(k))?;
        let pieces = match &previous {
            None => 1,
            Some(p) => ((displacement(p, &here, walk.tool_reach) / walk.max_step).ceil() as usize).clamp(1, MAX_PIECES),
        };
        for i in 1..=pieces {
            // i = pieces is step k itself; the others lie between k−1 and k.
            let w = i as f64 / pieces as f64;
            let (poses, t, s) = if i == pieces || k == 0 {
                (&here, motion.t[k], motion.s[k])
            } else {
                let (a, b) = (motion.q.row(k - 1), motion.q.row(k));
                for j in 0..q.len() {
                    q[j] = a[j] + w * (b[j] - a[j]);
                }
                let lerp = |x: &[f64]| x[k - 1] + w * (x[k] - x[k - 1]);
                between = fk(&q)?;
                (&between, lerp(&motion.t), lerp(&motion.s))
            };
            state.violations.clear();
            state.volume_margin = None;
            state.obstacle_clearance = None;
            check(poses, &mut state)?;
            out.volume_margin = min_of(out.volume_margin, state.volume_margin);
            out.obstacle_clearance = min_of(out.obstacle_clearance, state.obstacle_clearance);
            for v in &state.violations {
                let depth = if v.depth.is_finite() { v.depth.max(0.0) } else { 0.0 };
                match runs.iter_mut().rev().find(|r| r.issue.reason == v.reason).filter(|r| r.last + 1 == index) {
                    Some(r) => {
                        r.issue.t_end = t;
                        r.issue.s_end = s;
                        r.last = index;
                        if depth > r.issue.depth {
                            (r.issue.depth, r.issue.t_deepest, r.issue.link) = (depth, t, v.link);
                        }
                    }
                    None => runs.push(Run {
                        issue: MotionIssue { t_start: t, t_end: t, s_start: s, s_end: s, reason: v.reason.clone(), link: v.link, depth, t_deepest: t },
                        last: index,
                    }),
                }
            }
            index += 1;
        }
        previous = Some(here);
    }
    out.states = index;
    out.issues = runs.into_iter().map(|r| r.issue).collect();
    Ok(out)
}
