//! The [`Optimizer`] plugin kind: joint path → time-optimal trajectory.

use serde::{Deserialize, Serialize};

use crate::error::PlanError;
use crate::limits::Limits;
use crate::path::JointPath;
use crate::robot::RobotModel;
use crate::trajectory::Trajectory;

/// The thesis' κ ladder for the torque barrier (§4.4.4.1).
pub const KAPPA_TAU_LADDER: [f64; 5] = [0.01, 0.04, 0.158, 0.631, 2.51];
/// The κ ladder for the velocity barrier.
pub const KAPPA_V_LADDER: [f64; 4] = [0.04, 0.158, 0.631, 2.51];

/// Parameters of one optimisation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizerParams {
    /// Weight of the torque barrier κ_τ (eq. 4.24).
    pub kappa_tau: f64,
    /// Weight of the velocity barrier κ_v.
    pub kappa_v: f64,
    /// b_0 = ṡ² at s = 0 (0: start at rest).
    pub b_start: f64,
    /// b_N = ṡ² at s = 1 (0: stop at rest).
    pub b_end: f64,
    /// Iteration cap.
    pub max_iterations: u32,
    /// Convergence tolerance on the gradient norm.
    pub tolerance: f64,
}

impl Default for OptimizerParams {
    fn default() -> Self {
        Self {
            kappa_tau: 0.631,
            kappa_v: 2.51,
            b_start: 0.0,
            b_end: 0.0,
            max_iterations: 200,
            tolerance: 1e-9,
        }
    }
}

/// Finds a time parameterisation of a joint path within the robot's limits.
///
/// The optimiser is a manager created once per robot model by the registry;
/// each call is an independent request (MoveIt's planning-context pattern),
/// so one instance may serve several paths.
///
/// ```
/// use rpar_sdk::prelude::*;
///
/// /// Moves at constant ṡ = 1 whatever the limits (not an optimiser anyone should use).
/// struct Constant;
/// impl Optimizer for Constant {
///     fn optimize(&self, _robot: &dyn RobotModel, path: &JointPath, _limits: &Limits,
///                 _params: &OptimizerParams) -> Result<Trajectory, PlanError> {
///         let b = vec![1.0; path.n_segments() + 1];
///         let t = Trajectory::time_stamps(&b);
///         Ok(Trajectory { duration: *t.last().unwrap(), b, t, ..Default::default() })
///     }
/// }
/// # let _ = Constant;
/// ```
pub trait Optimizer: Send + Sync {
    /// Optimises one path. `limits` may be tighter than the robot's own.
    fn optimize(
        &self,
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        params: &OptimizerParams,
    ) -> Result<Trajectory, PlanError>;

    /// [`optimize`](Self::optimize) with a hint: `previous_b`, the profile
    /// b = ṡ² ([`Trajectory::b`]) of an earlier solve on a nearby path with
    /// the same number of segments (before one control-point edit). An
    /// optimiser may start from it; where `optimize` succeeds, the result
    /// must be the one it gives, to the optimiser's own tolerance, whatever
    /// the hint (another grid, infeasible, garbage), and a hint must never
    /// turn a success into an error. Default: the hint is ignored.
    fn optimize_warm(
        &self,
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        params: &OptimizerParams,
        previous_b: &[f64],
    ) -> Result<Trajectory, PlanError> {
        let _ = previous_b;
        self.optimize(robot, path, limits, params)
    }

    /// [`optimize_warm`](Self::optimize_warm) (with `previous_b`) or
    /// [`optimize`](Self::optimize) (without) that also runs `alongside` on
    /// the trajectory as soon as its timing is known, while the optimiser
    /// finishes what the timing does not depend on: a host simulates the
    /// trajectory during that time. `alongside` runs once when the
    /// optimisation succeeds (before this returns, possibly on another
    /// thread, and possibly on a trajectory whose
    /// [`t_star`](Trajectory::t_star) is not set yet), never when it fails.
    /// Default: optimise, then call it.
    fn optimize_alongside(
        &self,
        robot: &dyn RobotModel,
        path: &JointPath,
        limits: &Limits,
        params: &OptimizerParams,
        previous_b: Option<&[f64]>,
        alongside: &(dyn Fn(&Trajectory) + Sync),
    ) -> Result<Trajectory, PlanError> {
        let traj = match previous_b {
            Some(b) => self.optimize_warm(robot, path, limits, params, b)?,
            None => self.optimize(robot, path, limits, params)?,
        };
        alongside(&traj);
        Ok(traj)
    }

    /// Prepares one path for many solves (MoveIt's manager / planning-context
    /// split): everything that does not depend on [`OptimizerParams`] — the
    /// path dynamics along the path (eq. 4.15–4.18), feasibility, a start —
    /// is evaluated once, so a κ ladder or the §4.5.3 tuning loop does not
    /// repeat it per κ. Default: a context that calls
    /// [`optimize`](Self::optimize) on every solve.
    fn prepare<'a>(
        &'a self,
        robot: &'a dyn RobotModel,
        path: &'a JointPath,
        limits: &'a Limits,
    ) -> Result<Box<dyn OptimizerContext + 'a>, PlanError> {
        Ok(Box::new(Unprepared { optimizer: self, robot, path, limits }))
    }
}

/// One path prepared by [`Optimizer::prepare`]; each
/// [`solve`](Self::solve) is one request with its own parameters and must
/// give what [`Optimizer::optimize`] gives for them.
pub trait OptimizerContext {
    /// The trajectory for `params`.
    fn solve(&mut self, params: &OptimizerParams) -> Result<Trajectory, PlanError>;
}

/// The default context: nothing is prepared.
struct Unprepared<'a, O: ?Sized> {
    optimizer: &'a O,
    robot: &'a dyn RobotModel,
    path: &'a JointPath,
    limits: &'a Limits,
}

impl<O: Optimizer + ?Sized> OptimizerContext for Unprepared<'_, O> {
    fn solve(&mut self, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        self.optimizer.optimize(self.robot, self.path, self.limits, params)
    }
}
