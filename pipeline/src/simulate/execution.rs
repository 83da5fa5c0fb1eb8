//! The simulated execution checked like the planned path (issue 18): the
//! control steps of a [`SimReport`] become a [`Motion`] (each step with the
//! planned path parameter its reference was at), which the mode checks
//! ([`InteractionMode::check_motion`]) against its volumes, obstacles and
//! self-collision.

use rpar_sdk::mode::{ModeContext, Motion, MotionCheck};
use rpar_sdk::{InteractionMode, JointTable, Trajectory};

use super::SimReport;

/// The path parameter at time `t` of `traj` (linear between its grid
/// points; clamped to [0, duration]).
pub fn path_parameter_at(traj: &Trajectory, t: f64) -> f64 {
    let (ts, s) = (&traj.t, &traj.s);
    if ts.is_empty() || s.len() != ts.len() {
        return 0.0;
    }
    let i = ts.partition_point(|&x| x <= t);
    if i == 0 {
        return s[0];
    }
    if i >= ts.len() {
        return s[s.len() - 1];
    }
    let (t0, t1) = (ts[i - 1], ts[i]);
    let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
    s[i - 1] + w * (s[i] - s[i - 1])
}

/// The motion of configurations `q` taken every `period` along `traj`
/// (row k at t = k·period, with the path parameter of `traj` there).
pub fn motion_of(traj: &Trajectory, period: f64, q: JointTable) -> Motion {
    let t: Vec<f64> = (0..q.rows()).map(|k| k as f64 * period).collect();
    let s = t.iter().map(|&t| path_parameter_at(traj, t)).collect();
    Motion { t, s, q }
}

/// The executed motion of `report` (the simulation of `traj`).
pub fn executed_motion(traj: &Trajectory, report: &SimReport) -> Motion {
    motion_of(traj, report.period, report.q.clone())
}

/// Checks the simulated execution of `traj` with `mode`'s own checks.
pub fn check_execution(mode: &dyn InteractionMode, ctx: &ModeContext<'_>, traj: &Trajectory, report: &SimReport) -> Result<MotionCheck, rpar_sdk::ModeError> {
    mode.check_motion(&executed_motion(traj, report), ctx)
}
