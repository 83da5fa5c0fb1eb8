//! The stereo rig: two cameras and the right-from-left transform, read from
//! and written to OpenCV FileStorage YAML (`image_width`, `image_height`,
//! `K1`, `D1`, `K2`, `D2`, `R`, `T`; `x_R = R·x_L + T`, metres).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{self, FileStorage, FileStorageTrait, FileStorageTraitConst, Mat, MatTraitConst};
use opencv::prelude::FileNodeTraitConst;

use crate::camera::{CameraModel, Distortion};
use crate::error::{MarkerCubeError, Result};

/// A calibrated stereo pair. The left camera frame is the tracker's frame C.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoRig {
    /// Image width (px), both cameras.
    pub image_width: u32,
    /// Image height (px), both cameras.
    pub image_height: u32,
    /// Left camera intrinsics.
    pub left: CameraModel,
    /// Right camera intrinsics.
    pub right: CameraModel,
    /// Rotation of the right camera from the left (`x_R = R·x_L + T`).
    pub r: Matrix3<f64>,
    /// Translation (m) of the right camera from the left.
    pub t: Vector3<f64>,
}

/// Which camera of the rig.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The left camera (frame C).
    Left,
    /// The right camera.
    Right,
}

impl Side {
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

impl StereoRig {
    /// A BumbleBee2-like rig: 1024×768, f = 800 px, 120 mm baseline along x,
    /// mild barrel distortion, the right camera slightly toed-in.
    pub fn bumblebee2_like() -> Self {
        let left = CameraModel {
            fx: 800.0,
            fy: 800.0,
            cx: 511.5,
            cy: 383.5,
            skew: 0.0,
            distortion: Distortion::from_slice(&[-0.08, 0.05, 0.0005, -0.0003, 0.0]).unwrap_or_default(),
        };
        let right = CameraModel {
            fx: 803.0,
            fy: 802.0,
            cx: 515.0,
            cy: 380.0,
            skew: 0.0,
            distortion: Distortion::from_slice(&[-0.075, 0.045, -0.0004, 0.0002, 0.0]).unwrap_or_default(),
        };
        let r = Rotation3::from_euler_angles(0.002, -0.01, 0.001).into_inner();
        Self {
            image_width: 1024,
            image_height: 768,
            left,
            right,
            r,
            t: Vector3::new(-0.120, 0.0005, 0.001),
        }
    }

    /// The camera on `side`.
    pub fn camera(&self, side: Side) -> &CameraModel {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// `T_R_C`: maps left-camera (C) coordinates to right-camera coordinates.
    pub fn right_from_left(&self) -> Isometry3<f64> {
        let rot = UnitQuaternion::from_matrix(&self.r);
        Isometry3::from_parts(Translation3::from(self.t), rot)
    }

    /// A point given in C, in the frame of camera `side`.
    pub fn to_camera(&self, side: Side, x_c: &Point3<f64>) -> Point3<f64> {
        match side {
            Side::Left => *x_c,
            Side::Right => Point3::from(self.r * x_c.coords + self.t),
        }
    }

    /// Pixel of a point given in C, in camera `side`; `None` behind it.
    pub fn project(&self, side: Side, x_c: &Point3<f64>) -> Option<Point2<f64>> {
        self.camera(side).project(&self.to_camera(side, x_c))
    }

    /// `true` when the pixel lies inside the image with `margin` pixels to spare.
    pub fn in_image(&self, p: &Point2<f64>, margin: f64) -> bool {
        p.x >= margin
            && p.y >= margin
            && p.x <= f64::from(self.image_width) - 1.0 - margin
            && p.y <= f64::from(self.image_height) - 1.0 - margin
    }

    /// Reads a FileStorage YAML (or XML) calibration file.
    pub fn load(path: &Path) -> Result<Self> {
        std::fs::metadata(path).map_err(|source| MarkerCubeError::Io {
            path: path.to_owned(),
            source,
        })?;
        let fs = FileStorage::new(path.as_os_str(), core::FileStorage_Mode::READ as i32, "")
            .map_err(|e| MarkerCubeError::CalibInvalid {
                path: path.to_owned(),
                key: "<file>",
                reason: format!("not an OpenCV FileStorage file: {}", e.message),
            })?;
        if !fs.is_opened().map_err(MarkerCubeError::cv("FileStorage::isOpened"))? {
            return Err(MarkerCubeError::CalibInvalid {
                path: path.to_owned(),
                key: "<file>",
                reason: "OpenCV could not open it as FileStorage".into(),
            });
        }
        let reader = Reader { fs: &fs, path: path.to_owned() };
        let w = reader.int("image_width")?;
        let h = reader.int("image_height")?;
        let k1 = reader.mat3("K1")?;
        let d1 = reader.dist("D1")?;
        let k2 = reader.mat3("K2")?;
        let d2 = reader.dist("D2")?;
        let r = reader.mat3("R")?;
        let t = reader.vec3("T")?;
        let rig = Self {
            image_width: w,
            image_height: h,
            left: CameraModel::from_matrix(&k1, d1),
            right: CameraModel::from_matrix(&k2, d2),
            r,
            t,
        };
        rig.validate(path)?;
        Ok(rig)
    }

    /// Checks the domain of every value; `path` names the source in errors.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let invalid = |key: &'static str, reason: String| MarkerCubeError::CalibInvalid {
            path: path.to_owned(),
            key,
            reason,
        };
        if self.image_width == 0 || self.image_height == 0 {
            return Err(invalid("image_width", "image size must be positive".into()));
        }
        for (key, cam) in [("K1", &self.left), ("K2", &self.right)] {
            let vals = [cam.fx, cam.fy, cam.cx, cam.cy, cam.skew];
            if vals.iter().any(|v| !v.is_finite()) || !(cam.fx > 0.0 && cam.fy > 0.0) {
                return Err(invalid(key, format!("focal lengths must be positive and finite (fx {}, fy {})", cam.fx, cam.fy)));
            }
        }
        for (key, cam) in [("D1", &self.left), ("D2", &self.right)] {
            if cam.distortion.coeffs.iter().any(|v| !v.is_finite()) {
                return Err(invalid(key, "distortion coefficients must be finite".into()));
            }
        }
        let rtr = self.r.transpose() * self.r;
        let ortho = (rtr - Matrix3::identity()).norm();
        if !(ortho < 1e-5) || !((self.r.determinant() - 1.0).abs() < 1e-5) {
            return Err(invalid("R", format!("not a rotation (|RᵀR − I| = {ortho:.2e}, det = {:.6})", self.r.determinant())));
        }
        let n = self.t.norm();
        if !(n.is_finite() && n > 1e-4) {
            return Err(invalid("T", format!("baseline must be positive and finite, got {n} m")));
        }
        if n > 5.0 {
            return Err(invalid("T", format!("baseline {n:.3} m is implausible: T must be in metres, not millimetres")));
        }
        Ok(())
    }

    /// Writes the calibration as FileStorage YAML.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut fs = FileStorage::new(path.as_os_str(), core::FileStorage_Mode::WRITE as i32, "")
            .map_err(MarkerCubeError::cv("FileStorage::open(WRITE)"))?;
        if !fs.is_opened().map_err(MarkerCubeError::cv("FileStorage::isOpened"))? {
            return Err(MarkerCubeError::Io {
                path: path.to_owned(),
                source: std::io::Error::other("OpenCV could not open the file for writing"),
            });
        }
        let cv = MarkerCubeError::cv("FileStorage::write");
        let w = i32::try_from(self.image_width).unwrap_or(i32::MAX);
        let h = i32::try_from(self.image_height).unwrap_or(i32::MAX);
        fs.write_i32("image_width", w).map_err(MarkerCubeError::cv("FileStorage::write"))?;
        fs.write_i32("image_height", h).map_err(MarkerCubeError::cv("FileStorage::write"))?;
        let d = |c: &CameraModel| -> Vec<f64> {
            if c.distortion.is_rational() { c.distortion.coeffs.to_vec() } else { c.distortion.coeffs[..5].to_vec() }
        };
        let mats: [(&str, Mat); 6] = [
            ("K1", mat_from(self.left.matrix().transpose().as_slice(), 3, 3)?),
            ("D1", mat_from(&d(&self.left), 1, d(&self.left).len())?),
            ("K2", mat_from(self.right.matrix().transpose().as_slice(), 3, 3)?),
            ("D2", mat_from(&d(&self.right), 1, d(&self.right).len())?),
            ("R", mat_from(self.r.transpose().as_slice(), 3, 3)?),
            ("T", mat_from(self.t.as_slice(), 3, 1)?),
        ];
        for (name, m) in &mats {
            fs.write_mat(name, m).map_err(MarkerCubeError::cv("FileStorage::write"))?;
        }
        fs.release().map_err(cv)?;
        Ok(())
    }
}

/// A row-major `rows×cols` CV_64F matrix.
pub(crate) fn mat_from(row_major: &[f64], rows: usize, cols: usize) -> Result<Mat> {
    let m = Mat::from_slice(row_major).map_err(MarkerCubeError::cv("Mat::from_slice"))?;
    let m = m
        .reshape(1, i32::try_from(rows).unwrap_or(1))
        .map_err(MarkerCubeError::cv("Mat::reshape"))?;
    let _ = cols;
    m.try_clone().map_err(MarkerCubeError::cv("Mat::clone"))
}

/// A matrix as row-major f64 values with its shape.
pub(crate) fn mat_values(m: &Mat) -> Result<(usize, usize, Vec<f64>)> {
    let mut f = Mat::default();
    m.convert_to(&mut f, core::CV_64F, 1.0, 0.0).map_err(MarkerCubeError::cv("Mat::convertTo"))?;
    let (rows, cols) = (f.rows().max(0) as usize, f.cols().max(0) as usize);
    let mut out = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            out.push(*f.at_2d::<f64>(r as i32, c as i32).map_err(MarkerCubeError::cv("Mat::at"))?);
        }
    }
    Ok((rows, cols, out))
}

struct Reader<'a> {
    fs: &'a FileStorage,
    path: PathBuf,
}

impl Reader<'_> {
    /// An OpenCV failure while reading `key` (e.g. the file's top level is
    /// not a map), located like every other calibration error.
    fn cv(&self, key: &'static str, call: &'static str) -> impl Fn(opencv::Error) -> MarkerCubeError + '_ {
        move |e| MarkerCubeError::CalibInvalid { path: self.path.clone(), key, reason: format!("{call}: {}", e.message) }
    }

    fn node(&self, key: &'static str) -> Result<opencv::core::FileNode> {
        let node = self.fs.get(key).map_err(self.cv(key, "FileStorage::operator[]"))?;
        if node.is_none().map_err(self.cv(key, "FileNode::isNone"))? {
            return Err(MarkerCubeError::CalibMissingKey { path: self.path.clone(), key });
        }
        Ok(node)
    }

    fn int(&self, key: &'static str) -> Result<u32> {
        let node = self.node(key)?;
        if !node.is_int().map_err(self.cv(key, "FileNode::isInt"))? {
            return Err(MarkerCubeError::CalibInvalid { path: self.path.clone(), key, reason: "must be an integer".into() });
        }
        let v = node.to_i32().map_err(self.cv(key, "FileNode::int"))?;
        u32::try_from(v).ok().filter(|&v| v > 0).ok_or_else(|| MarkerCubeError::CalibInvalid {
            path: self.path.clone(),
            key,
            reason: format!("must be positive, got {v}"),
        })
    }

    fn values(&self, key: &'static str) -> Result<(usize, usize, Vec<f64>)> {
        let node = self.node(key)?;
        let m = node.mat().map_err(|e| MarkerCubeError::CalibInvalid {
            path: self.path.clone(),
            key,
            reason: format!("not an opencv-matrix: {}", e.message),
        })?;
        if m.empty() {
            return Err(MarkerCubeError::CalibInvalid { path: self.path.clone(), key, reason: "empty or not an opencv-matrix".into() });
        }
        if m.channels() != 1 {
            return Err(MarkerCubeError::CalibWrongSize { path: self.path.clone(), key, expected: "a single-channel matrix", got: format!("{} channels", m.channels()) });
        }
        mat_values(&m)
    }

    fn mat3(&self, key: &'static str) -> Result<Matrix3<f64>> {
        let (r, c, v) = self.values(key)?;
        if (r, c) != (3, 3) {
            return Err(MarkerCubeError::CalibWrongSize { path: self.path.clone(), key, expected: "3x3", got: format!("{r}x{c}") });
        }
        Ok(Matrix3::from_row_slice(&v))
    }

    fn vec3(&self, key: &'static str) -> Result<Vector3<f64>> {
        let (r, c, v) = self.values(key)?;
        if !((r, c) == (3, 1) || (r, c) == (1, 3)) {
            return Err(MarkerCubeError::CalibWrongSize { path: self.path.clone(), key, expected: "3x1", got: format!("{r}x{c}") });
        }
        Ok(Vector3::from_row_slice(&v))
    }

    fn dist(&self, key: &'static str) -> Result<Distortion> {
        let (r, c, v) = self.values(key)?;
        let ok = (r == 1 || c == 1) && matches!(v.len(), 4 | 5 | 8);
        match Distortion::from_slice(&v) {
            Some(d) if ok => Ok(d),
            _ => Err(MarkerCubeError::CalibWrongSize { path: self.path.clone(), key, expected: "1x4, 1x5 or 1x8", got: format!("{r}x{c}") }),
        }
    }
}
