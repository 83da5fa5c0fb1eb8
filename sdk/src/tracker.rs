//! The [`Tracker`] plugin kind: where the probe is.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::TrackerError;
use crate::frame::Pose;

/// One tracked probe pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackedPose {
    /// Time of the measurement (s, on the host's monotonic session clock).
    pub stamp: f64,
    /// Pose of the probe tip frame (z along the probe), in the base frame B
    /// when the tracker is registered, otherwise in the camera frame C.
    pub tip: Pose,
    /// Confidence in [0, 1] (1: many corners, sub-pixel reprojection error).
    pub confidence: f64,
    /// `true` when no new measurement arrived and this is the last good pose held.
    pub stale: bool,
}

impl TrackedPose {
    /// The tip position.
    pub fn tip_position(&self) -> Point3<f64> {
        Point3::from(self.tip.translation())
    }
}

/// What a tracker is doing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TrackerStatus {
    /// Not started or source not opened yet.
    Idle,
    /// Delivering poses.
    Tracking,
    /// Running, but the probe is not visible.
    Lost {
        /// Seconds since the last good pose.
        since_s: f64,
    },
    /// The source failed; the message says why.
    Failed(String),
}

/// A source of probe poses (camera tracker, mouse probe, replayed log).
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::{TrackerError, TrackerStatus};
///
/// /// Replays a list of poses, one per poll.
/// struct Replay { poses: Vec<TrackedPose>, next: usize }
/// impl Tracker for Replay {
///     fn poll(&mut self, _now: f64) -> Result<Option<TrackedPose>, TrackerError> {
///         let p = self.poses.get(self.next).cloned();
///         self.next += 1;
///         Ok(p)
///     }
///     fn status(&self) -> TrackerStatus {
///         if self.next <= self.poses.len() { TrackerStatus::Tracking } else { TrackerStatus::Idle }
///     }
/// }
/// let mut r = Replay { poses: vec![], next: 0 };
/// assert_eq!(r.poll(0.0).unwrap(), None);
/// ```
pub trait Tracker: Send {
    /// The newest pose at host time `now` (s), or `None` when the probe is
    /// not seen. A tracker must never report an old pose as fresh: a held
    /// pose has `stale = true`.
    fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError>;

    /// Current status, for the editor's status bar.
    fn status(&self) -> TrackerStatus;

    /// The camera-to-base registration `T_C_B`, once known (§3.3.4).
    fn registration(&self) -> Option<Pose> {
        None
    }

    /// The newest image of the camera the AR view is drawn over (the left
    /// camera of a stereo rig), undistorted to a pinhole model, or `None`
    /// for trackers without a camera.
    fn camera_view(&self) -> Option<CameraView> {
        None
    }

    /// The raw measurement of the last [`poll`](Self::poll) (before any
    /// filtering or holding), for diagnostics such as `rpar track`. Default:
    /// none.
    fn last_measurement(&self) -> Option<Measurement> {
        None
    }

    /// Whether the tracker's source has ended (a finite recording or image
    /// folder played to its end): later polls only hold the last pose.
    /// Default: `false` (a live source).
    fn source_ended(&self) -> bool {
        false
    }

    /// Input from the host's mouse and keyboard, for trackers driven by the
    /// user (a virtual probe). Returns whether the tracker used it.
    fn manual_input(&mut self, _input: &ManualInput) -> bool {
        false
    }

    /// The commissioning steps this tracker runs on its own frames
    /// ([`crate::setup`]). Default: none.
    fn setup_steps(&self) -> Vec<crate::setup::SetupStepKind> {
        Vec::new()
    }

    /// Starts a commissioning step (replacing a running one): it reads the
    /// frames of the following [`poll`](Self::poll)s. Default: refused.
    fn begin_setup(&mut self, step: crate::setup::SetupStep) -> Result<(), TrackerError> {
        Err(TrackerError::Config(format!("this tracker cannot {}", step.kind().label())))
    }

    /// The running or last finished step. Default: none.
    fn setup_progress(&self) -> Option<crate::setup::SetupProgress> {
        None
    }

    /// Stops a running step; the tracker keeps its calibration as it was.
    fn cancel_setup(&mut self) {}
}

/// One frame of the host's pointer and key input, as plain data (no
/// windowing types), for [`Tracker::manual_input`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ManualInput {
    /// Mouse motion (px) `[dx right, dy down]`.
    pub mouse_px: [f64; 2],
    /// Wheel steps (positive: away from the viewer).
    pub wheel: f64,
    /// Mouse motion moves the probe in the view plane.
    pub drag_translate: bool,
    /// Mouse motion turns the probe.
    pub drag_rotate: bool,
    /// Held keys as axes in [−1, 1]: `[x, y, z]` translation in B.
    pub keys_move: [f64; 3],
    /// Held keys as axes in [−1, 1]: `[roll, pitch, yaw]` rotation.
    pub keys_turn: [f64; 3],
    /// Frame time (s).
    pub dt: f64,
    /// Put the probe back to its start pose.
    pub reset: bool,
}

/// A camera image for the AR background (§3.3.4): pixels undistorted to the
/// pinhole [`PinholeIntrinsics`], so a renderer with the same intrinsics and
/// the registration `T_C_B` overlays the virtual robot onto the real one.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraView {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Row-major 8-bit grey pixels, `width × height` of them.
    pub grey: std::sync::Arc<Vec<u8>>,
    /// The pinhole model of `grey` (no distortion left).
    pub intrinsics: PinholeIntrinsics,
    /// Increases with every new image, so viewers re-upload only on change.
    pub sequence: u64,
}

/// Pinhole intrinsics in pixels; the camera frame C has x right, y down,
/// z forward (OpenCV), and pixel (u, v) = (fx·x/z + cx, fy·y/z + cy) with
/// (0, 0) the centre of the top-left pixel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Focal length along u (px).
    pub fx: f64,
    /// Focal length along v (px).
    pub fy: f64,
    /// Principal point u (px).
    pub cx: f64,
    /// Principal point v (px).
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// Pixel of a point in C, `None` behind the camera.
    pub fn project(&self, p_c: &Point3<f64>) -> Option<(f64, f64)> {
        (p_c.z > 0.0).then(|| (self.fx * p_c.x / p_c.z + self.cx, self.fy * p_c.y / p_c.z + self.cy))
    }
}

/// One raw measurement of a tracker ([`Tracker::last_measurement`]), in the
/// camera frame C.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Whether the tracked body was found in this measurement (never a held pose).
    pub found: bool,
    /// Origin of the tracked body's frame (e.g. the marker cube's T) in C (m).
    pub position: Option<[f64; 3]>,
    /// Its rotation in C, `[w, x, y, z]`.
    pub quaternion: Option<[f64; 4]>,
    /// The probe tip in C (m).
    pub tip: Option<[f64; 3]>,
    /// Ids of the features (markers) used.
    pub markers: Vec<i32>,
    /// RMS reprojection error of the used features (px).
    pub reprojection_px: Option<f64>,
    /// Standard deviation of the tip position (m), when the tracker estimates it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_sigma_m: Option<f64>,
    /// Time the measurement took (µs).
    pub solve_us: u64,
}
