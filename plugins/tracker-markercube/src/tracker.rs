//! The `tracker/stereo-marker-cube` provider: a [`StereoSource`] feeding the
//! [`CubePoseEstimator`], One-Euro filtering, drop-out hold and the
//! camera-to-base registration; the newest left image, undistorted to a
//! pinhole model, as the AR background ([`Tracker::camera_view`]).

use std::sync::{Arc, Mutex};

use nalgebra::Isometry3;
use opencv::core::{self, Mat, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;
use rpar_sdk::{CameraView, Frame, PinholeIntrinsics, Pose, TrackedPose, Tracker, TrackerError, TrackerStatus};

use crate::camera::CameraModel;

use crate::cube::CubeModel;
use crate::error::{MarkerCubeError, Result};
use crate::filter::PoseFilter;
use crate::pose::{CubeEstimate, CubePoseEstimator};
use crate::registration::Registration;
use crate::sources::StereoSource;
use crate::stereo_rig::StereoRig;

/// Undistorts one camera's images to the pinhole model with the same focal
/// lengths and principal point (skew dropped): `cv::initUndistortRectifyMap`
/// once (fixed-point `CV_16SC2` maps), `cv::remap` (bilinear) per image.
pub struct PinholeUndistorter {
    width: i32,
    height: i32,
    intrinsics: PinholeIntrinsics,
    map1: Mat,
    map2: Mat,
}

impl std::fmt::Debug for PinholeUndistorter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PinholeUndistorter").field("size", &(self.width, self.height)).field("intrinsics", &self.intrinsics).finish()
    }
}

impl PinholeUndistorter {
    /// The maps of `cam` for `width × height` images.
    pub fn new(cam: &CameraModel, width: u32, height: u32) -> Result<Self> {
        let (w, h) = (i32::try_from(width).unwrap_or(i32::MAX), i32::try_from(height).unwrap_or(i32::MAX));
        let k = f64_mat(cam.matrix().transpose().as_slice(), 3)?;
        let d = f64_mat(&cam.distortion.coeffs, 1)?;
        let intrinsics = PinholeIntrinsics { fx: cam.fx, fy: cam.fy, cx: cam.cx, cy: cam.cy };
        let new_k = f64_mat(&[cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0], 3)?;
        let (mut map1, mut map2) = (Mat::default(), Mat::default());
        opencv::calib3d::init_undistort_rectify_map(&k, &d, &core::no_array(), &new_k, Size::new(w, h), core::CV_16SC2, &mut map1, &mut map2)
            .map_err(MarkerCubeError::cv("calib3d::initUndistortRectifyMap"))?;
        Ok(Self { width: w, height: h, intrinsics, map1, map2 })
    }

    /// The pinhole model of the undistorted images.
    pub fn intrinsics(&self) -> PinholeIntrinsics {
        self.intrinsics
    }

    /// `true` when `img` has the size the maps were made for.
    pub fn fits(&self, img: &Mat) -> bool {
        img.cols() == self.width && img.rows() == self.height
    }

    /// The undistorted image (same type as `img`; black outside the lens' view).
    pub fn undistort(&self, img: &Mat) -> Result<Mat> {
        if !self.fits(img) {
            return Err(MarkerCubeError::Invalid {
                what: "undistort",
                reason: format!("image is {}×{}, the maps are for {}×{}", img.cols(), img.rows(), self.width, self.height),
            });
        }
        let mut out = Mat::default();
        imgproc::remap(img, &mut out, &self.map1, &self.map2, imgproc::INTER_LINEAR, core::BORDER_CONSTANT, Scalar::all(0.0))
            .map_err(MarkerCubeError::cv("imgproc::remap"))?;
        Ok(out)
    }

    /// The undistorted 8-bit grey image as a [`CameraView`].
    pub fn view(&self, grey: &Mat, sequence: u64) -> Result<CameraView> {
        if grey.typ() != core::CV_8UC1 {
            return Err(MarkerCubeError::Invalid { what: "camera view", reason: "expects an 8-bit grey image".into() });
        }
        let out = self.undistort(grey)?;
        let data = out.data_bytes().map_err(MarkerCubeError::cv("Mat::data_bytes"))?;
        Ok(CameraView {
            width: self.width.unsigned_abs(),
            height: self.height.unsigned_abs(),
            grey: Arc::new(data.to_vec()),
            intrinsics: self.intrinsics,
            sequence,
        })
    }
}

/// A row-major CV_64F matrix of `rows` rows.
fn f64_mat(values: &[f64], rows: i32) -> Result<Mat> {
    let m = Mat::from_slice(values).map_err(MarkerCubeError::cv("Mat::from_slice"))?;
    let m = m.reshape(1, rows).map_err(MarkerCubeError::cv("Mat::reshape"))?;
    m.try_clone().map_err(MarkerCubeError::cv("Mat::clone"))
}

/// The camera-view cache: undistortion maps (built on first use) and the last view.
#[derive(Default)]
struct ViewCache {
    undistorter: Option<PinholeUndistorter>,
    view: Option<CameraView>,
}

/// The stereo marker-cube tracker.
pub struct MarkerCubeTracker {
    source: Box<dyn StereoSource>,
    estimator: CubePoseEstimator,
    /// Pose filter (`None`: raw poses).
    pub filter: Option<PoseFilter>,
    registration: Option<Registration>,
    /// How long (s) a lost pose is held (flagged stale) before `poll` returns `None`.
    pub hold_s: f64,
    /// Largest plausible tip speed (m/s) of the hand-held probe. A pose solved
    /// without any marker seen by both cameras (single-view IPPE, open to the
    /// planar flip) whose tip would have moved faster than this (plus 20 mm)
    /// since the last raw pose of the previous 0.5 s is rejected as an outlier.
    pub max_mono_tip_speed: f64,
    last_good: Option<TrackedPose>,
    last_estimate: Option<CubeEstimate>,
    /// The last accepted raw `T_C_T` and its time.
    last_raw: Option<(f64, Isometry3<f64>)>,
    status: TrackerStatus,
    ended: bool,
    /// Stamp of the last source frame (a decrease means the source looped).
    last_source_stamp: Option<f64>,
    /// The newest left image and its sequence number.
    latest_left: Option<Mat>,
    sequence: u64,
    view: Mutex<ViewCache>,
    /// The running or last finished commissioning step.
    setup: Option<crate::setup::SetupRun>,
    /// Steps started so far (numbers the runs).
    setup_runs: u64,
}

impl std::fmt::Debug for MarkerCubeTracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MarkerCubeTracker").field("source", &self.source.name()).field("status", &self.status).finish()
    }
}

impl MarkerCubeTracker {
    /// A tracker of `cube` on `rig` fed by `source`.
    pub fn new(rig: StereoRig, cube: CubeModel, source: Box<dyn StereoSource>) -> Result<Self> {
        Ok(Self {
            source,
            estimator: CubePoseEstimator::new(rig, cube)?,
            filter: Some(PoseFilter::default()),
            registration: None,
            hold_s: 0.5,
            max_mono_tip_speed: 2.0,
            last_good: None,
            last_estimate: None,
            last_raw: None,
            status: TrackerStatus::Idle,
            ended: false,
            last_source_stamp: None,
            latest_left: None,
            sequence: 0,
            view: Mutex::new(ViewCache::default()),
            setup: None,
            setup_runs: 0,
        })
    }

    /// Sets the stored camera-to-base registration (§3.3.4).
    pub fn set_registration(&mut self, registration: Option<Registration>) {
        self.registration = registration;
    }

    /// The estimate of the last processed frame (markers, reprojection error,
    /// timing); its `pose` is `None` also when the tracker rejected a
    /// single-view pose as an implausible jump (see [`Self::max_mono_tip_speed`]).
    pub fn last_estimate(&self) -> Option<&CubeEstimate> {
        self.last_estimate.as_ref()
    }

    /// The estimator.
    pub fn estimator_mut(&mut self) -> &mut CubePoseEstimator {
        &mut self.estimator
    }

    /// The number of the newest image (0 before the first one, +1 per frame).
    pub fn image_sequence(&self) -> u64 {
        self.sequence
    }

    /// The newest left image, undistorted ([`Tracker::camera_view`] with the error).
    pub fn try_camera_view(&self) -> Result<Option<CameraView>> {
        let Some(left) = self.latest_left.as_ref() else { return Ok(None) };
        let mut cache = self.view.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(v) = cache.view.as_ref().filter(|v| v.sequence == self.sequence) {
            return Ok(Some(v.clone()));
        }
        if cache.undistorter.is_none() {
            let rig = self.estimator.rig();
            cache.undistorter = Some(PinholeUndistorter::new(&rig.left, rig.image_width, rig.image_height)?);
        }
        let Some(u) = cache.undistorter.as_ref() else { return Ok(None) };
        let grey;
        let img = if left.typ() == core::CV_8UC1 {
            left
        } else {
            grey = crate::detect::to_grey(left)?;
            &grey
        };
        let v = u.view(img, self.sequence)?;
        cache.view = Some(v.clone());
        Ok(Some(v))
    }

    fn tip_pose(&self, t_c_t: &Isometry3<f64>) -> std::result::Result<Pose, TrackerError> {
        let tip = Pose::new(Frame::Camera, Frame::Tip, self.estimator.cube().tip_pose(t_c_t));
        match &self.registration {
            Some(r) => r.to_base(&tip).map_err(TrackerError::from),
            None => Ok(tip),
        }
    }

    /// Uses what a finished commissioning step measured from now on.
    fn apply_setup(&mut self, apply: Option<crate::setup::Apply>) {
        match apply {
            Some(crate::setup::Apply::Registration(r)) => self.registration = Some(r),
            Some(crate::setup::Apply::Cube(model)) => {
                let options = self.estimator.options;
                match CubePoseEstimator::new(self.estimator.rig().clone(), model) {
                    Ok(mut e) => {
                        e.options = options;
                        self.estimator = e;
                        self.last_raw = None;
                        if let Some(f) = self.filter.as_mut() {
                            f.reset();
                        }
                    }
                    Err(err) => self.status = TrackerStatus::Failed(err.to_string()),
                }
            }
            None => {}
        }
    }

    fn hold(&mut self, now: f64) -> Option<TrackedPose> {
        let last = self.last_good.as_ref()?;
        let since = now - last.stamp;
        self.status = TrackerStatus::Lost { since_s: since.max(0.0) };
        (since <= self.hold_s).then(|| TrackedPose { stale: true, ..last.clone() })
    }
}

impl Tracker for MarkerCubeTracker {
    /// The last pair's estimate (cube pose and tip in C, markers, RMS
    /// reprojection error), before the speed gate's hold and the filter.
    fn last_measurement(&self) -> Option<rpar_sdk::Measurement> {
        let e = self.last_estimate.as_ref()?;
        Some(crate::cli::record_of(self.estimator.cube(), e))
    }

    fn source_ended(&self) -> bool {
        self.ended
    }

    fn poll(&mut self, now: f64) -> std::result::Result<Option<TrackedPose>, TrackerError> {
        if self.ended {
            return Ok(self.hold(now));
        }
        let frame = match self.source.next_pair() {
            Ok(Some(f)) => f,
            Ok(None) => {
                self.ended = true;
                let held = self.hold(now);
                if self.last_good.is_none() {
                    self.status = TrackerStatus::Idle;
                }
                return Ok(held);
            }
            Err(e) => {
                self.status = TrackerStatus::Failed(e.to_string());
                return Err(e.into());
            }
        };
        if let (Some(now_s), Some(last_s)) = (frame.stamp, self.last_source_stamp)
            && now_s < last_s
        {
            // The source started over (a looping replay): do not smooth or
            // predict the ROI across the jump back to the start.
            if let Some(f) = self.filter.as_mut() {
                f.reset();
            }
            self.estimator.reset();
            self.last_raw = None;
        }
        self.last_source_stamp = frame.stamp;
        let est = self.estimator.estimate(&frame.left, &frame.right);
        if let (Ok(e), Some(run)) = (&est, self.setup.as_mut()) {
            let apply = run.observe(self.estimator.rig(), self.estimator.cube(), &frame.left, &frame.right, e);
            self.apply_setup(apply);
        }
        self.latest_left = Some(frame.left);
        self.sequence += 1;
        let est = match est {
            Ok(e) => e,
            Err(e) => {
                self.status = TrackerStatus::Failed(e.to_string());
                return Err(e.into());
            }
        };
        let mono = est.stereo_markers.is_empty();
        let mut pose = est.pose;
        let confidence = est.confidence;
        self.last_estimate = Some(est);
        if let (true, Some(p), Some((t0, last))) = (mono, pose.as_ref(), self.last_raw.as_ref()) {
            let dt = now - t0;
            if (0.0..=0.5).contains(&dt) {
                let cube = self.estimator.cube();
                let jump = (cube.tip_pose(p).translation.vector - cube.tip_pose(last).translation.vector).norm();
                if jump > self.max_mono_tip_speed * dt + 0.020 {
                    pose = None;
                    self.estimator.reset();
                    if let Some(e) = self.last_estimate.as_mut() {
                        e.pose = None;
                        e.confidence = 0.0;
                    }
                }
            }
        }
        if let Some(p) = pose {
            self.last_raw = Some((now, p));
        }
        let Some(raw) = pose else {
            if let Some(f) = self.filter.as_mut() {
                // Do not smooth across a gap longer than the filter allows.
                if self.last_good.as_ref().is_some_and(|l| now - l.stamp > f.reset_after_s) {
                    f.reset();
                }
            }
            return Ok(self.hold(now));
        };
        let filtered = match self.filter.as_mut() {
            Some(f) => f.update(now, raw),
            None => raw,
        };
        let tp = TrackedPose { stamp: now, tip: self.tip_pose(&filtered)?, confidence, stale: false };
        self.status = TrackerStatus::Tracking;
        self.last_good = Some(tp.clone());
        Ok(Some(tp))
    }

    fn status(&self) -> TrackerStatus {
        self.status.clone()
    }

    fn registration(&self) -> Option<Pose> {
        self.registration.as_ref().map(|r| r.t_c_b.clone())
    }

    /// The newest left image undistorted to the pinhole model of `K1` (skew
    /// dropped); computed on the first call after each new frame, then cached.
    /// `None` before the first frame or if the image does not fit the rig.
    fn camera_view(&self) -> Option<CameraView> {
        self.try_camera_view().ok().flatten()
    }

    fn setup_steps(&self) -> Vec<rpar_sdk::setup::SetupStepKind> {
        use rpar_sdk::setup::SetupStepKind;
        vec![SetupStepKind::CalibrateProbe, SetupStepKind::CalibrateTip, SetupStepKind::Register]
    }

    fn begin_setup(&mut self, step: rpar_sdk::setup::SetupStep) -> std::result::Result<(), TrackerError> {
        self.setup_runs += 1;
        self.setup = Some(crate::setup::SetupRun::new(self.setup_runs, &step, self.estimator.cube()).map_err(|e| TrackerError::Config(e.to_string()))?);
        Ok(())
    }

    fn setup_progress(&self) -> Option<rpar_sdk::setup::SetupProgress> {
        self.setup.as_ref().map(crate::setup::SetupRun::progress)
    }

    fn cancel_setup(&mut self) {
        if self.setup.as_ref().is_some_and(crate::setup::SetupRun::running) {
            self.setup = None;
        }
    }
}
