//! The cell file (`cell.ron`): one real robot cell as data — the robot, the
//! tracker with its camera source and calibration files, and the base
//! fiducial the registration is measured from.
//!
//! The commissioning commands create and update it (`rpar calibrate`,
//! `rpar calibrate-cube`, `rpar calibrate-tip`, `rpar register` with
//! `--cell FILE`); `rpar edit --cell FILE` and a task's `cell: "…"` read it.
//! The tracker's options are the provider's own keys (for
//! `tracker/stereo-marker-cube`: `source`, `calib`, `cube`, `registration`);
//! relative paths in them are resolved against the cell file's folder
//! (the provider's `assets_root` option, when it reads one and the file does
//! not set it).
//!
//! ```
//! use rpar_sdk::cell::Cell;
//!
//! let cell: Cell = Cell::from_ron(r#"(
//!     robot: Some("robot/scorbot-er7"),
//!     tracker: (id: "tracker/stereo-marker-cube", config: (options: {"source": "devices:0,1", "calib": "stereo.yaml"})),
//!     fiducial: Some((id: 20, side_mm: 150.0, xyz_mm: (300.0, 120.0, 0.0), rpy_deg: (0.0, 0.0, 23.0))),
//! )"#, "cell.ron".as_ref()).unwrap();
//! assert_eq!(cell.tracker.config.get("calib"), Some("stereo.yaml"));
//! let t_m_b = cell.fiducial.unwrap().t_m_b();
//! assert!((t_m_b.iso.inverse().translation.vector.x - 0.3).abs() < 1e-12);
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::frame::{Frame, Pose};
use crate::registry::{ProviderKind, Registry, SelectedProvider};

/// The option through which a provider resolves relative paths.
pub const ASSETS_ROOT_OPTION: &str = "assets_root";

/// The folder a cell file's relative paths are relative to (`.` for a bare file name).
pub fn folder_of(cell_file: &Path) -> &Path {
    cell_file.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// A robot cell (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Cell", deny_unknown_fields)]
pub struct Cell {
    /// The robot provider standing in the cell (e.g. `robot/scorbot-er7`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The tracker provider and its options.
    pub tracker: SelectedProvider,
    /// The base fiducial of the registration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fiducial: Option<CellFiducial>,
}

/// A printed marker lying in the cell at a measured place in the robot base
/// frame B, used to register the cameras to the robot (§3.3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFiducial {
    /// Marker id (in the tracker's dictionary).
    pub id: i32,
    /// Side of the black square (mm), as printed.
    pub side_mm: f64,
    /// Marker centre in B (mm).
    pub xyz_mm: (f64, f64, f64),
    /// Marker orientation in B: roll, pitch, yaw about B's fixed x, y, z (deg);
    /// zero is the marker lying flat, its printed x along B's x.
    pub rpy_deg: (f64, f64, f64),
}

impl CellFiducial {
    /// `T_B_M`, the marker in the base frame.
    pub fn t_b_m(&self) -> Pose {
        let (x, y, z) = self.xyz_mm;
        let (r, p, w) = self.rpy_deg;
        let iso = Isometry3::from_parts(
            Translation3::new(x * 1e-3, y * 1e-3, z * 1e-3),
            UnitQuaternion::from_euler_angles(r.to_radians(), p.to_radians(), w.to_radians()),
        );
        Pose::new(Frame::Base, Frame::Marker, iso)
    }

    /// `T_M_B`, the base in the marker frame (what a registration composes with).
    pub fn t_m_b(&self) -> Pose {
        self.t_b_m().inverse()
    }

    fn validate(&self) -> Result<(), String> {
        let (x, y, z) = self.xyz_mm;
        let (r, p, w) = self.rpy_deg;
        if !(self.side_mm.is_finite() && self.side_mm > 0.0) {
            return Err(format!("fiducial side_mm {} must be finite and > 0", self.side_mm));
        }
        if ![x, y, z, r, p, w].iter().all(|v| v.is_finite()) {
            return Err("fiducial xyz_mm and rpy_deg must be finite".into());
        }
        if self.id < 0 {
            return Err(format!("fiducial id {} must be ≥ 0", self.id));
        }
        Ok(())
    }
}

/// A cell file that cannot be read, parsed or used.
#[derive(Debug, thiserror::Error)]
pub enum CellError {
    /// Reading or writing failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not parse as a cell.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The cell parses but a value is unusable (names the field).
    #[error("{}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl Cell {
    /// A cell of this tracker with no options yet.
    pub fn new(tracker_id: &str) -> Self {
        Self { robot: None, tracker: SelectedProvider { id: tracker_id.to_owned(), config: Default::default() }, fiducial: None }
    }

    /// Parses a cell; `path` names the file in errors.
    pub fn from_ron(text: &str, path: &Path) -> Result<Self, CellError> {
        let cell: Self = ron::from_str(text).map_err(|e| CellError::Parse {
            path: path.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        let invalid = |reason: String| CellError::Invalid { path: path.to_owned(), reason };
        if let Some(f) = &cell.fiducial {
            f.validate().map_err(invalid)?;
        }
        if !cell.tracker.id.starts_with("tracker/") {
            return Err(invalid(format!("tracker id {:?} must name a tracker provider (tracker/…)", cell.tracker.id)));
        }
        if let Some(r) = &cell.robot
            && !r.starts_with("robot/")
        {
            return Err(invalid(format!("robot id {r:?} must name a robot provider (robot/…)")));
        }
        Ok(cell)
    }

    /// Reads `path`, or a new cell of `tracker_id` when it does not exist yet.
    pub fn load_or_new(path: &Path, tracker_id: &str) -> Result<Self, CellError> {
        if path.exists() { Self::load(path) } else { Ok(Self::new(tracker_id)) }
    }

    /// Reads a cell file.
    pub fn load(path: &Path) -> Result<Self, CellError> {
        let text = std::fs::read_to_string(path).map_err(|source| CellError::Io { path: path.to_owned(), source })?;
        Self::from_ron(&text, path)
    }

    /// Writes the cell (pretty RON) through a temporary file renamed over
    /// `path`, so an interrupted write never leaves half a cell behind.
    pub fn save(&self, path: &Path) -> Result<(), CellError> {
        let config = ron::ser::PrettyConfig::new().struct_names(true);
        let mut text = ron::ser::to_string_pretty(self, config).map_err(|e| CellError::Invalid { path: path.to_owned(), reason: e.to_string() })?;
        text.push('\n');
        let tmp = path.with_extension("ron.tmp");
        std::fs::write(&tmp, text).map_err(|source| CellError::Io { path: tmp.clone(), source })?;
        std::fs::rename(&tmp, path).map_err(|source| CellError::Io { path: path.to_owned(), source })
    }

    /// Sets one tracker option (e.g. `calib` after a stereo calibration).
    pub fn set_tracker_option(&mut self, key: &str, value: &str) {
        self.tracker.config.options.insert(key.to_owned(), value.to_owned());
    }

    /// The tracker as a session selects it: the provider must be registered;
    /// [`ASSETS_ROOT_OPTION`] is set to the folder of `cell_file` when the
    /// provider reads it and the cell does not set it.
    pub fn tracker_for(&self, cell_file: &Path, registry: &Registry) -> Result<SelectedProvider, CellError> {
        let invalid = |reason: String| CellError::Invalid { path: cell_file.to_owned(), reason };
        let info = registry.info(&self.tracker.id).filter(|i| i.id.kind() == ProviderKind::Tracker).ok_or_else(|| {
            let known: Vec<&str> = registry.providers(ProviderKind::Tracker).map(|i| i.id.as_str()).collect();
            invalid(format!("tracker {:?} is not registered (known: {})", self.tracker.id, known.join(", ")))
        })?;
        if let Some(r) = &self.robot
            && registry.info(r).is_none_or(|i| i.id.kind() != ProviderKind::Robot)
        {
            let known: Vec<&str> = registry.providers(ProviderKind::Robot).map(|i| i.id.as_str()).collect();
            return Err(invalid(format!("robot {r:?} is not registered (known: {})", known.join(", "))));
        }
        let mut sel = self.tracker.clone();
        if info.reads_option(ASSETS_ROOT_OPTION) && sel.config.get(ASSETS_ROOT_OPTION).is_none() {
            sel.config.options.insert(ASSETS_ROOT_OPTION.to_owned(), folder_of(cell_file).display().to_string());
        }
        Ok(sel)
    }
}
