//! The library side of `rpar export --robot ROBOT --trajectory FILE
//! --format acl|csv|json|urscript|krl|rapid --out FILE`.
//!
//! **Trajectory file.** JSON of one of two kinds, told apart by content:
//!
//! * the optimiser's result, [`rpar_sdk::Trajectory`] as serialised by serde
//!   (`{"s", "b", "t", "q", "qd", "qdd", "tau", "duration", …}`; the tables
//!   are `{"ndof": n, "data": [row-major]}`) — resampled at `period` with
//!   [`resample`](crate::resample::resample);
//! * the time-sampled file our `json` exporter writes
//!   ([`TimeSampledFile`], `"format": "rpar.time-sampled"`) — used as it is
//!   when `period` equals its `period_s`, else resampled (Hermite in time).
//!
//! The program is generated in memory and the output file is written only
//! when the exporter succeeded: an out-of-range count leaves no file.

use std::io::Write;
use std::path::Path;

use rpar_sdk::{ExportRequest, JointTable, RobotModel, Trajectory};

use crate::error::{ExportCommandError, ResampleError};
use crate::export::{TimeSampledFile, exporters_for, json::FORMAT_TAG};
use crate::resample::{TimeSampled, resample, resample_knots};

/// What goes into the program header besides robot and duration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExportMeta {
    /// κ_τ of the plan, if known.
    pub kappa_tau: Option<f64>,
    /// κ_v of the plan, if known.
    pub kappa_v: Option<f64>,
    /// The date line (e.g. `2012-06-01`); `None`: today (UTC).
    pub date: Option<String>,
    /// Write even with a placeholder controller calibration
    /// ([`ExportRequest::allow_placeholder_calibration`]).
    pub allow_placeholder_calibration: bool,
}

impl ExportMeta {
    /// The header lines for [`ExportRequest::header`].
    pub fn header_lines(&self) -> Vec<String> {
        let mut h = Vec::new();
        match (self.kappa_tau, self.kappa_v) {
            (Some(t), Some(v)) => h.push(format!("kappa_tau: {t}, kappa_v: {v}")),
            (Some(t), None) => h.push(format!("kappa_tau: {t}")),
            (None, Some(v)) => h.push(format!("kappa_v: {v}")),
            (None, None) => h.push("kappa: unknown".to_owned()),
        }
        h.push(format!("date: {}", self.date.clone().unwrap_or_else(utc_date_today)));
        h
    }
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportSummary {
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

/// Parses a trajectory file (see the module doc) and samples it at `period`.
pub fn load_trajectory(text: &str, file: &str, period: f64) -> Result<TimeSampled, ExportCommandError> {
    let parse_err = |e: serde_json::Error| ExportCommandError::Parse { file: file.to_owned(), line: e.line(), column: e.column(), message: e.to_string() };
    let traj_err = |source: ResampleError| ExportCommandError::Trajectory { file: file.to_owned(), source };
    let value: serde_json::Value = serde_json::from_str(text).map_err(parse_err)?;
    if value.get("format").and_then(|f| f.as_str()) == Some(FORMAT_TAG) {
        let f: TimeSampledFile = serde_json::from_value(value).map_err(parse_err)?;
        let table = |name: &str, rows: &[Vec<f64>]| {
            JointTable::from_rows(rows).ok_or_else(|| traj_err(ResampleError::InvalidTrajectory(format!("{name} is empty or its rows have different lengths"))))
        };
        let (q, qd) = (table("q", &f.q)?, table("qd", &f.qd)?);
        if (f.period_s - period).abs() <= 1e-12 * period.abs().max(1.0) {
            let qdd = JointTable::zeros(q.rows(), q.ndof());
            return TimeSampled::new(period, q, qd, qdd).map_err(traj_err);
        }
        let t: Vec<f64> = (0..q.rows()).map(|k| k as f64 * f.period_s).collect();
        return resample_knots(&t, &q, &qd, period).map_err(traj_err);
    }
    let traj: Trajectory = serde_json::from_value(value).map_err(parse_err)?;
    resample(&traj, period).map_err(traj_err)
}

/// Writes `samples` as a `format` program for `robot` into `out`.
pub fn export_samples(
    robot: &dyn RobotModel,
    samples: &TimeSampled,
    format: &str,
    meta: &ExportMeta,
    out: &mut dyn Write,
) -> Result<ExportSummary, ExportCommandError> {
    let exporters = exporters_for(robot);
    let Some(ex) = exporters.iter().find(|e| e.format() == format) else {
        let available = exporters.iter().map(|e| e.format().to_owned()).collect::<Vec<_>>().join(", ");
        return Err(ExportCommandError::UnknownFormat { format: format.to_owned(), robot: robot.name().to_owned(), available });
    };
    let header = meta.header_lines();
    let req = ExportRequest {
        robot: robot.name(),
        period: samples.period(),
        q: samples.q(),
        qd: samples.qd(),
        limits: robot.limits(),
        header: &header,
        allow_placeholder_calibration: meta.allow_placeholder_calibration,
    };
    let mut buf = Vec::new();
    ex.export(&req, &mut buf).map_err(|source| ExportCommandError::Export { format: format.to_owned(), source })?;
    out.write_all(&buf).map_err(|source| ExportCommandError::Io { path: "<output>".into(), source })?;
    Ok(ExportSummary { format: format.to_owned(), samples: samples.len(), period: samples.period(), duration: samples.duration(), bytes: buf.len() })
}

/// `rpar export`: reads `trajectory`, samples it at `period` (s), writes the
/// `format` program to `out`. Nothing is written when any step fails.
pub fn export_file(
    robot: &dyn RobotModel,
    trajectory: &Path,
    format: &str,
    period: f64,
    meta: &ExportMeta,
    out: &Path,
) -> Result<ExportSummary, ExportCommandError> {
    let name = trajectory.display().to_string();
    let text = std::fs::read_to_string(trajectory).map_err(|source| ExportCommandError::Io { path: name.clone(), source })?;
    let samples = load_trajectory(&text, &name, period)?;
    let mut buf = Vec::new();
    let summary = export_samples(robot, &samples, format, meta, &mut buf)?;
    std::fs::write(out, &buf).map_err(|source| ExportCommandError::Io { path: out.display().to_string(), source })?;
    Ok(summary)
}

/// Today's date (UTC) as `YYYY-MM-DD`, from the system clock.
pub fn utc_date_today() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Proleptic Gregorian (year, month, day) of `days` since 1970-01-01
/// (400-year era arithmetic).
pub fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(15_492), (2012, 6, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }
}
