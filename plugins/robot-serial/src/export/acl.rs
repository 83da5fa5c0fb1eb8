//! ACL for the Scorbot ER-VII controller A (thesis §6.3.4, §6.4.4; Eshed
//! Robotec, *ACL Reference Guide*, 1999).
//!
//! The program defines a vector of joint positions, sets every axis of every
//! position in encoder counts and moves smoothly through them:
//!
//! ```text
//! * header comments (robot, samples, period, duration, κ, date)
//! DIMP TRJ[3]
//! HERE TRJ[1]
//! SETPV TRJ[1] 1 1200
//! …
//! MOVES TRJ 1 3 2
//! ```
//!
//! * `HERE` first records each element as a joint position, so that the
//!   single-axis form `SETPV pos axis counts` (which modifies a recorded
//!   position) applies; every axis is then overwritten.
//! * `MOVES vector first last duration` moves with **equal time per
//!   segment**, which is why the trajectory must be resampled uniformly in
//!   time (§6.4.4: exporting path-coordinate samples directly is wrong). The
//!   duration is `(samples − 1) · period` in hundredths of a second,
//!   rounded to the nearest integer (≥ 1).
//! * Counts: `counts_j = home_counts_j + counts_per_rad_j · q_j`, rounded to
//!   the nearest integer. Every count is checked against the counts of the
//!   joint range (and every q against the range) before anything is written.

use std::io::Write;

use rpar_sdk::{ExportError, ExportRequest, Exporter};
use serde::{Deserialize, Serialize};

use super::{check_request, duration, header_comments};

/// The encoder calibration of one axis.
///
/// **These values are controller parameters: read them from your
/// controller.** Controller A stores the encoder counts per 90° of each axis
/// in parameters PAR 33–37 (axes 1–5): `counts_per_rad = PAR(32+i) / (π/2)`,
/// signed so that a positive joint angle in the D-H model gives increasing
/// counts; `home_counts` is the encoder value at q = 0 of the D-H model
/// (after homing).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AclAxis {
    /// Encoder counts per radian (sign included).
    pub counts_per_rad: f64,
    /// Encoder counts at q = 0.
    #[serde(default)]
    pub home_counts: f64,
}

/// The ACL section of `robot.ron`: one [`AclAxis`] per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AclParams {
    /// Name of the position vector (ACL names are short: at most 5 characters).
    #[serde(default = "default_vector")]
    pub vector: String,
    /// Per-axis calibration, axis 1 first.
    pub axes: Vec<AclAxis>,
    /// The values are the shipped placeholders, not a controller's: the
    /// exporter refuses unless the request allows placeholders.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub placeholder: bool,
    /// Where the values were read from (for messages).
    #[serde(skip)]
    pub origin: Option<String>,
}

/// The file of a robot folder the ACL encoder calibration is read from,
/// beside `robot.ron` (it replaces the `acl` section of `robot.ron`).
pub const CALIBRATION_FILE: &str = "acl-calibration.ron";

/// `acl-calibration.ron`: the controller's own parameters, as a user reads
/// them from controller A (see the Scorbot folder's file for the commands).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "AclCalibration", deny_unknown_fields)]
pub struct AclCalibrationFile {
    /// `true` while the values are not a controller's; set to `false` once filled in.
    pub placeholder: bool,
    /// Name of the position vector.
    #[serde(default = "default_vector")]
    pub vector: String,
    /// PAR 33–37 (axes 1–5, …): encoder counts per 90° of each axis.
    pub counts_per_90deg: Vec<f64>,
    /// Per axis +1 when a positive joint angle of the D-H model gives increasing counts, −1 otherwise.
    pub direction: Vec<f64>,
    /// Per axis the encoder reading at q = 0 of the D-H model, after homing.
    pub home_counts: Vec<f64>,
}

impl AclCalibrationFile {
    /// Parses the file's text; `file` names it in errors.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, crate::error::ModelError> {
        use crate::error::ModelError;
        let cal: Self = ron::from_str(text).map_err(|e| ModelError::Ron { file: file.to_owned(), line: e.span.start.line, column: e.span.start.col, message: e.code.to_string() })?;
        let invalid = |field: &str, message: String| ModelError::Invalid { location: format!("{file}: {field}"), message };
        let n = cal.counts_per_90deg.len();
        if cal.direction.len() != n || cal.home_counts.len() != n {
            return Err(invalid("axes", format!("counts_per_90deg, direction and home_counts need one value per axis (got {n}, {}, {})", cal.direction.len(), cal.home_counts.len())));
        }
        if let Some(i) = cal.counts_per_90deg.iter().position(|c| !(c.is_finite() && *c > 0.0)) {
            return Err(invalid("counts_per_90deg", format!("axis {} (PAR {}) must be finite and > 0", i + 1, 33 + i)));
        }
        if let Some(i) = cal.direction.iter().position(|d| *d != 1.0 && *d != -1.0) {
            return Err(invalid("direction", format!("axis {} must be 1 or -1", i + 1)));
        }
        if let Some(i) = cal.home_counts.iter().position(|c| !c.is_finite()) {
            return Err(invalid("home_counts", format!("axis {} must be finite", i + 1)));
        }
        Ok(cal)
    }

    /// The exporter's parameters: `counts_per_rad = direction · PAR / (π/2)`.
    pub fn params(&self, origin: &str) -> AclParams {
        let axes = self
            .counts_per_90deg
            .iter()
            .zip(&self.direction)
            .zip(&self.home_counts)
            .map(|((c, d), h)| AclAxis { counts_per_rad: d * c / std::f64::consts::FRAC_PI_2, home_counts: *h })
            .collect();
        AclParams { vector: self.vector.clone(), axes, placeholder: self.placeholder, origin: Some(origin.to_owned()) }
    }
}

fn default_vector() -> String {
    "TRJ".to_owned()
}

impl AclAxis {
    /// Encoder counts of joint value `q` (rad), not rounded.
    pub fn counts(&self, q: f64) -> f64 {
        self.home_counts + self.counts_per_rad * q
    }

    /// The joint value (rad) of an encoder reading.
    pub fn radians(&self, counts: f64) -> f64 {
        (counts - self.home_counts) / self.counts_per_rad
    }
}

/// Writes ACL programs for Scorbot controller A.
#[derive(Clone, Debug, PartialEq)]
pub struct AclExporter {
    params: AclParams,
}

impl AclExporter {
    /// An exporter with these axis parameters.
    pub fn new(params: AclParams) -> Self {
        Self { params }
    }

    /// The axis parameters.
    pub fn params(&self) -> &AclParams {
        &self.params
    }

    /// The integer counts of every sample, checked against the counts of the
    /// joint ranges: `counts[sample][axis]`.
    pub fn counts(&self, req: &ExportRequest<'_>) -> Result<Vec<Vec<i64>>, ExportError> {
        check_request(req)?;
        self.check_params(req.limits.dof())?;
        let mut out = Vec::with_capacity(req.q.rows());
        for (sample, row) in req.q.iter_rows().enumerate() {
            let mut counts = Vec::with_capacity(row.len());
            for (joint, (&q, axis)) in row.iter().zip(&self.params.axes).enumerate() {
                let l = req.limits.joints()[joint];
                let (a, b) = (axis.counts(l.position_min), axis.counts(l.position_max));
                let (lo, hi) = (a.min(b), a.max(b));
                let c = axis.counts(q).round();
                // Rounding may step just over a range end; the range in counts
                // is [lo, hi] rounded inwards.
                if c < lo.ceil() || c > hi.floor() || c.abs() > i32::MAX as f64 {
                    return Err(ExportError::OutOfRange { sample, joint, value: c, lo: lo.ceil(), hi: hi.floor() });
                }
                counts.push(c as i64);
            }
            out.push(counts);
        }
        Ok(out)
    }

    fn check_params(&self, dof: usize) -> Result<(), ExportError> {
        let p = &self.params;
        if p.axes.len() != dof {
            return Err(ExportError::Unsupported(format!(
                "the acl section has {} axes, the robot has {dof} joints",
                p.axes.len()
            )));
        }
        if let Some(i) = p.axes.iter().position(|a| !(a.counts_per_rad.is_finite() && a.counts_per_rad != 0.0 && a.home_counts.is_finite())) {
            return Err(ExportError::Unsupported(format!("acl axis {}: counts_per_rad must be finite and non-zero, home_counts finite", i + 1)));
        }
        let v = &p.vector;
        if v.is_empty() || v.len() > 5 || !v.chars().all(|c| c.is_ascii_alphanumeric()) || !v.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return Err(ExportError::Unsupported(format!("acl vector name {v:?} must be 1–5 letters/digits, starting with a letter")));
        }
        Ok(())
    }
}

impl Exporter for AclExporter {
    fn format(&self) -> &str {
        "acl"
    }

    fn file_extension(&self) -> &str {
        "acl"
    }

    fn export(&self, req: &ExportRequest<'_>, out: &mut dyn Write) -> Result<(), ExportError> {
        if self.params.placeholder && !req.allow_placeholder_calibration {
            let origin = self.params.origin.clone().unwrap_or_else(|| "the robot's acl section".into());
            return Err(ExportError::PlaceholderCalibration {
                format: "acl".into(),
                what: format!("the encoder calibration ({origin})"),
                hint: "fill counts_per_90deg (PAR 33–37), direction and home_counts from your controller and set `placeholder: false`, or allow the placeholder explicitly (rpar export/plan --allow-placeholder-calibration) for a program that must not run on a robot".to_owned(),
            });
        }
        let counts = self.counts(req)?;
        let v = &self.params.vector;
        let n = counts.len();
        let hundredths = ((duration(req) * 100.0).round() as i64).max(1);
        let mut s = header_comments(req, "*", "ACL program (Scorbot controller A)");
        if self.params.placeholder {
            s.push_str("* WARNING: PLACEHOLDER ENCODER CALIBRATION - DO NOT RUN ON A ROBOT\n");
        }
        s.push_str("* joints in encoder counts; MOVES: equal time per segment\n");
        s.push_str(&format!("DIMP {v}[{n}]\n"));
        for (k, row) in counts.iter().enumerate() {
            s.push_str(&format!("HERE {v}[{}]\n", k + 1));
            for (axis, c) in row.iter().enumerate() {
                s.push_str(&format!("SETPV {v}[{}] {} {c}\n", k + 1, axis + 1));
            }
        }
        s.push_str(&format!("MOVES {v} 1 {n} {hundredths}\n"));
        out.write_all(s.as_bytes())?;
        Ok(())
    }
}
