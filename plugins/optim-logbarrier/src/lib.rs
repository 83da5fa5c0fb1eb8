//! # rpar-optim-logbarrier
//!
//! Time-optimal path parameterisation for rpar (thesis §4.4.4, Appendix B):
//!
//! * `optimizer/log-barrier` ([`LogBarrierOptimizer`]): the log-barrier
//!   formulation of eq. 4.24 / B.1 on the midpoint discretisation
//!   ([`barrier`]), solved by Newton's method with the tridiagonal Hessian
//!   (eq. B.5–B.10, [`newton`], [`tridiagonal`]) from a strictly feasible
//!   start built by reachability ([`start`], [`chain`], [`lp2`]), with a
//!   **certified lower bound** from the duality gap ([`gap`]), the κ ladder
//!   and "smallest κ with duration ≥ T" ([`ladder`]);
//! * `optimizer/reachability` ([`ReachabilityOptimizer`]): TOPP-RA on
//!   the grid-point formulation with a certified lower bound ([`reachability`]; do not compare it with
//!   the midpoint formulation);
//! * [`output`] (Table B-2), [`resample`] (uniform time step) and [`pathgen`]
//!   (a [`JointPath`](rpar_sdk::JointPath) from closures). `rpar topp`'s
//!   report is the host's (`rpar_pipeline::topp`), for any optimiser.
//!
//! ```
//! use rpar_optim_logbarrier::OptimLogBarrierPlugin;
//! use rpar_sdk::prelude::*;
//! use rpar_sdk::registry::OptimizerKind;
//!
//! let mut registry = Registry::new();
//! registry.add_plugin(&OptimLogBarrierPlugin).unwrap();
//! let opt = registry.create::<OptimizerKind>("optimizer/log-barrier", &ProviderConfig::default());
//! assert!(opt.is_ok());
//! ```

pub mod barrier;
pub mod chain;
pub mod coefficients;
pub mod exact;
pub mod gap;
pub mod ladder;
pub mod lp2;
pub mod newton;
pub mod output;
pub mod pathgen;
pub mod primal_dual;
pub mod reachability;
pub mod resample;
pub mod solve;
pub mod start;
pub mod tridiagonal;

pub use ladder::{LadderEntry, smallest_kappa_for_duration, solve_ladder};
pub use pathgen::joint_path_from_fns;
pub use reachability::ReachabilityOptimizer;
pub use resample::{Resampled, resample};
pub use solve::{Prepared, Solution};

use rpar_sdk::registry::OptimizerKind;
use rpar_sdk::{
    JointPath, Limits, Optimizer, OptimizerContext, OptimizerParams, PlanError, ProviderConfig, ProviderError,
    ProviderInfo, Registry, RegistryError, RobotModel, RparPlugin, Trajectory,
};

/// The log-barrier provider (eq. 4.24 / B.1). Stateless; κ comes from
/// [`OptimizerParams`].
#[derive(Clone, Copy, Debug, Default)]
pub struct LogBarrierOptimizer;

impl Optimizer for LogBarrierOptimizer {
    fn optimize(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        solve::optimize(robot, path, limits, params)
    }

    /// Newton starts at the final κ directly from `previous_b`: as it is when
    /// it is strictly feasible for the new problem (no feasibility pass),
    /// else pulled into the interior from the feasible start
    /// (`solve::warm_start`); a hint that does not fit, or a warm solve that
    /// fails, gives the cold solve.
    fn optimize_warm(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams, previous_b: &[f64]) -> Result<Trajectory, PlanError> {
        solve::optimize_warm(robot, path, limits, params, previous_b)
    }

    /// T* (the exact optimum's primal–dual solve) needs only the solved b,
    /// so `alongside` runs on a second thread next to it.
    fn optimize_alongside(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, params: &OptimizerParams, previous_b: Option<&[f64]>, alongside: &(dyn Fn(&Trajectory) + Sync)) -> Result<Trajectory, PlanError> {
        solve::optimize_alongside(robot, path, limits, params, previous_b, alongside)
    }

    /// A context that evaluates the path coefficients and the feasible start
    /// ([`Prepared`]) on its first solve and reuses them for every later
    /// solve with the same end velocities (b_start, b_end).
    fn prepare<'a>(&'a self, robot: &'a dyn RobotModel, path: &'a JointPath, limits: &'a Limits) -> Result<Box<dyn OptimizerContext + 'a>, PlanError> {
        Ok(Box::new(LogBarrierContext { robot, path, limits, prepared: None }))
    }
}

/// [`LogBarrierOptimizer::prepare`]'s context: one path, many κ.
struct LogBarrierContext<'a> {
    robot: &'a dyn RobotModel,
    path: &'a JointPath,
    limits: &'a Limits,
    /// The prepared problem and the (b_start, b_end) it was built for.
    prepared: Option<((f64, f64), Prepared)>,
}

impl OptimizerContext for LogBarrierContext<'_> {
    fn solve(&mut self, params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        coefficients::validate_params(params)?;
        let ends = (params.b_start, params.b_end);
        let prep = match &mut self.prepared {
            Some((e, prep)) if *e == ends => prep,
            slot => &mut slot.insert((ends, Prepared::new(self.robot, self.path, self.limits, ends.0, ends.1)?)).1,
        };
        solve::solve(prep, self.path, params).map(|(t, _)| t)
    }
}

/// The plugin door: registers `optimizer/log-barrier` (first, so the default
/// optimiser) and `optimizer/reachability`. Neither takes configuration keys.
#[derive(Clone, Copy, Debug, Default)]
pub struct OptimLogBarrierPlugin;

impl RparPlugin for OptimLogBarrierPlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        let info = ProviderInfo::builtin(
            "optimizer/log-barrier",
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "log-barrier time-optimal parameterisation (eq. 4.24/B.1), Newton with tridiagonal Hessian, certified gap",
        )?;
        registry.register::<OptimizerKind>(info, |_: &ProviderConfig| -> Result<Box<dyn Optimizer>, ProviderError> {
            Ok(Box::new(LogBarrierOptimizer))
        })?;
        let info = ProviderInfo::builtin(
            "optimizer/reachability",
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "bang-bang TOPP by reachability analysis (TOPP-RA), grid-point formulation, certified bound",
        )?;
        registry.register::<OptimizerKind>(info, |_: &ProviderConfig| -> Result<Box<dyn Optimizer>, ProviderError> {
            Ok(Box::new(ReachabilityOptimizer))
        })?;
        Ok(())
    }
}
