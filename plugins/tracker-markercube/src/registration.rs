//! Registration of the virtual robot onto the real one (§3.3.4): a fiducial
//! marker on the table gives `T_C_M`; with the measured `T_M_B` (where the
//! robot base sits relative to that marker) `T_C_B = T_C_M · T_M_B` is stored
//! and used after the marker is removed.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::{Frame, Pose};
use serde::{Deserialize, Serialize};

use crate::calibration::marker_pose;
use crate::detect::Detection;
use crate::error::{MarkerCubeError, Result};
use crate::stereo_rig::StereoRig;

/// The table fiducial: its ArUco id, side (m) and the measured `T_M_B`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fiducial {
    /// ArUco id (same dictionary as the cube).
    pub id: i32,
    /// Side (m).
    pub side_m: f64,
    /// `T_M_B`: the robot base in the marker frame.
    pub t_m_b: Pose,
}

impl From<&rpar_sdk::cell::CellFiducial> for Fiducial {
    /// The fiducial of a cell file (mm, placement in B) in this crate's units.
    fn from(f: &rpar_sdk::cell::CellFiducial) -> Self {
        Self { id: f.id, side_m: f.side_mm * 1e-3, t_m_b: f.t_m_b() }
    }
}

/// The stored camera-to-base registration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Registration {
    /// `T_C_B`.
    pub t_c_b: Pose,
}

impl Registration {
    /// `T_C_B = T_C_M · T_M_B`; fails when the frames do not chain.
    pub fn from_fiducial(t_c_m: &Pose, t_m_b: &Pose) -> Result<Self> {
        let t_c_b = t_c_m.then(t_m_b).map_err(|e| MarkerCubeError::Invalid { what: "registration", reason: e.to_string() })?;
        if t_c_b.parent != Frame::Camera || t_c_b.child != Frame::Base {
            return Err(MarkerCubeError::Invalid { what: "registration", reason: format!("expected T_C_B, got T_{}_{}", t_c_b.parent, t_c_b.child) });
        }
        Ok(Self { t_c_b })
    }

    /// `T_C_B` of a camera at `eye_b` (in B, m) looking at `target_b`, image
    /// rows parallel to B's xy plane ("up" is B's +z, so the camera must not
    /// look straight down): C has x right, y down, z forward (OpenCV).
    pub fn look_at(eye_b: &Point3<f64>, target_b: &Point3<f64>) -> Result<Self> {
        let bad = |reason: &str| MarkerCubeError::Invalid { what: "registration", reason: reason.to_owned() };
        let z = (target_b - eye_b).try_normalize(1e-9).ok_or_else(|| bad("look_at: eye and target coincide"))?;
        let x = z.cross(&Vector3::z()).try_normalize(1e-6).ok_or_else(|| bad("look_at: the view direction is vertical"))?;
        let y = z.cross(&x);
        let r_b_c = UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]));
        let t_b_c = Isometry3::from_parts(Translation3::from(eye_b.coords), r_b_c);
        Ok(Self { t_c_b: Pose::new(Frame::Camera, Frame::Base, t_b_c.inverse()) })
    }

    /// The camera centre in B (m).
    pub fn camera_in_base(&self) -> Point3<f64> {
        Point3::from(self.t_c_b.iso.inverse().translation.vector)
    }

    /// Measures `T_C_M` of the fiducial in one stereo pair's detections
    /// (averaging nothing: call per frame and keep the one with most views).
    pub fn measure(rig: &StereoRig, fiducial: &Fiducial, left: &[Detection], right: &[Detection]) -> Result<Self> {
        let l = left.iter().find(|d| d.id == fiducial.id);
        let r = right.iter().find(|d| d.id == fiducial.id);
        let iso: Isometry3<f64> = marker_pose(rig, fiducial.side_m, l, r).ok_or_else(|| MarkerCubeError::Invalid {
            what: "registration",
            reason: format!("fiducial marker {} is not visible", fiducial.id),
        })?;
        Self::from_fiducial(&Pose::new(Frame::Camera, Frame::Marker, iso), &fiducial.t_m_b)
    }

    /// Expresses a camera-frame pose in the base frame: `T_B_x = T_C_B⁻¹ · T_C_x`.
    pub fn to_base(&self, t_c_x: &Pose) -> Result<Pose> {
        self.t_c_b.inverse().then(t_c_x).map_err(|e| MarkerCubeError::Invalid { what: "registration", reason: e.to_string() })
    }

    /// Reads a stored registration (JSON).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
        let reg: Self = serde_json::from_str(&text).map_err(|e| MarkerCubeError::Json {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if reg.t_c_b.parent != Frame::Camera || reg.t_c_b.child != Frame::Base || !reg.t_c_b.is_finite() {
            return Err(MarkerCubeError::Invalid { what: "registration", reason: format!("{}: must hold a finite T_C_B", path.display()) });
        }
        Ok(reg)
    }

    /// Stores the registration (JSON).
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| MarkerCubeError::Invalid { what: "registration", reason: e.to_string() })?;
        std::fs::write(path, text).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })
    }
}
