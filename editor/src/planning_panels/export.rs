//! The export dialog (§6.3.4, §6.4.4): resample the current trajectory at
//! the controller cycle and write the robot's program (ACL, URScript, KRL,
//! RAPID from the robot plugin) or the generic CSV / JSON — the same
//! functions `rpar plan` and `rpar export` use.

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use rpar_pipeline::export::exporters_for;
use rpar_pipeline::{ExportMeta, export_samples, resample};
use rpar_sdk::RobotModel;

use super::{ShownPlan, shown_plan};
use crate::providers::Providers;
use crate::replan::{PlanOutcome, PlanState};
use crate::session::EditorSession;

/// More samples than this is surely a mistyped period.
pub const MAX_SAMPLES: f64 = 1e7;

/// What an export wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportReport {
    /// The file.
    pub path: PathBuf,
    /// The format.
    pub format: String,
    /// Samples written.
    pub samples: usize,
    /// Sample period (s).
    pub period: f64,
    /// Duration (s).
    pub duration: f64,
    /// Bytes written.
    pub bytes: usize,
}

impl std::fmt::Display for ExportReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "wrote {} ({}, {} samples every {} s, T = {:.3} s, {} bytes)",
            self.path.display(),
            self.format,
            self.samples,
            self.period,
            self.duration,
            self.bytes
        )
    }
}

/// Resamples the trajectory of `outcome` every `period` seconds and writes
/// it as a `format` program for `robot` to `path`. The program is built in
/// memory first: when anything fails, no file is written.
pub fn export_current(
    outcome: &PlanOutcome,
    robot: &dyn RobotModel,
    format: &str,
    path: &Path,
    period: f64,
    meta: &ExportMeta,
) -> Result<ExportReport, String> {
    let traj = outcome.trajectory().ok_or("there is no trajectory to export: plan a path that passes its checks first")?;
    if !(period.is_finite() && period > 0.0) {
        return Err(format!("the sample period must be a positive number of seconds (got {period})"));
    }
    if traj.duration / period > MAX_SAMPLES {
        return Err(format!("a period of {period} s gives more than {MAX_SAMPLES:e} samples for T = {:.3} s", traj.duration));
    }
    if path.as_os_str().is_empty() {
        return Err("type the output file's path".into());
    }
    if path.is_dir() {
        return Err(format!("{} is a folder: add a file name", path.display()));
    }
    let samples = resample(traj, period).map_err(|e| format!("resampling: {e}"))?;
    let mut buf = Vec::new();
    let summary = export_samples(robot, &samples, format, meta, &mut buf).map_err(|e| e.to_string())?;
    std::fs::write(path, &buf).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(ExportReport {
        path: path.to_owned(),
        format: summary.format,
        samples: summary.samples,
        period: summary.period,
        duration: summary.duration,
        bytes: summary.bytes,
    })
}

/// The dialog's state.
#[derive(Resource, Debug, Default)]
pub struct ExportPanel {
    /// Chosen format (empty: the robot's first).
    pub format: String,
    /// Output file.
    pub path: String,
    /// Sample period (s); `None`: the plan's period.
    pub period: Option<f64>,
    /// The last export's result.
    pub last: Option<Result<String, String>>,
    /// Write programs with a placeholder controller calibration (unchecked by default).
    pub allow_placeholder_calibration: bool,
}

/// `path` with its extension replaced by `ext` (keeps the folder and stem).
fn with_extension(path: &str, ext: &str) -> String {
    if path.trim().is_empty() {
        return format!("program.{ext}");
    }
    Path::new(path).with_extension(ext).display().to_string()
}

/// The export window.
pub fn export_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut panel: ResMut<ExportPanel>,
    es: Res<EditorSession>,
    state: Res<PlanState>,
    providers: Res<Providers>,
    study: Option<Res<crate::study::StudyRun>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    dock.section(ctx, "Export", |ui| export_contents(ui, &mut panel, &es, &state, providers.robot(), study.as_deref()));
    Ok(())
}

/// The export panel's contents (drawn by [`export_panel`]; tested alone).
pub(crate) fn export_contents(
    ui: &mut egui::Ui,
    panel: &mut ExportPanel,
    es: &EditorSession,
    state: &PlanState,
    robot: Option<std::sync::Arc<dyn rpar_sdk::RobotModel>>,
    study: Option<&crate::study::StudyRun>,
) {
    let Some(robot) = robot else {
        ui.weak("no robot model active");
        return;
    };
    let exporters = exporters_for(robot.as_ref());
    let formats: Vec<(String, String)> = exporters.iter().map(|e| (e.format().to_owned(), e.file_extension().to_owned())).collect();
    if !formats.iter().any(|(f, _)| *f == panel.format)
        && let Some((f, ext)) = formats.first()
    {
        panel.format = f.clone();
        panel.path = with_extension(&panel.path, ext);
    }
    let plan_period = es.session.as_ref().map(|s| s.task.plan.period_s).unwrap_or(rpar_pipeline::simulate::DEFAULT_CONTROL_PERIOD);
    let mut period = panel.period.unwrap_or(plan_period);
    egui::Grid::new("export-grid").show(ui, |ui| {
        ui.label("format");
        let before = panel.format.clone();
        egui::ComboBox::from_id_salt("export-format").selected_text(&panel.format).show_ui(ui, |ui| {
            for (f, ext) in &formats {
                ui.selectable_value(&mut panel.format, f.clone(), format!("{f} (.{ext})"));
            }
        });
        if panel.format != before
            && let Some((_, ext)) = formats.iter().find(|(f, _)| *f == panel.format)
        {
            panel.path = with_extension(&panel.path, ext);
        }
        ui.end_row();
        ui.label("file");
        ui.add(egui::TextEdit::singleline(&mut panel.path).desired_width(260.0));
        ui.end_row();
        ui.label("period (s)");
        if ui.add(egui::DragValue::new(&mut period).speed(0.001).range(1e-4..=1.0).max_decimals(4)).changed() {
            panel.period = Some(period);
        }
        ui.end_row();
    });
    ui.checkbox(&mut panel.allow_placeholder_calibration, "allow a placeholder controller calibration")
        .on_hover_text("write the program even when the robot's calibration (e.g. the ACL encoder counts) is still the shipped placeholder: such a program must not run on a real robot");
    let shown = shown_plan(state);
    let current = match shown {
        ShownPlan::Current(o) if o.trajectory().is_some() => Some(o),
        _ => None,
    };
    if current.is_none() {
        ui.weak(if shown.is_stale() { "wait for the re-plan: only the current trajectory is exported" } else { "no current trajectory to export" });
    }
    if ui.add_enabled(current.is_some(), egui::Button::new("Export")).clicked()
        && let Some(o) = current
    {
        // A user-study profile may refuse exporting (logged either way).
        if let Some(Err(why)) = study.as_ref().map(|s| s.request(rpar_study::Operation::Export)) {
            panel.last = Some(Err(why));
        } else {
            let meta = ExportMeta {
                kappa_tau: es.session.as_ref().map(|s| s.task.plan.kappa_tau),
                kappa_v: es.session.as_ref().map(|s| s.task.plan.kappa_v),
                date: None,
                allow_placeholder_calibration: panel.allow_placeholder_calibration,
            };
            let path = PathBuf::from(panel.path.trim());
            panel.last = Some(export_current(o, robot.as_ref(), &panel.format, &path, period, &meta).map(|r| r.to_string()));
        }
    }
    match &panel.last {
        Some(Ok(m)) => {
            ui.colored_label(egui::Color32::LIGHT_GREEN, m);
        }
        Some(Err(e)) => {
            ui.colored_label(egui::Color32::LIGHT_RED, format!("not exported: {e}"));
        }
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning_panels::tests::planned_outcome;

    #[test]
    fn export_current_writes_the_program_and_reports_it() {
        let (robot, o) = planned_outcome("case1-three-points-insert.ron");
        let robot = robot.as_ref();
        let traj = o.trajectory().expect("the task plans");
        let dir = std::env::temp_dir().join(format!("rpar-export-panel-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let meta = ExportMeta { kappa_tau: Some(0.631), kappa_v: Some(2.51), date: Some("2012-06-01".into()), allow_placeholder_calibration: false };
        let csv = dir.join("t.csv");
        let r = export_current(&o, robot, "csv", &csv, 0.01, &meta).expect("csv export");
        assert_eq!(r.samples, (traj.duration / 0.01 - 1e-9).ceil() as usize + 1);
        assert_eq!((r.format.as_str(), r.bytes), ("csv", std::fs::metadata(&csv).expect("file").len() as usize));
        let text = std::fs::read_to_string(&csv).expect("read");
        assert!(text.lines().count() >= r.samples, "one line per sample");
        // Every format the robot offers: a file when it succeeds, none when it fails.
        let formats: Vec<String> = exporters_for(robot).iter().map(|e| e.format().to_owned()).collect();
        assert!(formats.iter().any(|f| f == "json"));
        for f in &formats {
            let out = dir.join(format!("p-{f}"));
            match export_current(&o, robot, f, &out, 0.01, &meta) {
                Ok(r) => assert!(out.is_file() && r.bytes > 0, "{f}"),
                Err(e) => assert!(!out.exists(), "{f}: failed ({e}) yet wrote a file"),
            }
        }
        // Errors are messages, and leave no file.
        let bad = dir.join("bad.csv");
        assert!(export_current(&o, robot, "csv", &bad, 0.0, &meta).is_err());
        assert!(export_current(&o, robot, "csv", &bad, f64::NAN, &meta).is_err());
        assert!(export_current(&o, robot, "nope", &bad, 0.01, &meta).is_err_and(|e| e.contains("nope")));
        assert!(export_current(&PlanOutcome::default(), robot, "csv", &bad, 0.01, &meta).is_err());
        assert!(export_current(&o, robot, "csv", &dir, 0.01, &meta).is_err_and(|e| e.contains("folder")));
        assert!(!bad.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn changing_the_format_changes_the_extension() {
        assert_eq!(with_extension("", "acl"), "program.acl");
        assert_eq!(with_extension("out/prog.csv", "json"), "out/prog.json");
    }
}
