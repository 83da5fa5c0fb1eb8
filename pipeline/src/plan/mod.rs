//! `rpar plan`: the headless pick-and-place / path-following pipeline.
//!
//! task file → registry providers → mode section + replayed probe events →
//! [`path_request`](rpar_sdk::InteractionMode::path_request) → interpolator
//! fit → arc-length rows (eq. 5.4) → the mode's
//! [`sample_path`](rpar_sdk::InteractionMode::sample_path) (poses, IK on one
//! branch, checks) → [`JointPath`] → optimiser (κ ladder) → simulation
//! ([`crate::simulate`]) → export ([`crate::export`]) → `report.json`, files
//! and SVG plots. The pipeline knows no mode: everything mode-specific goes
//! through the SDK seam (see `pipeline/README.md`, "Task files and the mode seam").

pub mod artifacts;
pub mod context;
pub mod failure;
pub mod jointpath;
pub mod planner;
pub mod plots;
pub mod report;
pub mod task;

use std::path::{Path, PathBuf};

pub use artifacts::{run_plan, run_plan_with, run_planner};
pub use context::{InfeasibleStretch, PlanContext, Replan, TaskSettings};
pub use failure::PlanFailure;
pub use planner::{Planner, task_cell_path};
pub use report::{AttemptReport, ChecksReport, ExecutionIssueReport, ExecutionReport, HaltReport, IssueReport, KappaRow, PlanReport, SimSummary, TuningSummary, reason_text};

pub(crate) use context::segment_of;
pub(crate) use failure::stage;
pub(crate) use report::{execution_report, halt_summary, sim_summary, tuning_summary};

/// Where the repository's `assets/` folder is, as seen from this crate.
pub fn repo_assets_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}
