//! Library entries of `rpar track` (one JSON object per stereo pair) and
//! `rpar calibrate` ([`calibrate_dirs`], [`write_board_png`]).
//!
//! ## `rpar track`
//!
//! `{"found": bool, "position": [x,y,z], "quaternion": [w,x,y,z], "tip": [x,y,z],
//! "markers": [ids], "reprojection_px": f, "tip_sigma_m": f, "solve_us": n}` — the cube frame T
//! in the left camera frame C (`x_C = R·x_T + position`), metres; `tip` in C;
//! `tip_sigma_m` the tip's standard deviation ([`CubeEstimate::tip_sigma_m`]).
//! When `found` is false, `position`, `quaternion`, `tip` and
//! `reprojection_px` are `null`, `tip_sigma_m` is absent and `markers` is empty.

use std::fmt;
use std::io::Write;
use std::path::Path;

use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::charuco::{CharucoBoardSpec, CharucoDetector, calibrate_stereo_views};
use crate::cube::CubeModel;
use crate::error::{MarkerCubeError, Result};
use crate::pose::{CubeEstimate, CubePoseEstimator};
use crate::sources::{ImagePairFolders, StereoSource, read_grey, write_image};
use crate::stereo_rig::StereoRig;

/// The JSON record of one stereo pair: the SDK's [`Measurement`](rpar_sdk::Measurement)
/// of the marker cube (T in C, tip in C, markers, RMS reprojection error).
pub type TrackRecord = rpar_sdk::Measurement;

/// The record of an estimate.
pub fn record_of(cube: &CubeModel, e: &CubeEstimate) -> TrackRecord {
    match &e.pose {
        Some(p) => {
            let t = p.translation.vector;
            let q = p.rotation.quaternion();
            let tip = cube.tip_pose(p).translation.vector;
            TrackRecord {
                found: true,
                position: Some([t.x, t.y, t.z]),
                quaternion: Some([q.w, q.i, q.j, q.k]),
                tip: Some([tip.x, tip.y, tip.z]),
                markers: e.markers.clone(),
                reprojection_px: Some(e.reprojection_px),
                tip_sigma_m: Some(e.tip_sigma_m),
                solve_us: e.solve_us,
            }
        }
        None => TrackRecord { found: false, position: None, quaternion: None, tip: None, markers: Vec::new(), reprojection_px: None, tip_sigma_m: None, solve_us: e.solve_us },
    }
}

/// One line of JSON.
pub fn to_json_line(r: &TrackRecord) -> String {
    serde_json::to_string(r).unwrap_or_else(|_| "{\"found\":false}".into())
}

/// A tracking session of `rpar track`: calibration and cube loaded once, ROI
/// tracking carried across the pairs of a sequence.
#[derive(Debug)]
pub struct TrackSession {
    estimator: CubePoseEstimator,
}

impl TrackSession {
    /// Loads `--calib STEREO.yaml` and `--cube CUBE.json`.
    pub fn open(calib: &Path, cube: &Path) -> Result<Self> {
        let rig = StereoRig::load(calib)?;
        let cube = CubeModel::load(cube)?;
        Ok(Self { estimator: CubePoseEstimator::new(rig, cube)? })
    }

    /// Tracks one pair of image files.
    pub fn track_files(&mut self, left: &Path, right: &Path) -> Result<TrackRecord> {
        let l = read_grey(left)?;
        let r = read_grey(right)?;
        let e = self.estimator.estimate(&l, &r).map_err(|e| match e {
            MarkerCubeError::Image { reason, .. } => MarkerCubeError::Image { path: left.to_owned(), reason },
            other => other,
        })?;
        Ok(record_of(self.estimator.cube(), &e))
    }
}

/// `rpar track --calib C --cube K --left L --right R --json`.
pub fn track_pair(calib: &Path, cube: &Path, left: &Path, right: &Path) -> Result<TrackRecord> {
    TrackSession::open(calib, cube)?.track_files(left, right)
}

/// `rpar track --calib C --cube K --left-dir DL --right-dir DR`: writes one JSON
/// line per pair (sorted file names) to `out`; returns the number of pairs.
pub fn track_dirs(calib: &Path, cube: &Path, left_dir: &Path, right_dir: &Path, out: &mut dyn Write) -> Result<usize> {
    let mut session = TrackSession::open(calib, cube)?;
    let mut folders = ImagePairFolders::open(left_dir, right_dir)?;
    let mut n = 0;
    while let Some(frame) = folders.next_pair()? {
        let e = session.estimator.estimate(&frame.left, &frame.right)?;
        let rec = record_of(session.estimator.cube(), &e);
        writeln!(out, "{}", to_json_line(&rec)).map_err(|source| MarkerCubeError::Io { path: "<output>".into(), source })?;
        n += 1;
    }
    Ok(n)
}

/// The outcome of [`calibrate_dirs`] (`rpar calibrate`), printed as text or
/// one JSON object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSummary {
    /// RMS reprojection error (px) of the stereo step over both views; below
    /// 0.5 px is a good calibration, above 1 px a bad one.
    pub rms_px: f64,
    /// RMS reprojection error (px) of the left camera's intrinsics.
    pub left_rms_px: f64,
    /// RMS reprojection error (px) of the right camera's intrinsics.
    pub right_rms_px: f64,
    /// Pairs in which both images showed enough common corners.
    pub pairs_used: usize,
    /// Pairs read.
    pub pairs_total: usize,
    /// File names (left | right) of the pairs not used by the stereo step.
    pub unused_pairs: Vec<String>,
    /// Image width (px).
    pub image_width: u32,
    /// Image height (px).
    pub image_height: u32,
    /// Baseline |T| (mm).
    pub baseline_mm: f64,
    /// The written calibration file.
    pub out: String,
    /// Hints about a doubtful result (high RMS, few pairs, swapped folders).
    pub warnings: Vec<String>,
}

impl CalibrationSummary {
    /// One line of JSON.
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

impl fmt::Display for CalibrationSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.rms_px < 0.5 {
            "good"
        } else if self.rms_px < 1.0 {
            "usable; recapture for better accuracy"
        } else {
            "poor: check the board dimensions, focus and motion blur, and recapture"
        };
        writeln!(f, "wrote {}", self.out)?;
        writeln!(f, "pairs used: {} of {}", self.pairs_used, self.pairs_total)?;
        writeln!(f, "image size: {}x{} px, baseline {:.1} mm", self.image_width, self.image_height, self.baseline_mm)?;
        writeln!(f, "rms: stereo {:.3} px ({verdict}), left {:.3} px, right {:.3} px", self.rms_px, self.left_rms_px, self.right_rms_px)?;
        for p in &self.unused_pairs {
            writeln!(f, "not used (too few common corners): {p}")?;
        }
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

/// `rpar calibrate --left-dir L --right-dir R --squares 7x5 --square-mm 30
/// --marker-mm 22 --dictionary DICT_4X4_50 --out stereo.yaml`: reads the
/// image pairs of two folders (matched in sorted file-name order, as
/// [`ImagePairFolders`]), finds the board's corners, calibrates both cameras
/// and the pair ([`calibrate_stereo_views`]) and writes `out_yaml` with
/// [`StereoRig::save`] (keys `image_width`, `image_height`, `K1`, `D1`, `K2`,
/// `D2`, `R`, `T`; metres). Every image must have the size of the first.
pub fn calibrate_dirs(left_dir: &Path, right_dir: &Path, board: &CharucoBoardSpec, out_yaml: &Path) -> Result<CalibrationSummary> {
    board.validate()?;
    let folders = ImagePairFolders::open(left_dir, right_dir)?;
    let pairs = folders.pairs();
    if pairs.is_empty() {
        return Err(MarkerCubeError::Source {
            source_name: format!("{} + {}", left_dir.display(), right_dir.display()),
            reason: "no images (png, jpg, bmp, pgm, ppm, tif) in the folders".into(),
        });
    }
    let detector = CharucoDetector::new(board)?;
    let mut size: Option<(i32, i32)> = None;
    let mut views = Vec::with_capacity(pairs.len());
    for (l, r) in pairs {
        let mut pair = Vec::with_capacity(2);
        for path in [l, r] {
            let img = read_grey(path)?;
            let s = (img.cols(), img.rows());
            match size {
                None => size = Some(s),
                Some(first) if first != s => {
                    return Err(MarkerCubeError::Image {
                        path: path.clone(),
                        reason: format!("image is {}x{} px but the first one is {}x{} px", s.0, s.1, first.0, first.1),
                    });
                }
                Some(_) => {}
            }
            pair.push(detector.detect(&img)?);
        }
        let right = pair.pop().unwrap_or_default();
        let left = pair.pop().unwrap_or_default();
        views.push((left, right));
    }
    let (w, h) = size.unwrap_or((0, 0));
    let cal = calibrate_stereo_views(&views, (w.max(0) as u32, h.max(0) as u32), board)?;
    cal.rig.save(out_yaml)?;
    let unused_pairs = cal
        .pairs
        .iter()
        .zip(pairs)
        .filter(|(c, _)| !c.used)
        .map(|(_, (l, r))| format!("{} | {}", l.display(), r.display()))
        .collect();
    let mut warnings = Vec::new();
    if cal.rms_px >= 1.0 {
        warnings.push(format!("stereo RMS {:.2} px is high: check --square-mm/--marker-mm, focus, motion blur and that the pairs were captured simultaneously", cal.rms_px));
    }
    if cal.pairs_used < 10 {
        warnings.push(format!("only {} usable pairs: capture 15–30 with the board over the whole image and tilted up to ±45°", cal.pairs_used));
    }
    if cal.rig.t.x > 0.0 {
        warnings.push(format!("T.x = {:+.1} mm > 0: the right camera is left of the left one; are --left-dir and --right-dir swapped?", cal.rig.t.x * 1e3));
    }
    Ok(CalibrationSummary {
        warnings,
        rms_px: cal.rms_px,
        left_rms_px: cal.left_rms_px,
        right_rms_px: cal.right_rms_px,
        pairs_used: cal.pairs_used,
        pairs_total: pairs.len(),
        unused_pairs,
        image_width: cal.rig.image_width,
        image_height: cal.rig.image_height,
        baseline_mm: cal.rig.t.norm() * 1e3,
        out: out_yaml.display().to_string(),
    })
}

/// Writes the printable board ([`CharucoBoardSpec::printable_image`]: squares
/// of `width_px / squares_x` px, white margin of half a square) as an image
/// file, format from the extension (PNG recommended). Print it at 100 %
/// scale and measure a square: the calibration needs the printed sizes.
pub fn write_board_png(board: &CharucoBoardSpec, width_px: i32, path: &Path) -> Result<()> {
    let img = board.printable_image(width_px)?;
    write_image(path, &img)
}
