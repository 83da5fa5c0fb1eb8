//! The crate's error type: every variant says what went wrong and where.

use std::path::PathBuf;

use rpar_sdk::TrackerError;
use thiserror::Error;

/// Errors of the marker-cube tracker: configuration files, images, sources, OpenCV calls.
#[derive(Debug, Error)]
pub enum MarkerCubeError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A JSON file does not parse.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A cube model is structurally invalid.
    #[error("{}: cube model: {reason}", path.display())]
    Cube {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// What is wrong (names the marker).
        reason: String,
    },
    /// The dictionary name is not one of OpenCV's predefined ArUco dictionaries.
    #[error("unknown ArUco dictionary {name:?} (known: {known})")]
    UnknownDictionary {
        /// The name given.
        name: String,
        /// The accepted names, comma-separated.
        known: String,
    },
    /// A stereo calibration file lacks a key.
    #[error("{}: stereo calibration has no key {key:?}", path.display())]
    CalibMissingKey {
        /// The file.
        path: PathBuf,
        /// The missing key.
        key: &'static str,
    },
    /// A stereo calibration matrix has the wrong size.
    #[error("{}: {key} is {got}, expected {expected}", path.display())]
    CalibWrongSize {
        /// The file.
        path: PathBuf,
        /// The key.
        key: &'static str,
        /// Expected shape, e.g. `3x3`.
        expected: &'static str,
        /// Found shape.
        got: String,
    },
    /// A stereo calibration value is out of its domain.
    #[error("{}: {key}: {reason}", path.display())]
    CalibInvalid {
        /// The file.
        path: PathBuf,
        /// The key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An image is missing, unreadable, or does not match the calibration.
    #[error("{}: {reason}", path.display())]
    Image {
        /// The image file (or the source name).
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// An image source failed.
    #[error("source {source_name}: {reason}")]
    Source {
        /// The source (device, folder, file).
        source_name: String,
        /// What is wrong.
        reason: String,
    },
    /// An input to an algorithm is invalid (too few observations, non-finite values, …).
    #[error("{what}: {reason}")]
    Invalid {
        /// The algorithm or argument.
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A calibration or registration saw too little to determine its result.
    #[error("{step}: {got} usable views, needs at least {needed}: {hint}")]
    TooFewViews {
        /// The step (`registration`, `cube calibration`, `pivot calibration`).
        step: &'static str,
        /// Views needed.
        needed: usize,
        /// Views that were usable.
        got: usize,
        /// What to capture instead.
        hint: String,
    },
    /// The views do not determine the result (e.g. a pivot motion without rotation).
    #[error("{step}: {reason}")]
    Degenerate {
        /// The step.
        step: &'static str,
        /// Why, and what to capture instead.
        reason: String,
    },
    /// An OpenCV call failed.
    #[error("OpenCV {context}: {source}")]
    OpenCv {
        /// The call.
        context: &'static str,
        /// OpenCV's error.
        #[source]
        source: opencv::Error,
    },
}

impl MarkerCubeError {
    /// Wraps an OpenCV error with the name of the failing call.
    pub fn cv(context: &'static str) -> impl FnOnce(opencv::Error) -> MarkerCubeError {
        move |source| MarkerCubeError::OpenCv { context, source }
    }

    /// `true` for configuration errors (calibration, cube model, dictionary).
    pub fn is_config(&self) -> bool {
        matches!(
            self,
            MarkerCubeError::Json { .. }
                | MarkerCubeError::Cube { .. }
                | MarkerCubeError::UnknownDictionary { .. }
                | MarkerCubeError::CalibMissingKey { .. }
                | MarkerCubeError::CalibWrongSize { .. }
                | MarkerCubeError::CalibInvalid { .. }
        )
    }
}

impl From<MarkerCubeError> for TrackerError {
    fn from(e: MarkerCubeError) -> Self {
        if e.is_config() {
            TrackerError::Config(e.to_string())
        } else {
            TrackerError::Source(e.to_string())
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = MarkerCubeError> = std::result::Result<T, E>;
