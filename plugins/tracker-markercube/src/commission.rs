//! Commissioning a cell from recorded stereo pairs: the registration of the
//! robot base (§3.3.4), the cube's self-calibration (§3.2.1) and the pivot
//! calibration of the probe tip, each as a report with its residuals and
//! warnings (the library side of `rpar register`, `rpar calibrate-cube` and
//! `rpar calibrate-tip`).
//!
//! Every step reads frames from any [`StereoSource`] (image folders, a
//! recording of `rpar record`, live cameras, the synthetic renderer) and
//! refuses input that cannot determine its result with a typed error
//! ([`MarkerCubeError::TooFewViews`], [`MarkerCubeError::Degenerate`]).

use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;

use crate::calibration::{CubeCalibration, Pivot, calibrate_cube, marker_pose, mean_pose, pivot_calibration};
use crate::cube::{CubeModel, DictionaryName, local_square};
use crate::detect::{Detection, Detector};
use crate::error::{MarkerCubeError, Result};
use crate::pose::CubePoseEstimator;
use crate::registration::{Fiducial, Registration};
use crate::sources::StereoSource;
use crate::stereo_rig::{Side, StereoRig};

/// The most frames a step reads from a source that never ends (a camera).
pub const DEFAULT_MAX_FRAMES: usize = 300;

/// Frames whose fiducial pose deviates from the median by more than this
/// many times the median deviation are rejected (robust to a few bad
/// detections, tight enough to keep a blurred frame out).
const OUTLIER_FACTOR: f64 = 4.0;
/// Deviations below these never count as outliers (the noise floor of one
/// frame: sub-millimetre, a fraction of a degree).
const OUTLIER_FLOOR_M: f64 = 0.0005;
const OUTLIER_FLOOR_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;

/// The outcome of [`register`].
#[derive(Clone, Debug, Serialize)]
pub struct RegistrationReport {
    /// The registration `T_C_B` (mean fiducial pose of the kept frames · `T_M_B`).
    pub registration: Registration,
    /// Pairs read.
    pub frames_total: usize,
    /// Pairs in which the fiducial was found.
    pub frames_seen: usize,
    /// Of those, pairs in which both cameras saw it.
    pub frames_stereo: usize,
    /// Pairs kept after the outlier rejection.
    pub frames_used: usize,
    /// Labels of the pairs rejected as outliers.
    pub rejected: Vec<String>,
    /// RMS distance (mm) of the kept frames' fiducial positions from the mean.
    pub spread_mm: f64,
    /// RMS angle (deg) of the kept frames' fiducial orientations from the mean.
    pub spread_deg: f64,
    /// RMS distance (mm) of the robot base origin as each kept frame places it
    /// from where the mean places it (what the AR overlay inherits).
    pub base_spread_mm: f64,
    /// RMS reprojection error (px) of the fiducial's corners under the mean pose.
    pub reprojection_px: f64,
    /// Hints about a doubtful result.
    pub warnings: Vec<String>,
}

/// The outcome of [`calibrate_cube_frames`].
#[derive(Clone, Debug, Serialize)]
pub struct CubeReport {
    /// The refined model (sides, dictionary and tip kept).
    #[serde(skip_serializing)]
    pub model: CubeModel,
    /// Pairs read.
    pub frames_total: usize,
    /// Pairs showing two or more markers, used by the refinement.
    pub frames_used: usize,
    /// RMS reprojection error (px) over all corners.
    pub rms_px: f64,
    /// Per marker id: frames it was seen in, its RMS reprojection error (px)
    /// and how far the refinement moved it from the initial model (mm, deg).
    pub markers: Vec<MarkerReport>,
    /// Hints about a doubtful result (markers seen too rarely, high residuals).
    pub warnings: Vec<String>,
}

/// One marker of a [`CubeReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerReport {
    /// ArUco id.
    pub id: i32,
    /// Used frames that showed it.
    pub frames: usize,
    /// RMS reprojection error of its corners (px).
    pub rms_px: f64,
    /// Translation from the initial model to the refined one (mm).
    pub moved_mm: f64,
    /// Rotation from the initial model to the refined one (deg).
    pub moved_deg: f64,
}

/// The outcome of [`calibrate_tip`].
#[derive(Clone, Debug, Serialize)]
pub struct TipReport {
    /// The tip in the cube frame T (m).
    pub tip_t: [f64; 3],
    /// The pivot point in the camera frame C (m).
    pub pivot_c: [f64; 3],
    /// RMS residual (mm) of `R_i·tip + t_i − pivot` over the kept poses.
    pub rms_mm: f64,
    /// Pairs read.
    pub frames_total: usize,
    /// Pairs in which the cube was tracked.
    pub poses_tracked: usize,
    /// Poses kept after the outlier rejection.
    pub poses_used: usize,
    /// Largest angle (deg) between a kept pose and their mean orientation.
    pub rotation_deg: f64,
    /// Distance (mm) from the previous tip of the cube model.
    pub moved_mm: f64,
    /// Hints about a doubtful result.
    pub warnings: Vec<String>,
}

/// Reads up to `max_frames` pairs of `source` and hands each to `each` with its label.
fn for_each_pair(source: &mut dyn StereoSource, max_frames: usize, mut each: impl FnMut(&str, &opencv::core::Mat, &opencv::core::Mat) -> Result<()>) -> Result<usize> {
    let mut n = 0;
    while n < max_frames {
        let Some(frame) = source.next_pair()? else { break };
        each(&frame.label, &frame.left, &frame.right)?;
        n += 1;
    }
    Ok(n)
}

fn rotation_angle(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// The registration `T_C_B` from the fiducial's detections in many pairs:
/// `T_C_M` per pair (stereo where both cameras see it), the frames whose pose
/// deviates from the median by more than [`OUTLIER_FACTOR`]× the median
/// deviation dropped, the rest averaged (chordal mean), composed with `T_M_B`.
pub fn register(rig: &StereoRig, fiducial: &Fiducial, frames: &[(String, [Vec<Detection>; 2])]) -> Result<RegistrationReport> {
    if !(fiducial.side_m.is_finite() && fiducial.side_m > 0.0 && fiducial.t_m_b.is_finite()) {
        return Err(MarkerCubeError::Invalid { what: "registration", reason: format!("fiducial {}: side {} m and T_M_B must be finite, side > 0", fiducial.id, fiducial.side_m) });
    }
    let mut seen: Vec<(usize, Isometry3<f64>)> = Vec::new();
    let mut stereo = 0;
    for (k, (_, dets)) in frames.iter().enumerate() {
        let l = dets[0].iter().find(|d| d.id == fiducial.id);
        let r = dets[1].iter().find(|d| d.id == fiducial.id);
        if let Some(p) = marker_pose(rig, fiducial.side_m, l, r) {
            stereo += usize::from(l.is_some() && r.is_some());
            seen.push((k, p));
        }
    }
    if seen.is_empty() {
        return Err(MarkerCubeError::TooFewViews {
            step: "registration",
            needed: 1,
            got: 0,
            hint: format!("fiducial marker {} ({} mm) is not seen in any of the {} pairs; check its id, size and dictionary", fiducial.id, fiducial.side_m * 1e3, frames.len()),
        });
    }
    // Robust mean: median deviations from the plain mean, then from the inliers' mean.
    let mut kept: Vec<usize> = (0..seen.len()).collect();
    let mut mean = mean_pose(&seen.iter().map(|s| s.1).collect::<Vec<_>>()).unwrap_or_else(Isometry3::identity);
    for _ in 0..2 {
        let dt: Vec<f64> = seen.iter().map(|(_, p)| (p.translation.vector - mean.translation.vector).norm()).collect();
        let dr: Vec<f64> = seen.iter().map(|(_, p)| rotation_angle(p, &mean)).collect();
        let lim_t = (OUTLIER_FACTOR * median(kept.iter().map(|&i| dt[i]).collect())).max(OUTLIER_FLOOR_M);
        let lim_r = (OUTLIER_FACTOR * median(kept.iter().map(|&i| dr[i]).collect())).max(OUTLIER_FLOOR_RAD);
        kept = (0..seen.len()).filter(|&i| dt[i] <= lim_t && dr[i] <= lim_r).collect();
        if kept.is_empty() {
            // Every frame disagrees with every other: keep them all, the spread says so.
            kept = (0..seen.len()).collect();
        }
        mean = mean_pose(&kept.iter().map(|&i| seen[i].1).collect::<Vec<_>>()).unwrap_or(mean);
    }
    let t_m_b = fiducial.t_m_b.iso;
    let base = mean * t_m_b;
    let registration = Registration::from_fiducial(&rpar_sdk::Pose::new(rpar_sdk::Frame::Camera, rpar_sdk::Frame::Marker, mean), &fiducial.t_m_b)?;
    let spread_mm = 1e3 * rms(kept.iter().map(|&i| (seen[i].1.translation.vector - mean.translation.vector).norm()));
    let spread_deg = rms(kept.iter().map(|&i| rotation_angle(&seen[i].1, &mean))).to_degrees();
    let base_spread_mm = 1e3 * rms(kept.iter().map(|&i| ((seen[i].1 * t_m_b).translation.vector - base.translation.vector).norm()));
    // Reprojection of the fiducial's corners under the mean pose.
    let local = local_square(fiducial.side_m);
    let mut errors = Vec::new();
    for &i in &kept {
        let dets = &frames[seen[i].0].1;
        for side in Side::BOTH {
            if let Some(d) = dets[side.index()].iter().find(|d| d.id == fiducial.id) {
                for (c, px) in local.iter().zip(&d.pixels) {
                    if let Some(p) = rig.project(side, &mean.transform_point(c)) {
                        errors.push((p - px).norm());
                    }
                }
            }
        }
    }
    let rejected: Vec<String> = (0..seen.len()).filter(|i| !kept.contains(i)).map(|i| frames[seen[i].0].0.clone()).collect();
    let mut warnings = Vec::new();
    if stereo == 0 {
        warnings.push("the fiducial was never seen by both cameras: the registration rests on single views (depth is the weak axis); place it where both see it".to_owned());
    }
    if kept.len() < 5 {
        warnings.push(format!("only {} frame(s) used: record 10–30 pairs with the fiducial still", kept.len()));
    }
    if base_spread_mm > 2.0 {
        warnings.push(format!("the frames place the robot base {base_spread_mm:.1} mm apart (RMS): the fiducial or the cameras moved, or the fiducial is small and far"));
    }
    Ok(RegistrationReport {
        registration,
        frames_total: frames.len(),
        frames_seen: seen.len(),
        frames_stereo: stereo,
        frames_used: kept.len(),
        rejected,
        spread_mm,
        spread_deg,
        base_spread_mm,
        reprojection_px: rms(errors.into_iter()),
        warnings,
    })
}

/// [`register`] on the pairs of `source` (at most `max_frames`): the fiducial
/// is detected in the full images with the cube's dictionary `dictionary`.
pub fn register_source(rig: &StereoRig, fiducial: &Fiducial, dictionary: &DictionaryName, source: &mut dyn StereoSource, max_frames: usize) -> Result<RegistrationReport> {
    let detector = Detector::new(dictionary)?;
    let mut frames = Vec::new();
    let id = fiducial.id;
    for_each_pair(source, max_frames, |label, l, r| {
        let left = detector.detect(l, rig.camera(Side::Left), None, &|i| i == id)?;
        let right = detector.detect(r, rig.camera(Side::Right), None, &|i| i == id)?;
        frames.push((label.to_owned(), [left, right]));
        Ok(())
    })?;
    register(rig, fiducial, &frames)
}

/// The cube self-calibration of a sequence ([`calibrate_cube`]) with a
/// per-marker report; markers seen in fewer than `min_views` used frames are
/// warned about (their refined pose rests on little data).
pub fn calibrate_cube_frames(rig: &StereoRig, initial: &CubeModel, frames: &[[Vec<Detection>; 2]], dominant: i32, min_views: usize) -> Result<CubeReport> {
    let cal: CubeCalibration = calibrate_cube(rig, initial, frames, dominant)?;
    let mut warnings = Vec::new();
    let markers: Vec<MarkerReport> = cal
        .model
        .markers
        .iter()
        .zip(&initial.markers)
        .map(|(m, m0)| MarkerReport {
            id: m.id,
            frames: cal.observations.get(&m.id).copied().unwrap_or(0),
            rms_px: cal.marker_rms_px.get(&m.id).copied().unwrap_or(f64::NAN),
            moved_mm: 1e3 * (m.pose.translation.vector - m0.pose.translation.vector).norm(),
            moved_deg: m.pose.rotation.angle_to(&m0.pose.rotation).to_degrees(),
        })
        .collect();
    for m in &markers {
        if m.frames < min_views {
            warnings.push(format!("marker {} was seen with another marker in only {} frame(s) (want ≥ {min_views}): turn the cube so it faces the cameras more often", m.id, m.frames));
        }
        if m.rms_px > 1.0 {
            warnings.push(format!("marker {}: RMS reprojection {:.2} px is high (a bent or badly printed marker?)", m.id, m.rms_px));
        }
        if m.moved_mm > 5.0 || m.moved_deg > 5.0 {
            warnings.push(format!("marker {} moved {:.1} mm / {:.1}° from the initial model: check the model's ids and layout", m.id, m.moved_mm, m.moved_deg));
        }
    }
    Ok(CubeReport { model: cal.model, frames_total: frames.len(), frames_used: cal.frames_used, rms_px: cal.rms_px, markers, warnings })
}

/// [`calibrate_cube_frames`] on the pairs of `source` (full-image detection of the cube's markers).
pub fn calibrate_cube_source(rig: &StereoRig, initial: &CubeModel, dominant: i32, min_views: usize, source: &mut dyn StereoSource, max_frames: usize) -> Result<CubeReport> {
    let est = CubePoseEstimator::new(rig.clone(), initial.clone())?;
    let mut frames = Vec::new();
    let total = for_each_pair(source, max_frames, |_, l, r| {
        let left = est.detect(Side::Left, l, None)?;
        let right = est.detect(Side::Right, r, None)?;
        frames.push([left, right]);
        Ok(())
    })?;
    let mut report = calibrate_cube_frames(rig, initial, &frames, dominant, min_views)?;
    report.frames_total = total;
    Ok(report)
}

/// Fewest tracked poses a pivot calibration accepts.
pub const MIN_PIVOT_POSES: usize = 10;

/// Pivot calibration of the tip from tracked cube poses `T_C_T`: solved,
/// poses whose residual exceeds 3× the median (at least 1 mm) dropped, solved
/// again. Fewer than [`MIN_PIVOT_POSES`] poses, or a motion that does not
/// rotate about two axes, is refused.
pub fn calibrate_tip(poses: &[Isometry3<f64>], previous_tip: &Vector3<f64>) -> Result<TipReport> {
    if poses.len() < MIN_PIVOT_POSES {
        return Err(MarkerCubeError::TooFewViews {
            step: "pivot calibration",
            needed: MIN_PIVOT_POSES,
            got: poses.len(),
            hint: "track the probe for a few seconds while tilting it about its resting tip".into(),
        });
    }
    let residuals = |p: &Pivot, set: &[Isometry3<f64>]| -> Vec<f64> {
        set.iter().map(|t| (t.transform_point(&Point3::from(p.tip_t)) - p.pivot_c).norm()).collect()
    };
    let first = pivot_calibration(poses)?;
    let res = residuals(&first, poses);
    let lim = (3.0 * median(res.clone())).max(0.001);
    let kept: Vec<Isometry3<f64>> = poses.iter().zip(&res).filter(|(_, r)| **r <= lim).map(|(p, _)| *p).collect();
    // Solve again without the outliers, unless too few would be left.
    let used = if kept.len() >= MIN_PIVOT_POSES { kept } else { poses.to_vec() };
    let pivot = if used.len() < poses.len() { pivot_calibration(&used)? } else { first };
    let mean = mean_pose(&used).unwrap_or_else(Isometry3::identity);
    let rotation_deg = used.iter().map(|p| rotation_angle(p, &mean)).fold(0.0, f64::max).to_degrees();
    let rms_mm = 1e3 * rms(residuals(&pivot, &used).into_iter());
    let mut warnings = Vec::new();
    if rotation_deg < 15.0 {
        warnings.push(format!("the probe turned only ±{rotation_deg:.0}° about its tip: tilt it by 20–40° in every direction for a well-conditioned tip"));
    }
    if rms_mm > 1.0 {
        warnings.push(format!("RMS residual {rms_mm:.2} mm: the tip slipped during the pivot motion, or the cube calibration is off"));
    }
    Ok(TipReport {
        tip_t: pivot.tip_t.into(),
        pivot_c: pivot.pivot_c.coords.into(),
        rms_mm,
        frames_total: poses.len(),
        poses_tracked: poses.len(),
        poses_used: used.len(),
        rotation_deg,
        moved_mm: 1e3 * (pivot.tip_t - previous_tip).norm(),
        warnings,
    })
}

/// [`calibrate_tip`] on the cube poses tracked in the pairs of `source`.
pub fn calibrate_tip_source(rig: &StereoRig, cube: &CubeModel, source: &mut dyn StereoSource, max_frames: usize) -> Result<TipReport> {
    let mut est = CubePoseEstimator::new(rig.clone(), cube.clone())?;
    let mut poses = Vec::new();
    let total = for_each_pair(source, max_frames, |_, l, r| {
        if let Some(p) = est.estimate(l, r)?.pose {
            poses.push(p);
        }
        Ok(())
    })?;
    let mut report = match calibrate_tip(&poses, &cube.tip) {
        Err(MarkerCubeError::TooFewViews { step, needed, got, .. }) => {
            return Err(MarkerCubeError::TooFewViews {
                step,
                needed,
                got,
                hint: format!("the cube was tracked in {got} of {total} pairs; keep it in view of both cameras while pivoting"),
            });
        }
        other => other?,
    };
    report.frames_total = total;
    Ok(report)
}
