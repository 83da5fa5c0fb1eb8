//! [`Optimizer`] across the boundary. The host's robot is lent to the
//! plugin for each call; the trajectory that comes back is checked against
//! the path and the limits it was asked for before a host sees it.

use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::robot::{RemoteRobot, RobotServer};
use super::wire::{Answer, Remote, Serve, lend};
use crate::error::{Constraint, PlanError, PluginFault};
use crate::limits::Limits;
use crate::optimizer::{Optimizer, OptimizerParams};
use crate::path::JointPath;
use crate::robot::RobotModel;
use crate::trajectory::Trajectory;

/// Requests to an optimiser (the robot is lent as the call's first object).
#[derive(Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum OptimizerCall {
    Optimize(JointPath, Limits, OptimizerParams),
}

/// Serves an [`Optimizer`].
pub struct OptimizerServer;

impl Serve for OptimizerServer {
    type Target = dyn Optimizer;
    type Request = OptimizerCall;
    fn answer(optimizer: &dyn Optimizer, request: OptimizerCall, args: &[Object]) -> Result<Answer, String> {
        let OptimizerCall::Optimize(path, limits, params) = request;
        let &[robot] = args else { return Err(format!("optimize lends one robot, got {} objects", args.len())) };
        // SAFETY: the robot is lent for this call only; the proxy is dropped before it returns.
        let robot = match RemoteRobot::connect_lent(unsafe { Remote::lent(robot, "host robot".into()) }) {
            Ok(r) => r,
            Err(fault) => return Answer::value(&Err::<Trajectory, PlanError>(fault.into())),
        };
        Answer::value(&optimizer.optimize(&robot, &path, &limits, &params))
    }
}

/// An optimiser on the other side.
pub struct RemoteOptimizer {
    remote: Remote,
}

impl RemoteOptimizer {
    /// Wraps an optimiser object.
    pub fn new(remote: Remote) -> Self {
        Self { remote }
    }
}

impl Optimizer for RemoteOptimizer {
    fn optimize(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        let slot: &dyn RobotModel = robot;
        let request = OptimizerCall::Optimize(path.clone(), limits.clone(), *params);
        // SAFETY: `slot` outlives the call the robot is lent for.
        let lent = unsafe { lend::<RobotServer>(&slot as *const &dyn RobotModel as *const std::ffi::c_void) };
        let (result, _) = self.remote.call_with::<Result<Trajectory, PlanError>>("optimize", &request, &[lent])?;
        let trajectory = result?;
        check_trajectory(robot, path, limits, &trajectory).map_err(|m| PluginFault {
            provider: self.remote.provider().to_string(),
            call: "optimize".into(),
            message: format!("returned a trajectory the host rejects: {m}"),
        })?;
        Ok(trajectory)
    }
}

/// Relative slack on a bound when checking a trajectory from a plugin.
pub const BOUND_SLACK: f64 = 1e-6;

/// Checks a trajectory against the path and limits it was planned for, on
/// the discretisation the SDK defines (eq. 4.15–4.18): b = ṡ² ≥ 0 at the N+1
/// grid points, |q'_j √b_i| ≤ q̇max_j there, and τ = m a + c b̄ + g + v √b̄
/// within the torque bounds at each segment midpoint, with a = (b_{i+1} −
/// b_i)/(2Δs) and b̄ the segment's mean b; each bound gets a relative slack
/// of [`BOUND_SLACK`]. The time stamps must be those of `b`.
pub fn check_trajectory(robot: &dyn RobotModel, path: &JointPath, limits: &Limits, trajectory: &Trajectory) -> Result<(), String> {
    let n = path.n_segments();
    let b = &trajectory.b;
    if b.len() != n + 1 {
        return Err(format!("{} values of b for {n} segments", b.len()));
    }
    if let Some(i) = b.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(format!("b[{i}] = {} (must be finite and ≥ 0)", b[i]));
    }
    if !(trajectory.duration.is_finite() && trajectory.duration > 0.0) {
        return Err(format!("duration {} s", trajectory.duration));
    }
    let t = Trajectory::time_stamps(b);
    let total = t[n];
    if !total.is_finite() {
        return Err("b gives an infinite duration (ṡ = 0 on a whole segment)".into());
    }
    if (total - trajectory.duration).abs() > 1e-9 * total.max(1.0) {
        return Err(format!("duration {} s but b gives {total} s", trajectory.duration));
    }
    if trajectory.t.len() != n + 1 || trajectory.t.iter().zip(&t).any(|(a, b)| !((a - b).abs() <= 1e-9 * total.max(1.0))) {
        return Err("the time stamps t are not those of b".into());
    }
    if !trajectory.energy.is_finite() {
        return Err(format!("energy {}", trajectory.energy));
    }
    if let Some(lb) = trajectory.lower_bound
        && !(lb.is_finite() && lb >= 0.0 && lb <= trajectory.duration * (1.0 + 1e-9))
    {
        return Err(format!("lower bound {lb} s for a duration of {} s", trajectory.duration));
    }
    if let Some(ts) = trajectory.t_star
        && !(ts.is_finite() && ts > 0.0 && ts <= trajectory.duration * (1.0 + 1e-9) && trajectory.lower_bound.is_none_or(|lb| lb <= ts * (1.0 + 1e-9)))
    {
        return Err(format!("T* = {ts} s for a duration of {} s (lower bound {:?})", trajectory.duration, trajectory.lower_bound));
    }
    let ndof = path.ndof();
    for (what, table, rows) in [("q", &trajectory.q, n + 1), ("qd", &trajectory.qd, n + 1), ("qdd", &trajectory.qdd, n), ("tau", &trajectory.tau, n)] {
        // Tables are optional (empty); when given they must fit the path.
        if table.rows() == 0 {
            continue;
        }
        if table.rows() != rows || table.ndof() != ndof || table.as_slice().len() != rows * ndof {
            return Err(format!("{what} is {} × {}, expected {rows} × {ndof}", table.rows(), table.ndof()));
        }
        if let Some((r, j, v)) = table.first_non_finite() {
            return Err(format!("{what}[{r}][{j}] = {v}"));
        }
    }
    if limits.dof() != path.ndof() {
        return Err(format!("{} limits for a {}-joint path", limits.dof(), path.ndof()));
    }
    let slack = |bound: f64| bound.abs() * BOUND_SLACK + 1e-12;
    let fail = |what: Constraint, j: usize, at: String, value: f64, bound: f64| Err(format!("joint {j} {what} {value:.6} exceeds {bound:.6} at {at}"));
    for (i, bi) in b.iter().enumerate() {
        for (j, l) in limits.joints().iter().enumerate() {
            let v = path.dq().row(2 * i)[j] * bi.sqrt();
            if v.abs() > l.velocity_max + slack(l.velocity_max) {
                return fail(Constraint::Velocity, j, format!("grid point {i}"), v, l.velocity_max);
            }
        }
    }
    let ds = 1.0 / n as f64;
    for i in 0..n {
        let row = 2 * i + 1;
        let pd = robot.path_dynamics(path.q().row(row), path.dq().row(row), path.ddq().row(row)).map_err(|e| format!("segment {i}: {e}"))?;
        let (a, bm) = ((b[i + 1] - b[i]) / (2.0 * ds), 0.5 * (b[i] + b[i + 1]));
        for (j, l) in limits.joints().iter().enumerate() {
            let tau = pd.m[j] * a + pd.c[j] * bm + pd.g[j] + pd.v[j] * bm.sqrt();
            if tau > l.torque_max + slack(l.torque_max) {
                return fail(Constraint::Torque, j, format!("segment {i}"), tau, l.torque_max);
            }
            if tau < l.torque_min - slack(l.torque_min) {
                return fail(Constraint::Torque, j, format!("segment {i}"), tau, l.torque_min);
            }
        }
    }
    Ok(())
}
