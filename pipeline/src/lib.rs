//! # rpar-pipeline
//!
//! The headless pipeline after planning, shared by the editor and
//! `rpar plan` / `rpar export` (thesis §4.5, §5.3.6, §6.3.4, §6.4.4):
//!
//! * [`simulate`]: a discrete PD (optionally with gravity / friction
//!   feed-forward, or computed torque) on the robot's forward dynamics, RK4
//!   or semi-implicit Euler at a sub-step of the control period (default
//!   10 ms), torque saturation, per-step q, q̇, τ, joint and Cartesian
//!   tracking error and m_u (eq. 4.26, 5.8), halt when m_u > 1;
//! * [`tuning`]: the §4.5.3 loop — adjust gains up to k times, then re-plan
//!   with the next larger κ through the SDK [`Optimizer`](rpar_sdk::Optimizer);
//! * [`resample`]: uniform-time samples of an optimised trajectory;
//! * [`export`]: generic CSV and JSON exporters (robot languages come from
//!   the robot plugin's [`exporters`](rpar_sdk::RobotModel::exporters));
//! * [`command`]: the library entry of `rpar export`;
//! * [`plan`]: `rpar plan` and the editor's re-plan ([`plan::PlanContext`]);
//! * [`session`]: editing sessions (task file + accepted events), atomic
//!   save, autosave.
//!
//! SI units throughout; millimetres only in fields and functions named `_mm`.

pub mod command;
pub mod error;
pub mod export;
pub mod journal;
pub mod plan;
pub mod progress;
pub mod resample;
pub mod robot_report;
pub mod topp;
pub mod session;
pub mod simulate;
pub mod tuning;

pub use command::{ExportMeta, ExportSummary, export_file, export_samples, load_trajectory};
pub use error::{ExportCommandError, ResampleError, SimError, TuningError};
pub use progress::{Progress, ProgressState};
pub use resample::{TimeSampled, resample};
pub use simulate::{ControlLaw, Gains, Integrator, SimConfig, SimReport, simulate, simulate_trajectory};
pub use tuning::{Attempt, Outcome, TuningConfig, TuningReport, tune, tune_prepared};
