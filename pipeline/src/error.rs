//! Typed errors of the pipeline: what went wrong and where.

use rpar_sdk::{ExportError, PlanError, RobotError};
use thiserror::Error;

/// Errors of [`resample`](crate::resample) and of reading trajectory files.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ResampleError {
    /// A parameter is out of its domain.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The trajectory itself is malformed.
    #[error("invalid trajectory: {0}")]
    InvalidTrajectory(String),
}

/// Errors of the simulation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A configuration value is out of its domain.
    #[error("invalid simulation parameter {name} = {value}: {reason}")]
    InvalidConfig {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// Gains, reference or limits do not match the robot's joint count.
    #[error("{what} has {got} joints, the robot has {expected}")]
    DofMismatch {
        /// Which input.
        what: &'static str,
        /// The robot's joint count.
        expected: usize,
        /// The input's.
        got: usize,
    },
    /// The robot model failed to evaluate at some time.
    #[error("robot model failed at t = {time:.4} s (step {step}): {source}")]
    Robot {
        /// Control step.
        step: usize,
        /// Time (s).
        time: f64,
        /// The model's error.
        source: RobotError,
    },
    /// The state became NaN or infinite (unstable gains for the period?).
    #[error("simulation diverged at t = {time:.4} s (step {step}), joint {joint}: try smaller gains or a shorter control period")]
    Diverged {
        /// Control step.
        step: usize,
        /// Time (s).
        time: f64,
        /// First non-finite joint.
        joint: usize,
    },
    /// The reference could not be resampled.
    #[error(transparent)]
    Resample(#[from] ResampleError),
}

/// Errors of the tuning loop that stop it altogether (a failed plan or a
/// halted simulation is an attempt's outcome, not an error).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TuningError {
    /// The configuration is unusable.
    #[error("invalid tuning configuration: {0}")]
    InvalidConfig(String),
    /// A simulation failed (not a limit violation: a model error or divergence).
    #[error("κ_τ = {kappa_tau}, try {attempt}: {source}")]
    Sim {
        /// κ_τ of the attempt.
        kappa_tau: f64,
        /// Try index (1-based) at this κ.
        attempt: usize,
        /// The simulation error.
        source: SimError,
    },
    /// The check of a run's executed motion failed (not a violation: the
    /// check itself could not run).
    #[error("κ_τ = {kappa_tau}, try {attempt}: execution check: {message}")]
    Execution {
        /// κ_τ of the attempt.
        kappa_tau: f64,
        /// Try index (1-based) at this κ.
        attempt: usize,
        /// What went wrong.
        message: String,
    },
    /// Planning failed in a way that is not "infeasible at this κ".
    #[error("planning failed: {0}")]
    Plan(#[from] PlanError),
}

/// Errors of the `rpar export` library entry.
#[derive(Debug, Error)]
pub enum ExportCommandError {
    /// The trajectory file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The trajectory file is not valid JSON of a known kind.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file (or `<input>`).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The trajectory does not fit the robot or cannot be resampled.
    #[error("{file}: {source}")]
    Trajectory {
        /// The file.
        file: String,
        /// Why.
        source: ResampleError,
    },
    /// No exporter of that format for this robot.
    #[error("no exporter {format:?} for robot {robot} (available: {available})")]
    UnknownFormat {
        /// The format asked for.
        format: String,
        /// The robot.
        robot: String,
        /// Formats available, comma-separated.
        available: String,
    },
    /// The exporter refused (out of range, unsupported): nothing was written.
    #[error("{format} export: {source}")]
    Export {
        /// The format.
        format: String,
        /// The exporter's error.
        source: ExportError,
    },
}
