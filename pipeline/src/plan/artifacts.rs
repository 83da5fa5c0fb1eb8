//! `rpar plan` end to end: the re-plan, the tuning loop and the κ ladder
//! on one prepared path, and every file of the output folder.

use std::path::Path;

use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
use rpar_sdk::{Registry, RobotModel, Selection, Trajectory};

use crate::tuning::Outcome;
use super::*;

fn write(out_dir: &Path, name: &str, bytes: &[u8], files: &mut Vec<String>) -> Result<(), PlanFailure> {
    let p = out_dir.join(name);
    std::fs::write(&p, bytes).map_err(|source| PlanFailure::Io { path: p.display().to_string(), source })?;
    files.push(name.to_owned());
    Ok(())
}

fn max_ee_speed(robot: &dyn RobotModel, traj: &Trajectory) -> f64 {
    let mut best: f64 = 0.0;
    for k in 0..traj.q.rows().min(traj.qd.rows()) {
        if let Ok(j) = robot.jacobian(traj.q.row(k)) {
            let qd = nalgebra::DVector::from_column_slice(traj.qd.row(k));
            let v = j.rows(0, 3) * qd;
            best = best.max(v.norm());
        }
    }
    best
}

/// The mode's check of the planned motion (the trajectory resampled at the
/// control period, as the simulation tracks it): the planned margins next
/// to the executed ones.
fn planned_motion_check(planner: &Planner, traj: &Trajectory) -> Result<Option<rpar_sdk::mode::MotionCheck>, PlanFailure> {
    let period = planner.sim_config().control_period;
    let reference = crate::resample::resample(traj, period).map_err(|e| stage("check-execution")(&e))?;
    let motion = crate::simulate::execution::motion_of(traj, period, reference.q().clone());
    let check = planner.mode.check_motion(&motion, &planner.context()).map_err(|e| stage("check-execution")(&e))?;
    Ok((check.states > 0).then_some(check))
}

fn table_max(t: &rpar_sdk::JointTable) -> f64 {
    t.iter_rows().flat_map(|r| r.iter()).fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// Runs a task file end to end and writes `report.json`, `joint_path.json`,
/// `trajectory.csv`, the robot's programs and SVG plots into `out_dir`.
/// The task's providers come from `registry` by id. When the path fails the
/// mode's checks, `report.json` (with the checks) is still written and
/// [`PlanFailure::Checks`] names every offending segment.
pub fn run_plan(task_path: &Path, out_dir: &Path, registry: &Registry) -> Result<PlanReport, PlanFailure> {
    run_plan_with(task_path, out_dir, registry, &Selection::default())
}

/// [`run_plan`] with providers chosen over the task's (see
/// [`Planner::from_task_str_with`]).
pub fn run_plan_with(task_path: &Path, out_dir: &Path, registry: &Registry, overrides: &Selection) -> Result<PlanReport, PlanFailure> {
    let planner = Planner::from_task_with(task_path, registry, overrides)?;
    run_planner(&planner, out_dir)
}

/// [`run_plan`] for a prepared planner.
pub fn run_planner(planner: &Planner, out_dir: &Path) -> Result<PlanReport, PlanFailure> {
    std::fs::create_dir_all(out_dir).map_err(|source| PlanFailure::Io { path: out_dir.display().to_string(), source })?;
    let tuning_on = planner.task.sim.tuning.enabled && !planner.task.sim.skip;
    // With the loop on, its attempts are the simulations.
    let r = planner.replan_with(!planner.task.sim.skip && !tuning_on)?;
    let robot = &*planner.robot;
    let mut files = Vec::new();
    let issues = planner.issues(&r);
    let mut report = PlanReport {
        task: planner.task.name.clone(),
        providers: planner.ids.clone(),
        points: r.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
        path_length_m: r.path.arc_length(),
        checks: ChecksReport { passed: issues.is_empty() && r.samples.q.is_some(), samples: r.samples.s.len(), issues: issues.clone() },
        segments: planner.task.plan.segments,
        kappa: (planner.task.plan.kappa_tau, planner.task.plan.kappa_v),
        ..PlanReport::default()
    };
    report.mode_metrics = planner.mode.report_metrics(&planner.context());
    // Path plots (top and side views) are written whatever the checks say.
    let xy: Vec<(f64, f64)> = r.samples.poses.iter().map(|p| (p.translation().x, p.translation().y)).collect();
    let xz: Vec<(f64, f64)> = r.samples.poses.iter().map(|p| (p.translation().x, p.translation().z)).collect();
    let cps_xy: Vec<(f64, f64)> = r.points.iter().map(|p| (p.x, p.y)).collect();
    plots::line_plot(&out_dir.join("path_xy.svg"), "path, top view (m)", "x (m)", "y (m)", &[("path".into(), xy), ("control polygon".into(), cps_xy)])
        .map_err(|e| stage("plot")(&e))?;
    files.push("path_xy.svg".into());
    plots::line_plot(&out_dir.join("path_xz.svg"), "path, side view (m)", "x (m)", "z (m)", &[("path".into(), xz)]).map_err(|e| stage("plot")(&e))?;
    files.push("path_xz.svg".into());
    let Some((jp, traj, sim)) = &r.plan else {
        // Failed checks or no timing at all: report.json still says why.
        report.infeasible = r.infeasible.clone();
        files.push("report.json".into());
        report.files = files;
        let json = serde_json::to_vec_pretty(&report).map_err(|e| stage("report")(&e))?;
        write(out_dir, "report.json", &json, &mut Vec::new())?;
        return Err(match &r.infeasible {
            Some(stretch) => PlanFailure::Infeasible { file: planner.task.name.clone(), stretch: stretch.clone() },
            None => PlanFailure::Checks { issues, report: Box::new(report) },
        });
    };
    report.duration_s = Some(traj.duration);
    report.lower_bound_s = traj.lower_bound;
    report.t_star_s = traj.t_star;
    report.energy = Some(traj.energy);
    report.max_ee_speed_m_s = Some(max_ee_speed(robot, traj));
    report.max_joint_speed = Some(table_max(&traj.qd));
    report.max_abs_torque = Some(table_max(&traj.tau));
    if let Some(sim) = sim {
        report.simulation = Some(sim_summary(sim, planner.task.plan.kappa_tau));
    }
    // §4.5.3: the loop decides which trajectory goes to the program.
    let mut program = traj.clone();
    report.program_kappa_tau = Some(planner.task.plan.kappa_tau);
    // One prepared path for the tuning loop and the κ ladder.
    let context = planner.plan_context();
    let mut prepared = planner.optimizer.prepare(robot, jp, robot.limits()).map_err(|e| stage("optimise")(&e))?;
    let mut tuning = None;
    if tuning_on {
        let t = context.tune_prepared(&mut *prepared, &*planner.mode)?;
        report.tuning = Some(tuning_summary(&t));
        match &t.tuned {
            Some(tuned) => {
                report.simulation = Some(sim_summary(&tuned.report, tuned.kappa_tau));
                program = tuned.trajectory.clone();
                report.program_kappa_tau = Some(tuned.kappa_tau);
            }
            None => {
                report.simulation = t.attempts.iter().rev().find_map(|a| match &a.outcome {
                    Outcome::Halted(h) => Some(halt_summary(h, a.kappa_tau)),
                    _ => None,
                });
            }
        }
        tuning = Some(t);
    }
    report.max_mu = report.simulation.as_ref().map(|s| s.max_mu);
    // The executed motion of the reported simulation, checked like the path.
    let executed = match &tuning {
        Some(t) => t.tuned.as_ref().and_then(|x| x.execution.clone()).or_else(|| t.last_violation.clone()),
        None => r.execution.clone(),
    };
    if let Some(check) = &executed {
        let planned = planned_motion_check(planner, &program)?;
        report.execution = Some(execution_report(check, planned.as_ref(), &r.stamps));
    }
    if planner.task.plan.ladder {
        for (&kt, t) in KAPPA_TAU_LADDER.iter().zip(context.ladder(&mut *prepared, &KAPPA_TAU_LADDER)) {
            let t = t?;
            report.kappa_table.push(KappaRow { kappa_tau: kt, kappa_v: context.task.plan.kappa_v, duration_s: t.duration, lower_bound_s: t.lower_bound, energy: t.energy });
        }
    }
    // Files.
    write(out_dir, "joint_path.json", &serde_json::to_vec(jp).map_err(|e| stage("joint-path")(&e))?, &mut files)?;
    write(out_dir, "trajectory.json", &serde_json::to_vec(traj).map_err(|e| stage("export")(&e))?, &mut files)?;
    let samples = crate::resample::resample(&program, planner.task.plan.period_s).map_err(|e| stage("export")(&e))?;
    let meta = crate::command::ExportMeta {
        kappa_tau: report.program_kappa_tau,
        kappa_v: Some(report.kappa.1),
        date: None,
        allow_placeholder_calibration: planner.task.plan.allow_placeholder_calibration,
    };
    for ex in crate::export::exporters_for(robot) {
        let mut buf = Vec::new();
        let name = if ex.format() == "csv" { "trajectory.csv".to_owned() } else { format!("program.{}", ex.file_extension()) };
        let name = if ex.format() == "json" { "trajectory_sampled.json".to_owned() } else { name };
        match crate::command::export_samples(robot, &samples, ex.format(), &meta, &mut buf) {
            Err(crate::error::ExportCommandError::Export { source: e @ rpar_sdk::ExportError::PlaceholderCalibration { .. }, .. }) => {
                report.programs_skipped.push(format!("{name}: {e}"));
                continue;
            }
            other => other.map_err(|e| stage("export")(&e))?,
        };
        write(out_dir, &name, &buf, &mut files)?;
    }
    // Plots (Fig. 4.6, 4.8).
    let nd = robot.dof();
    let s_grid = &traj.s;
    let s_mid: Vec<f64> = s_grid.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let b: Vec<(f64, f64)> = s_grid.iter().zip(&traj.b).map(|(&s, &b)| (s, b)).collect();
    plots::line_plot(&out_dir.join("b.svg"), "b(s) = ṡ²", "s", "b (1/s²)", &[("b".into(), b)]).map_err(|e| stage("plot")(&e))?;
    let joint_series = |t: &rpar_sdk::JointTable, s: &[f64]| -> Vec<plots::Series> {
        (0..nd).map(|j| (format!("joint {}", j + 1), s.iter().zip(t.iter_rows()).map(|(&s, r)| (s, r[j])).collect())).collect()
    };
    plots::line_plot(&out_dir.join("tau.svg"), "τ(s)", "s", "τ (N·m)", &joint_series(&traj.tau, &s_mid)).map_err(|e| stage("plot")(&e))?;
    plots::line_plot(&out_dir.join("qd.svg"), "q̇(s)", "s", "q̇ (rad/s)", &joint_series(&traj.qd, s_grid)).map_err(|e| stage("plot")(&e))?;
    files.extend(["b.svg", "tau.svg", "qd.svg"].map(String::from));
    files.push("report.json".into());
    report.files = files;
    let json = serde_json::to_vec_pretty(&report).map_err(|e| stage("report")(&e))?;
    write(out_dir, "report.json", &json, &mut Vec::new())?;
    Ok(report)
}
