//! Cube pose per stereo pair: detect → refine corners → match ids →
//! triangulate + Kabsch (or per-camera IPPE when no marker is seen twice) →
//! joint LM refinement over both views → outlier-marker rejection →
//! planar-flip and plausibility checks → confidence (§3.2.1, using every
//! marker rather than the single most confident one).

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{Isometry3, Point2, Point3};
use opencv::core::{Mat, MatTraitConst, Rect};

use crate::camera::CameraModel;
use crate::cube::{CubeModel, local_square};
use crate::detect::{Detection, Detector};
use crate::error::{MarkerCubeError, Result};
use crate::fit::{Observation, Refined, information, ippe, point_sigma, refine_pose, residuals_px, robust_kabsch};
use crate::stereo_rig::{Side, StereoRig};
use crate::triangulate::triangulate;

/// Tuning of [`CubePoseEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorOptions {
    /// Detect only in a region of interest around the last pose when tracking.
    pub roi: bool,
    /// ROI margin as a fraction of the predicted cube's image size.
    pub roi_margin: f64,
    /// Largest accepted RMS reprojection error (px) of a pose.
    pub max_rms_px: f64,
    /// Huber threshold (px) of the joint refinement.
    pub huber_px: f64,
    /// A marker whose RMS error exceeds this (px) after the fit is dropped as an outlier.
    pub marker_outlier_px: f64,
    /// LM iterations.
    pub iterations: usize,
    /// Corner noise (px) of a sharp marker, whose edge points lie within
    /// [`SHARP_EDGE_RMS_PX`] of their fitted lines; a marker with a larger
    /// edge RMS (blur, a grazing view) has its corners' noise scaled up by
    /// the ratio. Propagated to [`CubeEstimate::tip_sigma_m`].
    pub corner_sigma_px: f64,
    /// A pose whose tip σ from the fit's geometry (corner noise as in
    /// [`CubeEstimate::tip_sigma_m`], before the residual scaling) exceeds
    /// this (m) is not reported: one small marker far away or seen head-on fixes the tip only
    /// to centimetres (its depth or its tilt is weakly observed), and such a
    /// pose is wrong by more than a user can see at a glance.
    pub max_tip_sigma_m: f64,
}

impl Default for EstimatorOptions {
    fn default() -> Self {
        Self { roi: true, roi_margin: 0.6, max_rms_px: 1.5, huber_px: 1.0, marker_outlier_px: 1.0, iterations: 15, corner_sigma_px: 0.1, max_tip_sigma_m: 0.004 }
    }
}

/// What the estimator found in one stereo pair.
#[derive(Clone, Debug, PartialEq)]
pub struct CubeEstimate {
    /// `T_C_T`, when found.
    pub pose: Option<Isometry3<f64>>,
    /// Ids of the markers used, sorted.
    pub markers: Vec<i32>,
    /// Ids seen by both cameras.
    pub stereo_markers: Vec<i32>,
    /// Number of corner observations used (both views).
    pub corners: usize,
    /// RMS reprojection error (px) of the used corners.
    pub reprojection_px: f64,
    /// Confidence in [0, 1].
    pub confidence: f64,
    /// Standard deviation (m) of the probe tip in C: the fit's geometry
    /// propagated from its corners' noise ([`EstimatorOptions::corner_sigma_px`],
    /// first-order, [`point_sigma`]), scaled up when the reprojection
    /// residuals show more noise than that; NaN when no fit was made.
    pub tip_sigma_m: f64,
    /// Wall time of the whole estimate (µs).
    pub solve_us: u64,
    /// `true` when detection ran in a region of interest only.
    pub used_roi: bool,
    /// The detections per camera (left, right), for display and calibration.
    pub detections: [Vec<Detection>; 2],
}

impl CubeEstimate {
    /// `true` when a pose was found.
    pub fn found(&self) -> bool {
        self.pose.is_some()
    }
}

/// The per-frame cube pose estimator (stateful only for the ROI prediction).
#[derive(Debug)]
pub struct CubePoseEstimator {
    rig: StereoRig,
    cube: CubeModel,
    detector: Detector,
    /// A second detector (same dictionary and parameters, `refine` copied
    /// from the first before each use) for the right image's thread: OpenCV's
    /// dictionary handle can be moved to a thread but not shared.
    right_detector: Detector,
    /// Options.
    pub options: EstimatorOptions,
    last: Option<Isometry3<f64>>,
}

impl CubePoseEstimator {
    /// An estimator for `cube` seen by `rig`.
    pub fn new(rig: StereoRig, cube: CubeModel) -> Result<Self> {
        let detector = Detector::new(&cube.dictionary)?;
        let right_detector = Detector::new(&cube.dictionary)?;
        Ok(Self { rig, cube, detector, right_detector, options: EstimatorOptions::default(), last: None })
    }

    /// The rig.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The cube model.
    pub fn cube(&self) -> &CubeModel {
        &self.cube
    }

    /// The detector (e.g. to switch corner refinement off for comparisons).
    pub fn detector_mut(&mut self) -> &mut Detector {
        &mut self.detector
    }

    /// Forgets the last pose (next frame detects in the full images).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Detects the cube's markers in one image (ROI-limited when `roi` is given).
    pub fn detect(&self, side: Side, img: &Mat, roi: Option<Rect>) -> Result<Vec<Detection>> {
        detect_cube_markers(&self.detector, &self.cube, self.rig.camera(side), img, roi)
    }

    fn roi(&self, side: Side, pose: &Isometry3<f64>) -> Option<Rect> {
        let h = self
            .cube
            .markers
            .iter()
            .flat_map(|m| m.corners.iter())
            .map(|c| c.coords.norm())
            .fold(0.0f64, f64::max);
        let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for sx in [-h, h] {
            for sy in [-h, h] {
                for sz in [-h, h] {
                    let p = self.rig.project(side, &pose.transform_point(&Point3::new(sx, sy, sz)))?;
                    lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
                    hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
                }
            }
        }
        let size = (hi.x - lo.x).max(hi.y - lo.y);
        let m = self.options.roi_margin * size + 16.0;
        let (x0, y0) = ((lo.x - m).floor() as i32, (lo.y - m).floor() as i32);
        let (x1, y1) = ((hi.x + m).ceil() as i32, (hi.y + m).ceil() as i32);
        Some(Rect::new(x0, y0, x1 - x0, y1 - y0))
    }

    fn check_size(&self, side: Side, img: &Mat) -> Result<()> {
        let (w, h) = (img.cols(), img.rows());
        if u32::try_from(w).ok() != Some(self.rig.image_width) || u32::try_from(h).ok() != Some(self.rig.image_height) {
            return Err(MarkerCubeError::Image {
                path: format!("<{side:?} image>").into(),
                reason: format!("image is {w}×{h}, the calibration is for {}×{}", self.rig.image_width, self.rig.image_height),
            });
        }
        Ok(())
    }

    /// Estimates `T_C_T` from one stereo pair of 8-bit grey images.
    pub fn estimate(&mut self, left: &Mat, right: &Mat) -> Result<CubeEstimate> {
        let start = Instant::now();
        self.check_size(Side::Left, left)?;
        self.check_size(Side::Right, right)?;
        let imgs = [left, right];
        let mut used_roi = false;
        let mut dets: [Vec<Detection>; 2] = [Vec::new(), Vec::new()];
        if let (true, Some(last)) = (self.options.roi, self.last) {
            for side in Side::BOTH {
                if let Some(r) = self.roi(side, &last) {
                    dets[side.index()] = self.detect(side, imgs[side.index()], Some(r))?;
                }
            }
            used_roi = !dets[0].is_empty() || !dets[1].is_empty();
        }
        if !used_roi {
            // Full-image detection of the two images in parallel (each is
            // independent; the ROI path is short enough to stay serial).
            self.right_detector.refine = self.detector.refine;
            let Self { rig, cube, detector, right_detector, .. } = &mut *self;
            let (cube, rig, detector) = (&*cube, &*rig, &*detector);
            let (left_dets, right_dets) = std::thread::scope(|scope| {
                let right = scope.spawn(move || detect_cube_markers(right_detector, cube, rig.camera(Side::Right), imgs[1], None));
                let left = detect_cube_markers(detector, cube, rig.camera(Side::Left), imgs[0], None);
                // A panic there is re-raised here, as it would be serially.
                (left, right.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            });
            dets[0] = left_dets?;
            dets[1] = right_dets?;
        }
        let mut est = self.solve(dets);
        est.used_roi = used_roi;
        self.last = est.pose;
        est.solve_us = u64::try_from(start.elapsed().as_micros()).unwrap_or(u64::MAX);
        Ok(est)
    }

    /// Solves the pose from detections (left, right) alone.
    pub fn solve(&self, dets: [Vec<Detection>; 2]) -> CubeEstimate {
        let mut est = CubeEstimate {
            pose: None,
            markers: Vec::new(),
            stereo_markers: Vec::new(),
            corners: 0,
            reprojection_px: f64::NAN,
            confidence: 0.0,
            tip_sigma_m: f64::NAN,
            solve_us: 0,
            used_roi: false,
            detections: [Vec::new(), Vec::new()],
        };
        let mut obs: Vec<Observation> = Vec::new();
        for side in Side::BOTH {
            for d in &dets[side.index()] {
                if let Some(m) = self.cube.marker(d.id) {
                    for k in 0..4 {
                        obs.push(Observation { side, marker: d.id, model: m.corners[k], normalized: d.normalized[k] });
                    }
                }
            }
        }
        // Stereo correspondences → triangulated corners.
        let mut model_pts = Vec::new();
        let mut meas_pts = Vec::new();
        for l in &dets[0] {
            let Some(r) = dets[1].iter().find(|r| r.id == l.id) else { continue };
            let Some(m) = self.cube.marker(l.id) else { continue };
            let tri: Vec<_> = (0..4).filter_map(|k| triangulate(&self.rig, l.normalized[k], r.normalized[k])).collect();
            if tri.len() == 4 && tri.iter().all(|t| t.error_left_px.max(t.error_right_px) < 3.0) {
                est.stereo_markers.push(l.id);
                for (k, t) in tri.iter().enumerate() {
                    model_pts.push(m.corners[k]);
                    meas_pts.push(t.point);
                }
            }
        }
        est.detections = dets;
        if obs.len() < 4 {
            return est;
        }
        let mut candidates: Vec<Isometry3<f64>> = Vec::new();
        if model_pts.len() >= 4
            && let Some((p, _)) = robust_kabsch(&model_pts, &meas_pts, 0.003)
        {
            candidates.push(p);
        }
        let mono_only = candidates.is_empty();
        if mono_only {
            for side in Side::BOTH {
                for d in &est.detections[side.index()] {
                    let Some(m) = self.cube.marker(d.id) else { continue };
                    let local = local_square(m.side);
                    let Ok(sols) = ippe(&local, &d.normalized) else { continue };
                    for (t_cam_m, _) in sols {
                        let t_cam_t = t_cam_m * m.pose.inverse();
                        let t_c_t = match side {
                            Side::Left => t_cam_t,
                            Side::Right => self.rig.right_from_left().inverse() * t_cam_t,
                        };
                        candidates.push(t_c_t);
                    }
                }
            }
        }
        // Pick the candidate that explains most observations (truncated squared error).
        let score = |p: &Isometry3<f64>| -> f64 { residuals_px(&self.rig, &obs, p).iter().map(|r| r.min(10.0).powi(2)).sum() };
        let mut scored: Vec<(f64, Isometry3<f64>)> = candidates.iter().map(|c| (score(c), *c)).collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        let Some(&(_, init)) = scored.first() else { return est };
        let Some(refined) = self.refine_with_outliers(&mut obs, &init) else { return est };
        // Planar-flip ambiguity: with a single marker in a single view, the
        // two IPPE branches can both fit; accept only a clear winner.
        let views: std::collections::BTreeSet<(usize, i32)> = obs.iter().map(|o| (o.side.index(), o.marker)).collect();
        if mono_only && views.len() == 1 {
            let best_rms = refined.rms_px;
            for (_, alt) in scored.iter().skip(1) {
                if alt.rotation.angle_to(&refined.pose.rotation) < 0.17 {
                    continue;
                }
                if let Some(r) = refine_pose(&self.rig, &obs, alt, self.options.iterations, self.options.huber_px)
                    && r.rms_px < 2.0 * best_rms.max(0.05)
                {
                    return est; // ambiguous
                }
            }
        }
        // The same ambiguity with a single marker seen by both cameras: the
        // 120 mm baseline hardly separates the two branches at 1–1.5 m, the
        // Kabsch pose of one triangulated square is only as good as its four
        // depths, and a view may have been dropped as an outlier above.
        // Refine both IPPE branches of every view of that marker over the
        // kept observations, keep the best, and accept only a clear winner.
        let Some(mut refined) = self.resolve_single_marker_flip(&obs, &est.detections, refined) else {
            return est; // ambiguous
        };
        if !(refined.rms_px <= self.options.max_rms_px) {
            return est;
        }
        // Every used marker must face the camera that saw it (rejects flips).
        for o in obs.iter().step_by(4) {
            let Some(m) = self.cube.marker(o.marker) else { continue };
            let n_c = refined.pose.rotation * m.normal();
            let centre = refined.pose.transform_point(&Point3::from(m.pose.translation.vector)).coords;
            let cam_centre = match o.side {
                Side::Left => nalgebra::Vector3::zeros(),
                Side::Right => -(self.rig.r.transpose() * self.rig.t),
            };
            if n_c.dot(&(cam_centre - centre)) <= 0.0 {
                return est;
            }
        }
        if refined.pose.translation.vector.z <= 0.0 {
            return est;
        }
        let sigmas: Vec<f64> = obs.iter().map(|o| self.corner_sigma_px(&est.detections, o)).collect();
        let h = information(&self.rig, &obs, &refined.pose, &sigmas);
        // The gate judges the geometry alone (corners as good as their edge
        // fits say); the reported σ is scaled up by the fit's own residuals
        // when they are larger than that noise (reduced χ², 2 per corner, 6 fitted).
        let geometric = point_sigma(&h, &refined.pose, &Point3::from(self.cube.tip));
        let chi2: f64 = refined.residuals_px.iter().zip(&sigmas).map(|(r, s)| (r / s).powi(2)).sum();
        let dof = (2 * obs.len()).saturating_sub(6).max(1) as f64;
        est.tip_sigma_m = geometric * (chi2 / dof).sqrt().max(1.0);
        if !(geometric <= self.options.max_tip_sigma_m) {
            return est;
        }
        let mut ids: Vec<i32> = obs.iter().map(|o| o.marker).collect();
        ids.sort_unstable();
        ids.dedup();
        est.markers = ids;
        est.corners = obs.len();
        est.reprojection_px = refined.rms_px;
        let n = obs.len() as f64;
        let mut conf = (1.0 - (-n / 8.0).exp()) * (-0.5 * (refined.rms_px / 0.5).powi(2)).exp();
        if est.stereo_markers.is_empty() {
            conf *= 0.5;
        }
        est.confidence = conf.clamp(0.0, 1.0);
        refined.pose.rotation.renormalize();
        est.pose = Some(refined.pose);
        est
    }

    /// For observations of a single marker detected by both cameras, the
    /// best of `refined` and both IPPE branches of each view of that marker,
    /// each refined over `obs` (both views); `None` when a clearly different
    /// rotation (the planar flip) fits nearly as well (RMS below twice the
    /// best), or when one of the two views was dropped as an outlier. More
    /// than one marker, or a marker seen by one camera only: `refined` unchanged.
    fn resolve_single_marker_flip(&self, obs: &[Observation], dets: &[Vec<Detection>; 2], refined: Refined) -> Option<Refined> {
        let id = obs.first()?.marker;
        if obs.iter().any(|o| o.marker != id) {
            return Some(refined);
        }
        // Seen by one camera only: the single-view check above handled it.
        if !Side::BOTH.iter().all(|s| dets[s.index()].iter().any(|d| d.id == id)) {
            return Some(refined);
        }
        // Both views saw it but one was dropped as an outlier: the views
        // disagree and nothing tells which one is right.
        if !Side::BOTH.iter().all(|s| obs.iter().any(|o| o.side == *s)) {
            return None;
        }
        let m = self.cube.marker(id)?;
        let local = local_square(m.side);
        let o = &self.options;
        let mut fits = vec![refined];
        for side in Side::BOTH {
            for d in dets[side.index()].iter().filter(|d| d.id == id) {
                let Ok(sols) = ippe(&local, &d.normalized) else { continue };
                for (t_cam_m, _) in sols {
                    let t_cam_t = t_cam_m * m.pose.inverse();
                    let t_c_t = match side {
                        Side::Left => t_cam_t,
                        Side::Right => self.rig.right_from_left().inverse() * t_cam_t,
                    };
                    if let Some(r) = refine_pose(&self.rig, obs, &t_c_t, o.iterations, o.huber_px) {
                        fits.push(r);
                    }
                }
            }
        }
        let best = fits.iter().enumerate().min_by(|a, b| a.1.rms_px.total_cmp(&b.1.rms_px)).map(|(k, _)| k)?;
        let best = fits.swap_remove(best);
        let limit = 2.0 * best.rms_px.max(0.05);
        let ambiguous = fits.iter().any(|r| r.pose.rotation.angle_to(&best.pose.rotation) >= 0.17 && r.rms_px < limit);
        (!ambiguous).then_some(best)
    }

    /// The corner noise (px) of observation `o`: [`EstimatorOptions::corner_sigma_px`]
    /// scaled by its detection's edge RMS beyond [`SHARP_EDGE_RMS_PX`]
    /// (unrefined corners count as 5× that RMS).
    fn corner_sigma_px(&self, dets: &[Vec<Detection>; 2], o: &Observation) -> f64 {
        let edge_rms = dets[o.side.index()]
            .iter()
            .find(|d| d.id == o.marker)
            .map_or(f64::INFINITY, |d| if d.refined && d.edge_rms_px.is_finite() { d.edge_rms_px } else { 5.0 * SHARP_EDGE_RMS_PX });
        self.options.corner_sigma_px * (edge_rms / SHARP_EDGE_RMS_PX).max(1.0)
    }

    /// Refines, then drops markers whose own RMS error is an outlier and refines again.
    fn refine_with_outliers(&self, obs: &mut Vec<Observation>, init: &Isometry3<f64>) -> Option<Refined> {
        let o = &self.options;
        let mut refined = refine_pose(&self.rig, obs, init, o.iterations, o.huber_px)?;
        for _ in 0..3 {
            let mut per: BTreeMap<(usize, i32), (f64, usize)> = BTreeMap::new();
            for (ob, r) in obs.iter().zip(&refined.residuals_px) {
                let e = per.entry((ob.side.index(), ob.marker)).or_default();
                e.0 += r * r;
                e.1 += 1;
            }
            let worst = per
                .iter()
                .map(|(k, (s, c))| (*k, (s / *c as f64).sqrt()))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match worst {
                Some((key, rms)) if rms > o.marker_outlier_px && per.len() > 1 => {
                    obs.retain(|ob| (ob.side.index(), ob.marker) != key);
                    refined = refine_pose(&self.rig, obs, &refined.pose, o.iterations, o.huber_px)?;
                }
                _ => break,
            }
        }
        Some(refined)
    }
}

/// Edge RMS (px) of the edge-line fits of a sharp marker (0.07–0.11 px on
/// the synthetic frames; 0.35–0.5 px under an 8-px motion streak).
pub const SHARP_EDGE_RMS_PX: f64 = 0.12;

/// The cube's markers in one image: detection, corner refinement, and ids
/// seen twice dropped (ambiguous).
fn detect_cube_markers(detector: &Detector, cube: &CubeModel, cam: &CameraModel, img: &Mat, roi: Option<Rect>) -> Result<Vec<Detection>> {
    let mut dets = detector.detect(img, cam, roi, &|id| cube.index_of(id).is_some())?;
    let mut count: BTreeMap<i32, usize> = BTreeMap::new();
    for d in &dets {
        *count.entry(d.id).or_default() += 1;
    }
    dets.retain(|d| count.get(&d.id) == Some(&1));
    Ok(dets)
}
