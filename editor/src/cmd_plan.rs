//! `rpar plan TASK.ron --out DIR` and `rpar export`: the headless pipeline.

use std::path::PathBuf;

use clap::Args;
use rpar_pipeline::{ExportMeta, export_file};
use rpar_sdk::{ProviderKind, Registry};

/// Options of `rpar plan`.
#[derive(Args, Debug, Clone)]
pub struct PlanArgs {
    /// The task file (RON).
    pub task: PathBuf,
    /// Output folder: report.json, joint path, trajectory CSV, programs, SVG plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Use this provider instead of the task's (repeatable), e.g. `--use interp/natural-cubic`.
    #[arg(long = "use", value_name = "KIND/ID")]
    pub providers: Vec<String>,
    /// Option of a provider, `KIND:KEY=VALUE` (repeatable), e.g. `--option robot:path=robot.urdf`.
    #[arg(long = "option", value_name = "KIND:KEY=VALUE")]
    pub options: Vec<String>,
    /// Also write programs whose controller calibration is a shipped
    /// placeholder (the task's `plan.allow_placeholder_calibration`).
    #[arg(long)]
    pub allow_placeholder_calibration: bool,
}

/// The providers `--use` and `--option` choose over the task's.
fn overrides(args: &PlanArgs, registry: &Registry) -> Result<rpar_sdk::Selection, String> {
    use rpar_sdk::registry::{InterpolatorKind, Kind, ModeKind, OptimizerKind, RobotKind};
    let mut sel = rpar_sdk::Selection::default();
    for spec in &args.providers {
        let id = rpar_sdk::ProviderId::parse(spec).map_err(|e| format!("--use {spec:?}: {e}"))?;
        if registry.info(id.as_str()).is_none() {
            let known: Vec<&str> = registry.providers(id.kind()).map(|i| i.id.as_str()).collect();
            return Err(format!("--use {spec:?}: no such {} provider (known: {})", id.kind(), known.join(", ")));
        }
        sel = sel.select(id.as_str(), rpar_sdk::ProviderConfig::default()).map_err(|e| e.to_string())?;
    }
    for o in &args.options {
        if o.split_once(':').is_none_or(|(k, _)| ProviderKind::from_prefix(k).is_none()) {
            return Err(format!("--option {o:?}: expected KIND:KEY=VALUE (KIND: robot, mode, interp, optimizer)"));
        }
    }
    for kind in [RobotKind::KIND, ModeKind::KIND, InterpolatorKind::KIND, OptimizerKind::KIND] {
        let cfg = crate::resolve::options_for(&args.options, kind, ProviderKind::Tracker)?;
        if cfg.options.is_empty() {
            continue;
        }
        match sel.providers.get_mut(&kind) {
            Some(chosen) => chosen.config.options.extend(cfg.options),
            None => return Err(format!("--option {kind}:…: name the {kind} provider with --use {kind}/ID too")),
        }
    }
    Ok(sel)
}

/// Runs `rpar plan`: the report's summary on success (files are in `--out`),
/// or what failed. A failed check still writes `report.json`.
pub fn run_plan_command(args: &PlanArgs, registry: &Registry) -> Result<String, String> {
    let mut planner = rpar_pipeline::plan::Planner::from_task_with(&args.task, registry, &overrides(args, registry)?).map_err(|e| e.to_string())?;
    planner.task.plan.allow_placeholder_calibration |= args.allow_placeholder_calibration;
    let report = rpar_pipeline::plan::run_planner(&planner, &args.out).map_err(|e| e.to_string())?;
    let mut text = format!(
        "{}: checks {}, duration {}, time-optimal {}, lower bound {}, energy {}",
        report.task,
        if report.checks.passed { "passed" } else { "FAILED" },
        report.duration_s.map_or("-".into(), |d| format!("{d:.4} s")),
        report.t_star_s.map_or("-".into(), |d| format!("{d:.4} s")),
        report.lower_bound_s.map_or("-".into(), |d| format!("{d:.4} s")),
        report.energy.map_or("-".into(), |e| format!("{e:.4}")),
    );
    if let Some(mu) = report.max_mu {
        text += &format!(", max m_u {mu:.3}");
    }
    if let Some(t) = &report.tuning {
        text += &format!("\ntuning: {}", t.result);
    }
    if let Some(e) = &report.execution {
        text += &format!("\nexecution: {}", e.summary);
    }
    for skipped in &report.programs_skipped {
        text += &format!("\nnot written: {skipped}");
    }
    text += &format!("\nwritten to {}", args.out.display());
    Ok(text)
}

/// Options of `rpar export`.
#[derive(Args, Debug, Clone)]
pub struct ExportArgs {
    /// Robot: a provider id or name (`scorbot-er7`), or a `robot.ron`/`.urdf` path.
    #[arg(long)]
    pub robot: String,
    /// Option of the robot provider, `KEY=VALUE` (repeatable).
    #[arg(long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Trajectory file: the optimiser's trajectory JSON or a time-sampled JSON.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Program format: acl, csv, json, urscript, krl, rapid.
    #[arg(long)]
    pub format: String,
    /// Sample period of the program (s); 0.01 is the ACL controller tick.
    #[arg(long, default_value_t = 0.01)]
    pub period: f64,
    /// κ_τ of the plan, for the header.
    #[arg(long)]
    pub kappa_tau: Option<f64>,
    /// κ_v of the plan, for the header.
    #[arg(long)]
    pub kappa_v: Option<f64>,
    /// Output file; nothing is written when any check fails.
    #[arg(long)]
    pub out: PathBuf,
    /// Write the program even when the robot's controller calibration is a
    /// shipped placeholder (the program then must not run on a robot).
    #[arg(long)]
    pub allow_placeholder_calibration: bool,
}

/// Runs `rpar export`.
pub fn run_export_command(args: &ExportArgs, registry: &Registry) -> Result<String, String> {
    if !(args.period.is_finite() && args.period > 0.0) {
        return Err(format!("--period must be a positive time step, got {}", args.period));
    }
    let config = crate::resolve::options_for(&args.options, ProviderKind::Robot, ProviderKind::Robot)?;
    let robot = crate::resolve::robot(registry, &args.robot, config)?;
    let meta = ExportMeta {
        kappa_tau: args.kappa_tau,
        kappa_v: args.kappa_v,
        date: None,
        allow_placeholder_calibration: args.allow_placeholder_calibration,
    };
    let s = export_file(&*robot, &args.trajectory, &args.format, args.period, &meta, &args.out)
        .map_err(|e| e.to_string())?;
    Ok(format!(
        "{}: {} samples every {} s ({:.3} s), {} bytes written to {}",
        s.format,
        s.samples,
        s.period,
        s.duration,
        s.bytes,
        args.out.display()
    ))
}
