//! The [`Exporter`] interface: a robot plugin writes controller programs.

use std::io::Write;

use crate::error::ExportError;
use crate::joint::JointTable;
use crate::limits::Limits;

/// A trajectory resampled uniformly in time, ready to be written as a program.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportRequest<'a> {
    /// Robot name, for the program header.
    pub robot: &'a str,
    /// Sample period (s).
    pub period: f64,
    /// q at every sample, `period` apart, starting at t = 0.
    pub q: &'a JointTable,
    /// q̇ at every sample.
    pub qd: &'a JointTable,
    /// Joint limits, checked before anything is written.
    pub limits: &'a Limits,
    /// Free-form header lines (κ, duration, date, …).
    pub header: &'a [String],
    /// Write even when the exporter's controller calibration is a shipped
    /// placeholder ([`ExportError::PlaceholderCalibration`] otherwise): the
    /// program then sends the real robot to wrong positions.
    pub allow_placeholder_calibration: bool,
}

/// Writes a time-sampled joint trajectory in one controller language.
///
/// ```
/// use rpar_sdk::{Exporter, ExportRequest, ExportError, JointTable, JointLimit, Limits};
///
/// /// One line of joint values per sample.
/// struct Plain;
/// impl Exporter for Plain {
///     fn format(&self) -> &str { "plain" }
///     fn file_extension(&self) -> &str { "txt" }
///     fn export(&self, req: &ExportRequest<'_>, out: &mut dyn std::io::Write) -> Result<(), ExportError> {
///         for row in req.q.iter_rows() {
///             writeln!(out, "{row:?}")?;
///         }
///         Ok(())
///     }
/// }
///
/// let q = JointTable::from_rows(&[[0.0], [0.1]]).unwrap();
/// let limits = Limits::new(vec![JointLimit::symmetric((-1.0, 1.0), 1.0, 1.0)]).unwrap();
/// let req = ExportRequest { robot: "r", period: 0.01, q: &q, qd: &q, limits: &limits, header: &[], allow_placeholder_calibration: false };
/// let mut buf = Vec::new();
/// Plain.export(&req, &mut buf).unwrap();
/// assert_eq!(String::from_utf8(buf).unwrap(), "[0.0]\n[0.1]\n");
/// ```
pub trait Exporter: Send + Sync {
    /// Format id, e.g. `acl`, `urscript`.
    fn format(&self) -> &str;
    /// Usual file extension, without the dot.
    fn file_extension(&self) -> &str;
    /// Writes the program; must check every value against the limits first
    /// and write nothing when one is out of range.
    fn export(&self, request: &ExportRequest<'_>, out: &mut dyn Write) -> Result<(), ExportError>;
}
