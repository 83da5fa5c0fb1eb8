//! Errors of loading, validating and saving robot models.
//!
//! Every variant names *where* the problem is: a file position for RON, the
//! element (joint, link, mesh) for URDF, the joint index for D-H tables.

use std::path::PathBuf;

/// Why a robot model could not be loaded, validated or saved.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A `robot.ron` is not valid RON or does not match the schema.
    #[error("{file}:{line}:{column}: {message}")]
    Ron {
        /// The file (or `<string>`).
        file: String,
        /// 1-based line of the error (from ron's span).
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What ron reported.
        message: String,
    },
    /// A URDF is not well-formed XML or does not match the URDF schema.
    #[error("{file}: URDF syntax error: {message}")]
    UrdfSyntax {
        /// The file (or `<string>`).
        file: String,
        /// What the XML/URDF reader reported (includes its position when it has one).
        message: String,
    },
    /// A URDF element is valid XML but not a model this crate supports.
    #[error("{file}: {element}: {message}")]
    Urdf {
        /// The file (or `<string>`).
        file: String,
        /// The element concerned, e.g. `joint "elbow"` or `link "base"`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A model parameter is invalid (negative mass, NaN, non-SPD inertia, …).
    #[error("{location}: {message}")]
    Invalid {
        /// Where: `joint 2 (elbow)`, `tool`, `gravity`, …
        location: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh path leaves the robot folder (`..`, absolute or symlinked outside).
    #[error("mesh path {path:?} escapes the robot folder {root}")]
    PathEscapes {
        /// The path as written in the file.
        path: String,
        /// The robot folder.
        root: PathBuf,
    },
    /// A `package://` URI names a package found nowhere.
    #[error("{uri}: package {package:?} not found; searched: {}", .searched.join("; "))]
    UnresolvedPackage {
        /// The URI as written.
        uri: String,
        /// The package name.
        package: String,
        /// Every place looked at, in order.
        searched: Vec<String>,
    },
    /// A mesh file (STL, COLLADA, OBJ) is malformed or of an unknown format.
    #[error("{path}: mesh: {message}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An STL file is malformed.
    #[error("{path}: STL: {message}")]
    Stl {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The chain has more joints than the fixed-size dynamics scratch holds.
    #[error("robot has {got} movable joints; at most {max} are supported")]
    TooManyJoints {
        /// Joints in the model.
        got: usize,
        /// [`crate::MAX_DOF`].
        max: usize,
    },
    /// `load_robot` was given neither a known preset id nor a robot file.
    #[error("{spec:?} is neither a preset id (known: {known}) nor a .ron/.urdf file")]
    UnknownRobot {
        /// What was asked for.
        spec: String,
        /// Known preset ids, comma-separated.
        known: String,
    },
    /// The model cannot be written in the requested form.
    #[error("cannot save: {0}")]
    Unsupported(String),
}

impl ModelError {
    /// An [`ModelError::Invalid`] at `location`.
    pub fn invalid(location: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            location: location.into(),
            message: message.into(),
        }
    }
}
