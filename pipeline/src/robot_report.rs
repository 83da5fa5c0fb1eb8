//! What `rpar robot dynamics` prints, for any [`RobotModel`]: τ, M and the
//! forward dynamics of τ for each input state.

use rpar_sdk::{RobotError, RobotModel};
use serde::{Deserialize, Serialize};

/// One input state of [`dynamics_report`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicsState {
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Joint accelerations.
    pub qdd: Vec<f64>,
}

/// One output row of [`dynamics_report`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicsRow {
    /// τ = RNE(q, q̇, q̈) with gravity and friction.
    pub tau: Vec<f64>,
    /// M(q), row-major.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// Forward dynamics of τ: should reproduce q̈. `None` when M is singular
    /// (massless links): τ and M are still reported, see `qdd_fd_error`.
    pub qdd_fd: Option<Vec<f64>>,
    /// Why forward dynamics cannot run at this state (e.g. which joints move no inertia).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qdd_fd_error: Option<String>,
}

/// Why a dynamics report failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The input is not `[{"q":[…],"qd":[…],"qdd":[…]}, …]`.
    #[error("states JSON, line {line} column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json reported.
        message: String,
    },
    /// The robot rejected state `index`.
    #[error("state {index}: {source}")]
    Robot {
        /// 0-based state index.
        index: usize,
        /// The robot's error.
        source: RobotError,
    },
}

/// Evaluates τ, M and forward dynamics for each state: input
/// `[{"q":[…],"qd":[…],"qdd":[…]}, …]`, output (pretty JSON)
/// `[{"tau":[…], "M":[[…]], "qdd_fd":[…]}, …]`.
pub fn dynamics_report(model: &dyn RobotModel, states_json: &str) -> Result<String, ReportError> {
    let states: Vec<DynamicsState> = serde_json::from_str(states_json).map_err(|e| ReportError::Json {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let rows = dynamics_rows(model, &states)?;
    serde_json::to_string_pretty(&rows).map_err(|e| ReportError::Json { line: 0, column: 0, message: e.to_string() })
}

/// The rows of [`dynamics_report`] as data.
pub fn dynamics_rows(model: &dyn RobotModel, states: &[DynamicsState]) -> Result<Vec<DynamicsRow>, ReportError> {
    states
        .iter()
        .enumerate()
        .map(|(index, s)| {
            let wrap = |source| ReportError::Robot { index, source };
            let tau = model.inverse_dynamics(&s.q, &s.qd, &s.qdd).map_err(wrap)?;
            let m = model.mass_matrix(&s.q).map_err(wrap)?;
            // A singular M (massless links) only rules out forward dynamics.
            let (qdd_fd, qdd_fd_error) = match model.forward_dynamics(&s.q, &s.qd, tau.as_slice()) {
                Ok(qdd) => (Some(qdd.iter().copied().collect()), None),
                Err(e @ rpar_sdk::RobotError::SingularMassMatrix { .. }) => (None, Some(e.to_string())),
                Err(e) => return Err(wrap(e)),
            };
            Ok(DynamicsRow {
                tau: tau.iter().copied().collect(),
                m: (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect(),
                qdd_fd,
                qdd_fd_error,
            })
        })
        .collect()
}
