//! [`Tracker`] across the boundary.

use std::cell::Cell;
use std::marker::PhantomData;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::wire::{Answer, Remote, ServeMut};
use crate::error::TrackerError;
use crate::frame::Pose;
use crate::setup::{SetupProgress, SetupStep, SetupStepKind};
use crate::tracker::{CameraView, ManualInput, Measurement, PinholeIntrinsics, TrackedPose, Tracker, TrackerStatus};

/// Requests to a tracker.
#[derive(Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum TrackerCall {
    Poll(f64),
    Status,
    Registration,
    /// The camera view if its sequence differs from the one given.
    CameraViewSince(Option<u64>),
    LastMeasurement,
    SourceEnded,
    ManualInput(ManualInput),
    SetupSteps,
    BeginSetup(SetupStep),
    SetupProgress,
    CancelSetup,
}

/// A camera view as data.
#[derive(Serialize, Deserialize)]
struct ViewData {
    width: u32,
    height: u32,
    grey: Vec<u8>,
    intrinsics: PinholeIntrinsics,
    sequence: u64,
}

#[derive(Serialize, Deserialize)]
enum ViewReply {
    None,
    Unchanged,
    New(ViewData),
}

/// Serves a [`Tracker`].
pub struct TrackerServer;

impl ServeMut for TrackerServer {
    type Target = dyn Tracker;
    type Request = TrackerCall;
    fn answer(tracker: &mut (dyn Tracker + 'static), request: TrackerCall, _: &[Object]) -> Result<Answer, String> {
        match request {
            TrackerCall::Poll(now) => Answer::value(&tracker.poll(now)),
            TrackerCall::Status => Answer::value(&tracker.status()),
            TrackerCall::Registration => Answer::value(&tracker.registration()),
            TrackerCall::CameraViewSince(known) => Answer::value(&match tracker.camera_view() {
                None => ViewReply::None,
                Some(view) if Some(view.sequence) == known => ViewReply::Unchanged,
                Some(view) => ViewReply::New(ViewData {
                    width: view.width,
                    height: view.height,
                    grey: view.grey.as_ref().clone(),
                    intrinsics: view.intrinsics,
                    sequence: view.sequence,
                }),
            }),
            TrackerCall::LastMeasurement => Answer::value(&tracker.last_measurement()),
            TrackerCall::SourceEnded => Answer::value(&tracker.source_ended()),
            TrackerCall::ManualInput(input) => Answer::value(&tracker.manual_input(&input)),
            TrackerCall::SetupSteps => Answer::value(&tracker.setup_steps()),
            TrackerCall::BeginSetup(step) => Answer::value(&tracker.begin_setup(step)),
            TrackerCall::SetupProgress => Answer::value(&tracker.setup_progress()),
            TrackerCall::CancelSetup => Answer::value(&tracker.cancel_setup()),
        }
    }
}

/// A tracker on the other side (`Send`, not `Sync`, like the trait).
pub struct RemoteTracker {
    remote: Remote,
    view: std::sync::Mutex<Option<CameraView>>,
    _not_sync: PhantomData<Cell<()>>,
}

impl RemoteTracker {
    /// Wraps a tracker object.
    pub fn new(remote: Remote) -> Self {
        Self { remote, view: Default::default(), _not_sync: PhantomData }
    }
}

fn pose_finite(p: &Pose) -> bool {
    p.iso.translation.vector.iter().chain(p.iso.rotation.coords.iter()).all(|v| v.is_finite())
}

impl Tracker for RemoteTracker {
    fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError> {
        let pose: Option<TrackedPose> = self.remote.call::<Result<Option<TrackedPose>, TrackerError>>("poll", &TrackerCall::Poll(now))??;
        if let Some(p) = &pose
            && !(pose_finite(&p.tip) && p.stamp.is_finite() && (0.0..=1.0).contains(&p.confidence))
        {
            return Err(self.remote.fault("poll", "a non-finite pose or a confidence outside [0, 1]").into());
        }
        Ok(pose)
    }

    fn status(&self) -> TrackerStatus {
        self.remote.call("status", &TrackerCall::Status).unwrap_or_else(|f| TrackerStatus::Failed(f.to_string()))
    }

    fn registration(&self) -> Option<Pose> {
        self.remote.call::<Option<Pose>>("registration", &TrackerCall::Registration).ok().flatten().filter(pose_finite)
    }

    fn camera_view(&self) -> Option<CameraView> {
        let mut held = self.view.lock().unwrap_or_else(|e| e.into_inner());
        let known = held.as_ref().map(|v| v.sequence);
        match self.remote.call::<ViewReply>("camera_view", &TrackerCall::CameraViewSince(known)) {
            Ok(ViewReply::New(d)) if d.grey.len() as u64 == u64::from(d.width) * u64::from(d.height) => {
                *held = Some(CameraView { width: d.width, height: d.height, grey: Arc::new(d.grey), intrinsics: d.intrinsics, sequence: d.sequence });
            }
            Ok(ViewReply::Unchanged) => {}
            _ => *held = None,
        }
        held.clone()
    }

    fn last_measurement(&self) -> Option<Measurement> {
        self.remote.call("last_measurement", &TrackerCall::LastMeasurement).ok().flatten()
    }

    fn source_ended(&self) -> bool {
        self.remote.call("source_ended", &TrackerCall::SourceEnded).unwrap_or(false)
    }

    fn manual_input(&mut self, input: &ManualInput) -> bool {
        self.remote.call("manual_input", &TrackerCall::ManualInput(*input)).unwrap_or(false)
    }

    fn setup_steps(&self) -> Vec<SetupStepKind> {
        self.remote.call("setup_steps", &TrackerCall::SetupSteps).unwrap_or_default()
    }

    fn begin_setup(&mut self, step: SetupStep) -> Result<(), TrackerError> {
        self.remote.call::<Result<(), TrackerError>>("begin_setup", &TrackerCall::BeginSetup(step))?
    }

    fn setup_progress(&self) -> Option<SetupProgress> {
        self.remote.call("setup_progress", &TrackerCall::SetupProgress).ok().flatten()
    }

    fn cancel_setup(&mut self) {
        let _ = self.remote.call::<()>("cancel_setup", &TrackerCall::CancelSetup);
    }
}
