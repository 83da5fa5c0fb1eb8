//! `rpar topp`: time-optimal parameterisation of a joint path file, with
//! any robot and optimiser of the registry.

use std::path::PathBuf;

use clap::Args;
use rpar_pipeline::topp::{ToppRequest, topp_reports};
use rpar_sdk::{JointPath, OptimizerParams, ProviderKind, Registry};

/// Options of `rpar topp`.
#[derive(Args, Debug, Clone)]
pub struct ToppArgs {
    /// Robot: a provider id or name (`scorbot-er7`), or a `robot.ron`/`.urdf` path.
    #[arg(long)]
    pub robot: String,
    /// Joint path file `{"ndof", "N", "s", "q", "dq", "ddq"}` (2N+1 rows).
    #[arg(long)]
    pub path: PathBuf,
    /// Torque-barrier weight κ_τ.
    #[arg(long, default_value_t = OptimizerParams::default().kappa_tau)]
    pub kappa_tau: f64,
    /// Velocity-barrier weight κ_v.
    #[arg(long, default_value_t = OptimizerParams::default().kappa_v)]
    pub kappa_v: f64,
    /// Solve every pair of the thesis' κ ladders (κ_τ × κ_v, 20 solves on one prepared path).
    #[arg(long)]
    pub ladder: bool,
    /// Optimiser: a provider id or name (`log-barrier`, `reachability`, …); default: the registry's default.
    #[arg(long)]
    pub optimizer: Option<String>,
    /// Also resample q, q̇, q̈, τ at this time step (s).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Print the full JSON report instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Also time K further whole calls (coefficients and solve) in this process: median and minimum µs.
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub repeat: u32,
    /// Provider option, `[robot:|optimizer:]KEY=VALUE` (repeatable; unprefixed: the optimiser).
    #[arg(long = "option", value_name = "[KIND:]KEY=VALUE")]
    pub options: Vec<String>,
}

/// Runs `rpar topp`; the text to print, or a message.
pub fn run(args: &ToppArgs, registry: &Registry) -> Result<String, String> {
    use crate::resolve::{optimizer, options_for, robot};
    let robot = robot(registry, &args.robot, options_for(&args.options, ProviderKind::Robot, ProviderKind::Optimizer)?)?;
    let (opt_id, opt) = optimizer(registry, args.optimizer.as_deref(), &options_for(&args.options, ProviderKind::Optimizer, ProviderKind::Optimizer)?)?;
    let text = std::fs::read_to_string(&args.path).map_err(|e| format!("{}: {e}", args.path.display()))?;
    let path: JointPath = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", args.path.display()))?;
    if let Some(dt) = args.dt.filter(|dt| !(dt.is_finite() && *dt > 0.0)) {
        return Err(format!("--dt must be a positive time step, got {dt}"));
    }
    let request = ToppRequest {
        ladder: args.ladder,
        params: OptimizerParams {
            kappa_tau: args.kappa_tau,
            kappa_v: args.kappa_v,
            ..OptimizerParams::default()
        },
        dt: args.dt,
        repeat: args.repeat as usize,
    };
    let reports = topp_reports(&*robot, &*opt, opt_id.as_str(), &path, robot.limits(), &request).map_err(|e| e.to_string())?;
    if args.json {
        let value = if args.ladder { serde_json::to_string_pretty(&reports) } else { serde_json::to_string_pretty(&reports.first()) };
        return value.map_err(|e| e.to_string());
    }
    let mut out = String::from("optimizer                kappa_tau kappa_v   duration_s  t_star_s     vs_T*_%  lower_bound_s  gap_%    energy   iterations  solve_us");
    if args.repeat > 0 {
        out += &format!("  median_us  min_us (of {} calls)", args.repeat);
    }
    out.push('\n');
    for r in &reports {
        let (lb, gap) = match r.lower_bound {
            Some(lb) if lb > 0.0 => (format!("{lb:.6}"), format!("{:.4}", 100.0 * (r.duration - lb) / lb)),
            _ => ("-".into(), "-".into()),
        };
        let (ts, vs) = match (r.t_star, r.gap_to_t_star) {
            (Some(ts), Some(g)) => (format!("{ts:.6}"), format!("{:.4}", 100.0 * g)),
            _ => ("-".into(), "-".into()),
        };
        out += &format!(
            "{:<24} {:<9} {:<9} {:<11.6} {:<12} {:<8} {:<14} {:<8} {:<8.4} {:<11} {:<8.0}",
            r.optimizer, r.kappa_tau, r.kappa_v, r.duration, ts, vs, lb, gap, r.energy, r.iterations, r.solve_us
        );
        if let Some(t) = r.repeat {
            out += &format!("  {:<9.1}  {:.1}", t.median_us, t.min_us);
        }
        out.push('\n');
    }
    Ok(out.trim_end().to_owned())
}
