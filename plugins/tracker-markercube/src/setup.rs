//! The commissioning steps of [`crate::MarkerCubeTracker`] run on its own
//! frames ([`rpar_sdk::setup`]): each frame the tracker polls is also handed
//! to the running step, which keeps what it needs (the fiducial's
//! detections, the raw cube pose, the cube markers' detections), reports a
//! live line, and solves with [`crate::commission`] once it has read its
//! frames.

use nalgebra::Isometry3;
use opencv::core::Mat;
use rpar_sdk::setup::{SetupFile, SetupOutcome, SetupProgress, SetupStep, SetupStepKind};

use crate::commission::{calibrate_cube_frames, calibrate_tip, register};
use crate::cube::CubeModel;
use crate::detect::{Detection, Detector};
use crate::error::Result;
use crate::pose::CubeEstimate;
use crate::registration::{Fiducial, Registration};
use crate::stereo_rig::{Side, StereoRig};

/// Markers must be seen with another in this many frames before the cube
/// calibration stops warning about them.
const MIN_MARKER_VIEWS: usize = 5;

/// What a finished step changes in the tracker.
pub(crate) enum Apply {
    /// A new registration `T_C_B`.
    Registration(Registration),
    /// A new cube model (refined markers or tip).
    Cube(CubeModel),
}

enum Collected {
    Probe(Vec<[Vec<Detection>; 2]>),
    Tip(Vec<Isometry3<f64>>),
    Register { fiducial: Fiducial, detector: Box<Detector>, frames: Vec<(String, [Vec<Detection>; 2])> },
}

/// A running (or finished) step.
pub(crate) struct SetupRun {
    run: u64,
    kind: SetupStepKind,
    needed: usize,
    read: usize,
    useful: usize,
    live: String,
    collected: Collected,
    outcome: Option<std::result::Result<SetupOutcome, String>>,
}

impl SetupRun {
    /// Starts `step` for a tracker of `cube`.
    pub(crate) fn new(run: u64, step: &SetupStep, cube: &CubeModel) -> Result<Self> {
        let collected = match step {
            SetupStep::CalibrateProbe { .. } => Collected::Probe(Vec::new()),
            SetupStep::CalibrateTip { .. } => Collected::Tip(Vec::new()),
            SetupStep::Register { fiducial, .. } => {
                if cube.index_of(fiducial.id).is_some() {
                    return Err(crate::error::MarkerCubeError::Invalid {
                        what: "registration",
                        reason: format!("fiducial id {} is a marker of the cube: print a marker of another id", fiducial.id),
                    });
                }
                Collected::Register { fiducial: Fiducial::from(fiducial), detector: Box::new(Detector::new(&cube.dictionary)?), frames: Vec::new() }
            }
        };
        Ok(Self { run, kind: step.kind(), needed: step.frames().max(1), read: 0, useful: 0, live: step.kind().instruction().to_owned(), collected, outcome: None })
    }

    /// The progress as the SDK reports it.
    pub(crate) fn progress(&self) -> SetupProgress {
        SetupProgress { run: self.run, step: self.kind, frames_read: self.read, frames_useful: self.useful, frames_needed: self.needed, live: self.live.clone(), outcome: self.outcome.clone() }
    }

    /// Whether the step is still reading frames.
    pub(crate) fn running(&self) -> bool {
        self.outcome.is_none()
    }

    /// Takes one frame (its images and the tracker's raw estimate); once the
    /// step has read its frames, solves it and returns what to apply.
    pub(crate) fn observe(&mut self, rig: &StereoRig, cube: &CubeModel, left: &Mat, right: &Mat, est: &CubeEstimate) -> Option<Apply> {
        if !self.running() {
            return None;
        }
        self.read += 1;
        if let Err(e) = self.collect(rig, left, right, est) {
            self.outcome = Some(Err(e.to_string()));
            return None;
        }
        if self.read < self.needed {
            return None;
        }
        match self.solve(rig, cube) {
            Ok((outcome, apply)) => {
                self.live = format!("done: {} useful of {} pairs", self.useful, self.read);
                self.outcome = Some(Ok(outcome));
                Some(apply)
            }
            Err(e) => {
                self.live = format!("failed after {} pairs", self.read);
                self.outcome = Some(Err(e.to_string()));
                None
            }
        }
    }

    fn collect(&mut self, rig: &StereoRig, left: &Mat, right: &Mat, est: &CubeEstimate) -> Result<()> {
        let (read, needed) = (self.read, self.needed);
        match &mut self.collected {
            Collected::Probe(frames) => {
                let mut ids: Vec<i32> = est.detections.iter().flatten().map(|d| d.id).collect();
                ids.sort_unstable();
                ids.dedup();
                if ids.len() >= 2 {
                    frames.push(est.detections.clone());
                    self.useful += 1;
                }
                self.live = format!("{} of {read} pairs show two or more markers ({needed} pairs in all)", self.useful);
            }
            Collected::Tip(poses) => {
                if let Some(p) = est.pose {
                    poses.push(p);
                    self.useful += 1;
                }
                let turned = poses.first().map_or(0.0, |p0| poses.iter().map(|p| p.rotation.angle_to(&p0.rotation)).fold(0.0, f64::max).to_degrees());
                self.live = format!("cube tracked in {} of {read} pairs, turned {turned:.0}° so far ({needed} pairs in all)", self.useful);
            }
            Collected::Register { fiducial, detector, frames } => {
                let id = fiducial.id;
                let l = detector.detect(left, rig.camera(Side::Left), None, &|i| i == id)?;
                let r = detector.detect(right, rig.camera(Side::Right), None, &|i| i == id)?;
                if !l.is_empty() || !r.is_empty() {
                    self.useful += 1;
                }
                frames.push((format!("pair {read}"), [l, r]));
                self.live = match register(rig, fiducial, frames) {
                    Ok(rep) => format!(
                        "fiducial {id} seen in {} of {read} pairs ({} stereo): base spread {:.2} mm, reprojection {:.2} px",
                        rep.frames_seen, rep.frames_stereo, rep.base_spread_mm, rep.reprojection_px
                    ),
                    Err(_) => format!("fiducial {id} not seen yet ({read} pairs read, {needed} in all)"),
                };
            }
        }
        Ok(())
    }

    fn solve(&self, rig: &StereoRig, cube: &CubeModel) -> Result<(SetupOutcome, Apply)> {
        Ok(match &self.collected {
            Collected::Probe(frames) => {
                let report = calibrate_cube_frames(rig, cube, frames, cube.markers.first().map_or(0, |m| m.id), MIN_MARKER_VIEWS)?;
                let model = report.model.clone();
                let file = SetupFile { option: "cube".into(), file_name: "cube.json".into(), contents: model.to_json().into_bytes() };
                (SetupOutcome { summary: report.to_string(), files: vec![file], registration: None }, Apply::Cube(model))
            }
            Collected::Tip(poses) => {
                let report = calibrate_tip(poses, &cube.tip)?;
                let model = CubeModel { tip: report.tip_t.into(), ..cube.clone() };
                let file = SetupFile { option: "cube".into(), file_name: "cube.json".into(), contents: model.to_json().into_bytes() };
                (SetupOutcome { summary: report.to_string(), files: vec![file], registration: None }, Apply::Cube(model))
            }
            Collected::Register { fiducial, frames, .. } => {
                let report = register(rig, fiducial, frames)?;
                let json = serde_json::to_string_pretty(&report.registration).unwrap_or_default();
                let file = SetupFile { option: "registration".into(), file_name: "registration.json".into(), contents: json.into_bytes() };
                let t_c_b = report.registration.t_c_b.clone();
                (SetupOutcome { summary: report.to_string(), files: vec![file], registration: Some(t_c_b) }, Apply::Registration(report.registration))
            }
        })
    }
}
