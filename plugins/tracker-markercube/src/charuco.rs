//! ChArUco boards and the stereo calibration of the rig.
//!
//! * [`CharucoBoardSpec`]: the board (squares, sizes, dictionary), its
//!   printable image.
//! * [`CharucoDetector`]: the chessboard corners of one image (ArUco markers →
//!   `interpolateCornersCharuco` → `cornerSubPix`).
//! * [`calibrate_stereo_charuco`] / [`calibrate_stereo_views`]: each camera
//!   with `calibrateCamera` (5 distortion coefficients), then the pair with
//!   `stereoCalibrate` on the corners both views share; the result is a
//!   [`StereoRig`] ready for [`StereoRig::save`].
//! * [`CharucoRenderer`]: a synthetic printed board seen by both cameras of a
//!   rig, for ground-truth tests of the calibration.
//!
//! The board frame B is OpenCV's board object frame (OpenCV 4.6 legacy API,
//! checked by a test): origin at the top-left corner of the drawn board, x
//! along the `squares_x` squares (right), y down the printed image, z into
//! the board (away from a viewer of the print). Chessboard corner `id` lies at
//! `((id % (squares_x − 1) + 1)·square, (id / (squares_x − 1) + 1)·square, 0)`.

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};
use opencv::aruco;
use opencv::calib3d;
use opencv::core::{self, Mat, Point2f, Point3f, Ptr, Size, TermCriteria, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::camera::{CameraModel, Distortion};
use crate::cube::DictionaryName;
use crate::detect::to_grey;
use crate::error::{MarkerCubeError, Result};
use crate::stereo_rig::{Side, StereoRig, mat_values};

/// Fewest chessboard corners a view needs to be used (spread over at least
/// two rows and two columns of the board).
pub const MIN_CORNERS: usize = 6;

/// A ChArUco board.
#[derive(Clone, Debug, PartialEq)]
pub struct CharucoBoardSpec {
    /// Squares along x.
    pub squares_x: i32,
    /// Squares along y.
    pub squares_y: i32,
    /// Chessboard square side (m).
    pub square_m: f64,
    /// Marker side (m).
    pub marker_m: f64,
    /// The dictionary.
    pub dictionary: DictionaryName,
}

fn board_invalid(reason: String) -> MarkerCubeError {
    MarkerCubeError::Invalid { what: "ChArUco board", reason }
}

impl CharucoBoardSpec {
    /// A validated board.
    pub fn new(squares_x: i32, squares_y: i32, square_m: f64, marker_m: f64, dictionary: DictionaryName) -> Result<Self> {
        let spec = Self { squares_x, squares_y, square_m, marker_m, dictionary };
        spec.validate()?;
        Ok(spec)
    }

    /// From command-line values: `squares` as `7x5` (x by y), sizes in
    /// millimetres, a dictionary name such as `DICT_4X4_50`.
    pub fn from_cli(squares: &str, square_mm: f64, marker_mm: f64, dictionary: &str) -> Result<Self> {
        let parsed = squares
            .split_once(['x', 'X', '×'])
            .and_then(|(a, b)| Some((a.trim().parse::<i32>().ok()?, b.trim().parse::<i32>().ok()?)));
        let (sx, sy) = parsed.ok_or_else(|| board_invalid(format!("squares {squares:?}: expected COLUMNSxROWS, e.g. 7x5")))?;
        Self::new(sx, sy, square_mm * 1e-3, marker_mm * 1e-3, DictionaryName::parse(dictionary)?)
    }

    /// Checks the values (OpenCV asserts on bad ones).
    pub fn validate(&self) -> Result<()> {
        if self.squares_x < 2 || self.squares_y < 2 || self.squares_x > 100 || self.squares_y > 100 {
            return Err(board_invalid(format!("{}x{} squares: each count must be 2–100", self.squares_x, self.squares_y)));
        }
        if !(self.square_m.is_finite() && self.square_m > 0.0 && self.square_m < 10.0) {
            return Err(board_invalid(format!("square side {} m must be positive (metres)", self.square_m)));
        }
        if !(self.marker_m.is_finite() && self.marker_m > 0.0 && self.marker_m < self.square_m) {
            return Err(board_invalid(format!(
                "marker side {:.1} mm must be positive and smaller than the square side {:.1} mm",
                self.marker_m * 1e3,
                self.square_m * 1e3
            )));
        }
        if self.markers() > self.dictionary.len() {
            return Err(board_invalid(format!(
                "{}x{} squares need {} markers but {} has only {}",
                self.squares_x,
                self.squares_y,
                self.markers(),
                self.dictionary.name(),
                self.dictionary.len()
            )));
        }
        Ok(())
    }

    /// Number of ArUco markers on the board (ids `0..markers()`).
    pub fn markers(&self) -> i32 {
        self.squares_x * self.squares_y / 2
    }

    /// Number of inner chessboard corners (ids `0..corners()`).
    pub fn corners(&self) -> usize {
        ((self.squares_x - 1) * (self.squares_y - 1)).max(0) as usize
    }

    /// Chessboard corner `id` in the board frame B (m).
    pub fn corner(&self, id: i32) -> Point3<f64> {
        let n = self.squares_x - 1;
        Point3::new(f64::from(id % n + 1) * self.square_m, f64::from(id / n + 1) * self.square_m, 0.0)
    }

    /// Board extent (m) along x and y.
    pub fn size_m(&self) -> (f64, f64) {
        (f64::from(self.squares_x) * self.square_m, f64::from(self.squares_y) * self.square_m)
    }

    /// OpenCV's board object.
    pub fn opencv(&self) -> Result<Ptr<aruco::CharucoBoard>> {
        self.validate()?;
        aruco::CharucoBoard::create(self.squares_x, self.squares_y, self.square_m as f32, self.marker_m as f32, &self.dictionary.opencv()?)
            .map_err(MarkerCubeError::cv("aruco::CharucoBoard::create"))
    }

    /// The board drawn as a grey image of `width_px` columns (no margin), for printing and rendering.
    pub fn image(&self, width_px: i32) -> Result<Mat> {
        if width_px < 2 * self.squares_x {
            return Err(board_invalid(format!("image width {width_px} px is too small for {} squares", self.squares_x)));
        }
        let mut board = self.opencv()?;
        let h = (f64::from(width_px) * f64::from(self.squares_y) / f64::from(self.squares_x)).round() as i32;
        let mut img = Mat::default();
        board.draw(Size::new(width_px, h), &mut img, 0, 1).map_err(MarkerCubeError::cv("CharucoBoard::draw"))?;
        Ok(img)
    }

    /// The printable board: squares of exactly `width_px / squares_x` pixels
    /// (rounded down, at least 20) with a white margin of half a square
    /// around it (the quiet zone printers and detectors need).
    pub fn printable_image(&self, width_px: i32) -> Result<Mat> {
        let pps = width_px / self.squares_x.max(1);
        if pps < 20 {
            return Err(board_invalid(format!(
                "{width_px} px for {} squares gives {pps} px per square; use at least {} px",
                self.squares_x,
                20 * self.squares_x
            )));
        }
        let board = self.image(pps * self.squares_x)?;
        let m = pps / 2;
        let mut out = Mat::default();
        core::copy_make_border(&board, &mut out, m, m, m, m, core::BORDER_CONSTANT, core::Scalar::all(255.0))
            .map_err(MarkerCubeError::cv("copyMakeBorder"))?;
        Ok(out)
    }
}

/// The chessboard corners found in one image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CharucoView {
    /// Corner ids (see [`CharucoBoardSpec::corner`]).
    pub ids: Vec<i32>,
    /// Their (distorted) pixel positions, OpenCV convention (centre of the top-left pixel at 0, 0).
    pub corners: Vec<Point2<f64>>,
}

impl CharucoView {
    /// Number of corners.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// `true` without corners.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// `true` when the view has at least [`MIN_CORNERS`] corners spread over
    /// two or more rows and columns of the board (not collinear).
    pub fn usable(&self, board: &CharucoBoardSpec) -> bool {
        let n = (board.squares_x - 1).max(1);
        let spread = |f: &dyn Fn(i32) -> i32| self.ids.iter().map(|&i| f(i)).collect::<std::collections::BTreeSet<_>>().len() >= 2;
        self.len() >= MIN_CORNERS && spread(&|i| i % n) && spread(&|i| i / n)
    }

    /// The corners this view shares with `other`, as `(id, self, other)`.
    pub fn common(&self, other: &CharucoView) -> Vec<(i32, Point2<f64>, Point2<f64>)> {
        self.ids
            .iter()
            .zip(&self.corners)
            .filter_map(|(i, p)| other.ids.iter().position(|j| j == i).map(|k| (*i, *p, other.corners[k])))
            .collect()
    }
}

/// Finds ChArUco corners in 8-bit images.
pub struct CharucoDetector {
    spec: CharucoBoardSpec,
    board: Ptr<aruco::CharucoBoard>,
    dictionary: Ptr<aruco::Dictionary>,
    params: Ptr<aruco::DetectorParameters>,
}

impl std::fmt::Debug for CharucoDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CharucoDetector").field("spec", &self.spec).finish()
    }
}

impl CharucoDetector {
    /// A detector of `board`.
    pub fn new(board: &CharucoBoardSpec) -> Result<Self> {
        Ok(Self {
            spec: board.clone(),
            board: board.opencv()?,
            dictionary: board.dictionary.opencv()?,
            params: aruco::DetectorParameters::create().map_err(MarkerCubeError::cv("aruco::DetectorParameters::create"))?,
        })
    }

    /// The board.
    pub fn spec(&self) -> &CharucoBoardSpec {
        &self.spec
    }

    /// The corners of one image (grey or BGR); an empty view when the board is not seen.
    pub fn detect(&self, img: &Mat) -> Result<CharucoView> {
        if img.empty() {
            return Err(MarkerCubeError::Invalid { what: "ChArUco detection", reason: "empty image".into() });
        }
        let grey = to_grey(img)?;
        let mut corners: Vector<Vector<Point2f>> = Vector::new();
        let mut ids: Vector<i32> = Vector::new();
        let mut rejected: Vector<Vector<Point2f>> = Vector::new();
        aruco::detect_markers(&grey, &self.dictionary, &mut corners, &mut ids, &self.params, &mut rejected)
            .map_err(MarkerCubeError::cv("aruco::detectMarkers"))?;
        if ids.is_empty() {
            return Ok(CharucoView::default());
        }
        let mut cc: Vector<Point2f> = Vector::new();
        let mut ci: Vector<i32> = Vector::new();
        aruco::interpolate_corners_charuco(&corners, &ids, &grey, &self.board, &mut cc, &mut ci, &core::no_array(), &core::no_array(), 2)
            .map_err(MarkerCubeError::cv("aruco::interpolateCornersCharuco"))?;
        if !cc.is_empty() {
            let crit = TermCriteria::new(core::TermCriteria_COUNT + core::TermCriteria_EPS, 50, 1e-4).map_err(MarkerCubeError::cv("TermCriteria"))?;
            imgproc::corner_sub_pix(&grey, &mut cc, Size::new(4, 4), Size::new(-1, -1), crit).map_err(MarkerCubeError::cv("cornerSubPix"))?;
        }
        Ok(CharucoView { ids: ci.to_vec(), corners: cc.iter().map(|p| Point2::new(f64::from(p.x), f64::from(p.y))).collect() })
    }
}

/// Result of [`calibrate_stereo_charuco`].
#[derive(Clone, Debug)]
pub struct StereoCalibration {
    /// The rig (write it with [`StereoRig::save`]).
    pub rig: StereoRig,
    /// RMS reprojection error (px) of `stereoCalibrate` over both views.
    pub rms_px: f64,
    /// RMS reprojection error (px) of the left camera's `calibrateCamera`.
    pub left_rms_px: f64,
    /// RMS reprojection error (px) of the right camera's `calibrateCamera`.
    pub right_rms_px: f64,
    /// Pairs with enough common corners (used by `stereoCalibrate`).
    pub pairs_used: usize,
    /// Views used for each camera's intrinsics (left, right).
    pub views_used: [usize; 2],
    /// Per input pair: the corners found and whether the stereo step used it.
    pub pairs: Vec<PairCorners>,
}

/// Corners found in one input pair of [`calibrate_stereo_views`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairCorners {
    /// In the left image.
    pub left: usize,
    /// In the right image.
    pub right: usize,
    /// In both.
    pub common: usize,
    /// Used by `stereoCalibrate` (enough common corners, not collinear).
    pub used: bool,
}

fn calib_invalid(reason: String) -> MarkerCubeError {
    MarkerCubeError::Invalid { what: "ChArUco stereo calibration", reason }
}

/// Calibrates a stereo rig from ChArUco board image pairs (8-bit grey or
/// BGR, all the same size): detection with [`CharucoDetector`], then
/// [`calibrate_stereo_views`].
pub fn calibrate_stereo_charuco(pairs: &[(Mat, Mat)], board: &CharucoBoardSpec) -> Result<StereoCalibration> {
    let (first, _) = pairs.first().ok_or_else(|| calib_invalid("no image pairs".into()))?;
    let size = first.size().map_err(MarkerCubeError::cv("Mat::size"))?;
    if size.width <= 0 || size.height <= 0 {
        return Err(calib_invalid("the first image is empty".into()));
    }
    let detector = CharucoDetector::new(board)?;
    let mut views = Vec::with_capacity(pairs.len());
    for (i, (l, r)) in pairs.iter().enumerate() {
        for (side, m) in [("left", l), ("right", r)] {
            let s = m.size().map_err(MarkerCubeError::cv("Mat::size"))?;
            if s != size {
                return Err(calib_invalid(format!(
                    "pair {i}: the {side} image is {}×{}, the first left image {}×{}",
                    s.width, s.height, size.width, size.height
                )));
            }
        }
        views.push((detector.detect(l)?, detector.detect(r)?));
    }
    calibrate_stereo_views(&views, (size.width as u32, size.height as u32), board)
}

fn points2(p: impl Iterator<Item = Point2<f64>>) -> Vector<Point2f> {
    p.map(|q| Point2f::new(q.x as f32, q.y as f32)).collect()
}

fn points3(board: &CharucoBoardSpec, ids: impl Iterator<Item = i32>) -> Vector<Point3f> {
    ids.map(|i| {
        let p = board.corner(i);
        Point3f::new(p.x as f32, p.y as f32, 0.0)
    })
    .collect()
}

/// Calibrates a stereo rig from detected corners (`(left, right)` per pair)
/// in images of `image_size` (width, height) px: each camera with
/// `calibrateCamera` over its usable views, then `stereoCalibrate`
/// (intrinsics fixed) over the pairs whose common corners are usable. Needs
/// three or more usable views per camera and three or more usable pairs.
pub fn calibrate_stereo_views(views: &[(CharucoView, CharucoView)], image_size: (u32, u32), board: &CharucoBoardSpec) -> Result<StereoCalibration> {
    board.validate()?;
    if views.is_empty() {
        return Err(calib_invalid("no image pairs".into()));
    }
    let (w, h) = image_size;
    let (Ok(wi), Ok(hi)) = (i32::try_from(w), i32::try_from(h)) else {
        return Err(calib_invalid(format!("image size {w}×{h} is too large")));
    };
    if wi <= 0 || hi <= 0 {
        return Err(calib_invalid(format!("image size {w}×{h} must be positive")));
    }
    let size = Size::new(wi, hi);
    let limit = board.corners() as i32;
    for (i, (l, r)) in views.iter().enumerate() {
        for v in [l, r] {
            if v.ids.len() != v.corners.len() || v.ids.iter().any(|&id| !(0..limit).contains(&id)) {
                return Err(calib_invalid(format!("pair {i}: corner ids do not match the board")));
            }
        }
    }
    let mut obj: [Vector<Vector<Point3f>>; 3] = [Vector::new(), Vector::new(), Vector::new()];
    let mut img: [Vector<Vector<Point2f>>; 4] = [Vector::new(), Vector::new(), Vector::new(), Vector::new()];
    let mut pairs = Vec::with_capacity(views.len());
    let mut used = 0;
    for (l, r) in views {
        for (c, v) in [l, r].into_iter().enumerate() {
            if v.usable(board) {
                obj[c].push(points3(board, v.ids.iter().copied()));
                img[c].push(points2(v.corners.iter().copied()));
            }
        }
        let common = l.common(r);
        let common_view = CharucoView { ids: common.iter().map(|c| c.0).collect(), corners: common.iter().map(|c| c.1).collect() };
        let ok = common_view.usable(board);
        if ok {
            obj[2].push(points3(board, common.iter().map(|c| c.0)));
            img[2].push(points2(common.iter().map(|c| c.1)));
            img[3].push(points2(common.iter().map(|c| c.2)));
            used += 1;
        }
        pairs.push(PairCorners { left: l.len(), right: r.len(), common: common.len(), used: ok });
    }
    if obj[0].len() < 3 || obj[1].len() < 3 || used < 3 {
        return Err(calib_invalid(format!(
            "too few usable views of the board (left {}, right {}, both {used} of {} pairs; need ≥ 3 each with ≥ {MIN_CORNERS} corners)",
            obj[0].len(),
            obj[1].len(),
            views.len()
        )));
    }
    let crit = TermCriteria::new(core::TermCriteria_COUNT + core::TermCriteria_EPS, 100, 1e-9).map_err(MarkerCubeError::cv("TermCriteria"))?;
    let mut k = [Mat::default(), Mat::default()];
    let mut d = [Mat::default(), Mat::default()];
    let mut mono_rms = [0.0; 2];
    for c in 0..2 {
        let mut rv: Vector<Mat> = Vector::new();
        let mut tv: Vector<Mat> = Vector::new();
        mono_rms[c] = calib3d::calibrate_camera(&obj[c], &img[c], size, &mut k[c], &mut d[c], &mut rv, &mut tv, 0, crit)
            .map_err(MarkerCubeError::cv("calib3d::calibrateCamera"))?;
    }
    let (mut r, mut t, mut e, mut f) = (Mat::default(), Mat::default(), Mat::default(), Mat::default());
    let [k1, k2] = &mut k;
    let [d1, d2] = &mut d;
    let rms = calib3d::stereo_calibrate(&obj[2], &img[2], &img[3], k1, d1, k2, d2, size, &mut r, &mut t, &mut e, &mut f, calib3d::CALIB_FIX_INTRINSIC, crit)
        .map_err(MarkerCubeError::cv("calib3d::stereoCalibrate"))?;
    let m3 = |m: &Mat| -> Result<Matrix3<f64>> {
        let v = mat_values(m)?.2;
        if v.len() != 9 {
            return Err(calib_invalid(format!("OpenCV returned a matrix of {} values, expected 9", v.len())));
        }
        Ok(Matrix3::from_row_slice(&v))
    };
    let dist = |m: &Mat| -> Result<Distortion> {
        let v = mat_values(m)?.2;
        Distortion::from_slice(&v[..v.len().min(5)]).ok_or_else(|| calib_invalid(format!("{} distortion coefficients", v.len())))
    };
    let tv = mat_values(&t)?.2;
    if tv.len() != 3 {
        return Err(calib_invalid(format!("OpenCV returned T with {} values", tv.len())));
    }
    let rig = StereoRig {
        image_width: w,
        image_height: h,
        left: CameraModel::from_matrix(&m3(k1)?, dist(d1)?),
        right: CameraModel::from_matrix(&m3(k2)?, dist(d2)?),
        r: m3(&r)?,
        t: Vector3::new(tv[0], tv[1], tv[2]),
    };
    if !(rms.is_finite() && mono_rms.iter().all(|v| v.is_finite())) {
        return Err(calib_invalid("the optimisation diverged (non-finite RMS)".into()));
    }
    rig.validate(std::path::Path::new("<ChArUco calibration>"))?;
    Ok(StereoCalibration {
        rig,
        rms_px: rms,
        left_rms_px: mono_rms[0],
        right_rms_px: mono_rms[1],
        pairs_used: used,
        views_used: [obj[0].len(), obj[1].len()],
        pairs,
    })
}

/// Image formation of [`CharucoRenderer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardRenderOptions {
    /// Gaussian blur σ (px).
    pub blur_sigma: f64,
    /// Sensor noise σ (grey levels).
    pub noise_sigma: f64,
    /// Sub-samples per pixel side (anti-aliasing).
    pub supersample: usize,
    /// Grey level of the printed white.
    pub white: f64,
    /// Grey level of the printed black.
    pub black: f64,
    /// Grey level of the background behind the board.
    pub background: f64,
    /// Horizontal illumination gradient (relative change across the image).
    pub gradient: f64,
    /// White paper margin (m) around the board.
    pub margin_m: f64,
}

impl Default for BoardRenderOptions {
    fn default() -> Self {
        Self { blur_sigma: 0.7, noise_sigma: 1.5, supersample: 3, white: 215.0, black: 20.0, background: 95.0, gradient: 0.15, margin_m: 0.015 }
    }
}

/// Renders a printed ChArUco board seen by both cameras of a rig by inverse
/// mapping (as [`crate::synthetic`]): each sub-sample of each pixel is
/// undistorted to a viewing ray, the ray is intersected with the board plane
/// and the board image is sampled there with bilinear interpolation; then
/// blur and noise. Ground truth for calibration tests.
pub struct CharucoRenderer {
    rig: StereoRig,
    board: CharucoBoardSpec,
    /// Undistorted normalised coordinates at integer pixel positions −1..=w, −1..=h, per camera.
    maps: [Vec<[f32; 2]>; 2],
    texture: Vec<f32>,
    tex_w: usize,
    tex_h: usize,
    px_per_square: f64,
}

impl std::fmt::Debug for CharucoRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CharucoRenderer").field("board", &self.board).field("texture", &(self.tex_w, self.tex_h)).finish()
    }
}

impl CharucoRenderer {
    /// A renderer of `board` (drawn with `px_per_square` texels per square) for `rig`.
    pub fn new(rig: StereoRig, board: &CharucoBoardSpec, px_per_square: i32) -> Result<Self> {
        if px_per_square < 8 {
            return Err(board_invalid(format!("{px_per_square} texels per square is too coarse (≥ 8)")));
        }
        let img = board.image(px_per_square * board.squares_x)?;
        let (tex_w, tex_h) = (img.cols().max(0) as usize, img.rows().max(0) as usize);
        if tex_h != (px_per_square * board.squares_y) as usize {
            return Err(board_invalid(format!("board image is {tex_w}×{tex_h}, expected whole squares")));
        }
        let texture = img.data_bytes().map_err(MarkerCubeError::cv("Mat::data_bytes"))?.iter().map(|&v| f32::from(v) / 255.0).collect();
        let (w, h) = (rig.image_width as usize, rig.image_height as usize);
        let map = |cam: &CameraModel| -> Vec<[f32; 2]> {
            let mut m = Vec::with_capacity((w + 2) * (h + 2));
            for y in -1..=h as i64 {
                for x in -1..=w as i64 {
                    let n = cam.pixel_to_normalized(Point2::new(x as f64, y as f64));
                    m.push([n.x as f32, n.y as f32]);
                }
            }
            m
        };
        let maps = [map(&rig.left), map(&rig.right)];
        Ok(Self { rig, board: board.clone(), maps, texture, tex_w, tex_h, px_per_square: f64::from(px_per_square) })
    }

    /// The rig.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The board.
    pub fn board(&self) -> &CharucoBoardSpec {
        &self.board
    }

    /// The board pose `T_C_B` that puts the board centre at `centre` (in C)
    /// facing the left camera, then turned by `tilt` (about the board centre,
    /// axes of C).
    pub fn facing_pose(&self, centre: Point3<f64>, tilt: nalgebra::UnitQuaternion<f64>) -> Isometry3<f64> {
        // B's x right, y down the print, z into it: upright in the image when B = C.
        let rot = tilt;
        let (sx, sy) = self.board.size_m();
        let c_b = Vector3::new(0.5 * sx, 0.5 * sy, 0.0);
        Isometry3::from_parts((centre.coords - rot * c_b).into(), rot)
    }

    /// A calibration session's worth of board poses `T_C_B` for a rig with
    /// baseline along x (`baseline_m`): board centres spread over the view
    /// of both cameras, 0.5–0.8 m away, tilted up to 40° about varied axes
    /// (16 poses; take fewer for a quicker session).
    pub fn calibration_poses(&self, baseline_m: f64) -> Vec<Isometry3<f64>> {
        let mid = Vector3::new(0.5 * baseline_m, 0.0, 0.0);
        let deg = f64::to_radians;
        // (normalised x, normalised y, depth, roll, pitch, yaw) relative to the rig's midpoint.
        const LIST: [(f64, f64, f64, f64, f64, f64); 16] = [
            (0.0, 0.0, 0.55, 0.0, 0.0, 0.0),
            (-0.30, -0.22, 0.62, 25.0, -30.0, 5.0),
            (0.30, -0.22, 0.62, 25.0, 30.0, -8.0),
            (-0.30, 0.22, 0.62, -25.0, -30.0, 10.0),
            (0.30, 0.22, 0.62, -25.0, 30.0, -5.0),
            (0.0, -0.25, 0.70, 40.0, 0.0, 0.0),
            (0.0, 0.25, 0.70, -40.0, 0.0, 15.0),
            (-0.33, 0.0, 0.70, 0.0, -40.0, 0.0),
            (0.33, 0.0, 0.70, 0.0, 40.0, -12.0),
            (0.0, 0.0, 0.80, 15.0, 15.0, 30.0),
            (-0.15, 0.10, 0.50, -20.0, 20.0, -20.0),
            (0.15, -0.10, 0.50, 20.0, -20.0, 20.0),
            (-0.38, -0.28, 0.78, 10.0, 25.0, 0.0),
            (0.38, 0.28, 0.78, -10.0, -25.0, 0.0),
            (0.38, -0.28, 0.78, 30.0, 0.0, 8.0),
            (-0.38, 0.28, 0.78, -30.0, 0.0, -8.0),
        ];
        LIST.iter()
            .map(|&(x, y, z, a, b, c)| {
                let centre = Point3::from(mid + Vector3::new(x * z, y * z, z));
                self.facing_pose(centre, nalgebra::UnitQuaternion::from_euler_angles(deg(a), deg(b), deg(c)))
            })
            .collect()
    }

    /// Reflectance-like grey value in [0, 1] of board point `(x, y)` (m, frame B);
    /// `None` off the paper.
    fn sample(&self, x: f64, y: f64, margin: f64) -> Option<f32> {
        let (sx, sy) = self.board.size_m();
        if x < -margin || y < -margin || x > sx + margin || y > sy + margin {
            return None;
        }
        if x < 0.0 || y < 0.0 || x > sx || y > sy {
            return Some(1.0);
        }
        // Texel coordinates (centre of texel 0 at 0); rows run down as B's y.
        let tx = x / self.board.square_m * self.px_per_square - 0.5;
        let ty = y / self.board.square_m * self.px_per_square - 0.5;
        let (x0, y0) = (tx.floor(), ty.floor());
        let (fx, fy) = ((tx - x0) as f32, (ty - y0) as f32);
        let at = |i: f64, j: f64| -> f32 {
            let i = (i.max(0.0) as usize).min(self.tex_w - 1);
            let j = (j.max(0.0) as usize).min(self.tex_h - 1);
            self.texture[j * self.tex_w + i]
        };
        let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
        let bot = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
        Some(top * (1.0 - fy) + bot * fy)
    }

    fn ray(&self, side: Side, px: f64, py: f64) -> Vector3<f64> {
        let w = self.rig.image_width as usize;
        let map = &self.maps[side.index()];
        let (gx, gy) = (px + 1.0, py + 1.0);
        let (ix, iy) = (gx.floor().max(0.0) as usize, gy.floor().max(0.0) as usize);
        let ix = ix.min(w);
        let iy = iy.min(self.rig.image_height as usize);
        let (tx, ty) = ((gx - ix as f64) as f32, (gy - iy as f64) as f32);
        let stride = w + 2;
        let i = iy * stride + ix;
        let (a, b, c, d) = (map[i], map[i + 1], map[i + stride], map[i + stride + 1]);
        let mut out = [0.0f32; 2];
        for k in 0..2 {
            let top = a[k] * (1.0 - tx) + b[k] * tx;
            let bot = c[k] * (1.0 - tx) + d[k] * tx;
            out[k] = top * (1.0 - ty) + bot * ty;
        }
        Vector3::new(f64::from(out[0]), f64::from(out[1]), 1.0)
    }

    /// The float image of one camera before blur and noise.
    fn render_plain(&self, side: Side, t_c_b: &Isometry3<f64>, o: &BoardRenderOptions) -> Vec<f32> {
        let (w, h) = (self.rig.image_width as usize, self.rig.image_height as usize);
        let pose = match side {
            Side::Left => *t_c_b,
            Side::Right => self.rig.right_from_left() * t_c_b,
        };
        let shade = |x: usize| (1.0 + o.gradient * (x as f64 / w as f64 - 0.5)) as f32;
        let mut buf: Vec<f32> = (0..w * h).map(|i| o.background as f32 * shade(i % w)).collect();
        // Bounding box of the paper (edges sampled: distortion bends them).
        let cam = self.rig.camera(side);
        let (sx, sy) = self.board.size_m();
        let m = o.margin_m;
        let (mut lo, mut hi) = (Point2::new(f64::INFINITY, f64::INFINITY), Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY));
        for k in 0..=32 {
            let s = f64::from(k) / 32.0;
            for p in [(-m + s * (sx + 2.0 * m), -m), (-m + s * (sx + 2.0 * m), sy + m), (-m, -m + s * (sy + 2.0 * m)), (sx + m, -m + s * (sy + 2.0 * m))] {
                match cam.project(&pose.transform_point(&Point3::new(p.0, p.1, 0.0))) {
                    Some(q) if q.x.is_finite() && q.y.is_finite() => {
                        lo = Point2::new(lo.x.min(q.x), lo.y.min(q.y));
                        hi = Point2::new(hi.x.max(q.x), hi.y.max(q.y));
                    }
                    // Behind the camera: render everything.
                    _ => {
                        lo = Point2::new(0.0, 0.0);
                        hi = Point2::new(w as f64, h as f64);
                    }
                }
            }
        }
        let x0 = (lo.x - 3.0).floor().clamp(0.0, (w - 1) as f64) as usize;
        let y0 = (lo.y - 3.0).floor().clamp(0.0, (h - 1) as f64) as usize;
        let x1 = (hi.x + 3.0).ceil().clamp(0.0, (w - 1) as f64) as usize;
        let y1 = (hi.y + 3.0).ceil().clamp(0.0, (h - 1) as f64) as usize;
        if lo.x > w as f64 || lo.y > h as f64 || hi.x < 0.0 || hi.y < 0.0 {
            return buf;
        }
        let n = pose.rotation * Vector3::z();
        let org = pose.translation.vector;
        let nd = n.dot(&org);
        let rinv = pose.rotation.inverse();
        let s = o.supersample.max(1);
        let inv = 1.0 / (s * s) as f32;
        let (white, black) = (o.white as f32, o.black as f32);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let mut acc = 0.0f32;
                let mut hits = 0usize;
                for j in 0..s {
                    let fy = (j as f64 + 0.5) / s as f64 - 0.5;
                    for i in 0..s {
                        let fx = (i as f64 + 0.5) / s as f64 - 0.5;
                        let d = self.ray(side, x as f64 + fx, y as f64 + fy);
                        let denom = n.dot(&d);
                        if denom.abs() < 1e-12 {
                            continue;
                        }
                        let t = nd / denom;
                        if t <= 0.0 {
                            continue;
                        }
                        let local = rinv * (d * t - org);
                        if let Some(r) = self.sample(local.x, local.y, m) {
                            acc += black + (white - black) * r;
                            hits += 1;
                        }
                    }
                }
                if hits > 0 {
                    let idx = y * w + x;
                    let cover = hits as f32 * inv;
                    buf[idx] = buf[idx] * (1.0 - cover) + acc * inv * shade(x);
                }
            }
        }
        buf
    }

    /// Renders the board at `T_C_B` into both cameras (8-bit grey); `seed` drives the noise.
    pub fn render(&self, t_c_b: &Isometry3<f64>, options: &BoardRenderOptions, seed: u64) -> Result<[Mat; 2]> {
        let (l, r) = std::thread::scope(|s| {
            let right = s.spawn(|| self.render_plain(Side::Right, t_c_b, options));
            let left = self.render_plain(Side::Left, t_c_b, options);
            (left, right.join())
        });
        let r = r.map_err(|_| MarkerCubeError::Invalid { what: "ChArUco renderer", reason: "render thread panicked".into() })?;
        Ok([self.finish(l, options, seed)?, self.finish(r, options, seed ^ 0x9e37_79b9_7f4a_7c15)?])
    }

    fn finish(&self, buf: Vec<f32>, o: &BoardRenderOptions, seed: u64) -> Result<Mat> {
        let (w, h) = (self.rig.image_width as i32, self.rig.image_height as i32);
        let img = Mat::new_rows_cols_with_data(h, w, &buf).map_err(MarkerCubeError::cv("Mat::new_rows_cols_with_data"))?;
        let mut blurred = Mat::default();
        if o.blur_sigma > 0.0 {
            imgproc::gaussian_blur(&img, &mut blurred, Size::new(0, 0), o.blur_sigma, o.blur_sigma, core::BORDER_REPLICATE)
                .map_err(MarkerCubeError::cv("GaussianBlur"))?;
        } else {
            blurred = img.try_clone().map_err(MarkerCubeError::cv("Mat::clone"))?;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sigma = o.noise_sigma as f32;
        let noisy: Vec<f32> = blurred
            .data_typed::<f32>()
            .map_err(MarkerCubeError::cv("Mat::data_typed"))?
            .iter()
            .map(|v| {
                let u1: f32 = rng.random::<f32>().max(1e-12);
                let u2: f32 = rng.random::<f32>();
                v + sigma * (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
            })
            .collect();
        let noisy = Mat::new_rows_cols_with_data(h, w, &noisy).map_err(MarkerCubeError::cv("Mat::new_rows_cols_with_data"))?;
        let mut out = Mat::default();
        noisy.convert_to(&mut out, core::CV_8U, 1.0, 0.0).map_err(MarkerCubeError::cv("Mat::convertTo"))?;
        Ok(out)
    }
}
