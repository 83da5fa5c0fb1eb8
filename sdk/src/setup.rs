//! Commissioning steps a [`Tracker`](crate::Tracker) runs on its own frames
//! while the editor shows the result live (the editor's cell setup panel):
//! registering the cameras to the robot base, calibrating the probe tip and
//! the probe's marker layout. A tracker lists the steps it has
//! ([`Tracker::setup_steps`](crate::Tracker::setup_steps)); the host starts
//! one, polls as usual, reads [`SetupProgress`] after each poll, and on
//! success writes the [`SetupOutcome::files`] beside the cell file and
//! stores their options in it (see [`crate::cell`]).

use serde::{Deserialize, Serialize};

use crate::cell::CellFiducial;
use crate::frame::Pose;

/// Which commissioning step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SetupStepKind {
    /// Self-calibration of the probe's marker layout.
    CalibrateProbe,
    /// Pivot calibration of the probe tip.
    CalibrateTip,
    /// Registration of the cameras to the robot base from a fiducial.
    Register,
}

impl SetupStepKind {
    /// A short name for buttons and messages.
    pub fn label(self) -> &'static str {
        match self {
            SetupStepKind::CalibrateProbe => "calibrate the probe's markers",
            SetupStepKind::CalibrateTip => "calibrate the tip",
            SetupStepKind::Register => "register the robot base",
        }
    }

    /// What the user does while the step reads frames.
    pub fn instruction(self) -> &'static str {
        match self {
            SetupStepKind::CalibrateProbe => "turn the probe slowly so that every marker is often seen together with a neighbour",
            SetupStepKind::CalibrateTip => "rest the tip in a dimple and tilt the probe 20–40° in every direction, the tip still",
            SetupStepKind::Register => "keep the fiducial still and in view of both cameras",
        }
    }
}

/// A step to start, with what it needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SetupStep {
    /// Self-calibration of the marker layout over `frames` pairs.
    CalibrateProbe {
        /// Pairs to read.
        frames: usize,
    },
    /// Pivot calibration over `frames` pairs.
    CalibrateTip {
        /// Pairs to read.
        frames: usize,
    },
    /// Registration from `fiducial` over `frames` pairs.
    Register {
        /// The fiducial lying in the cell.
        fiducial: CellFiducial,
        /// Pairs to read.
        frames: usize,
    },
}

impl SetupStep {
    /// The step's kind.
    pub fn kind(&self) -> SetupStepKind {
        match self {
            SetupStep::CalibrateProbe { .. } => SetupStepKind::CalibrateProbe,
            SetupStep::CalibrateTip { .. } => SetupStepKind::CalibrateTip,
            SetupStep::Register { .. } => SetupStepKind::Register,
        }
    }

    /// Pairs to read.
    pub fn frames(&self) -> usize {
        match self {
            SetupStep::CalibrateProbe { frames } | SetupStep::CalibrateTip { frames } | SetupStep::Register { frames, .. } => *frames,
        }
    }
}

/// A running or finished step, read after each poll.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetupProgress {
    /// Which start of a step this is (a new number at every
    /// [`begin_setup`](crate::Tracker::begin_setup)), so a host can tell a
    /// finished earlier run from the one it started.
    pub run: u64,
    /// The step.
    pub step: SetupStepKind,
    /// Pairs read so far.
    pub frames_read: usize,
    /// Of those, pairs that showed what the step needs (the fiducial, the cube, two markers).
    pub frames_useful: usize,
    /// Pairs the step reads before it solves.
    pub frames_needed: usize,
    /// One line of live feedback (e.g. the running residual).
    pub live: String,
    /// `Some` once the step has finished: its result, or why it failed.
    pub outcome: Option<Result<SetupOutcome, String>>,
}

impl SetupProgress {
    /// Fraction of the pairs read, in [0, 1].
    pub fn fraction(&self) -> f64 {
        if self.frames_needed == 0 { 1.0 } else { (self.frames_read as f64 / self.frames_needed as f64).min(1.0) }
    }
}

/// What a finished step produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetupOutcome {
    /// The report (residuals, warnings), several lines.
    pub summary: String,
    /// Files to store beside the cell file, with the tracker option naming each.
    pub files: Vec<SetupFile>,
    /// The measured `T_C_B` (registration): the tracker uses it from now on;
    /// the host draws the base axes with it.
    pub registration: Option<Pose>,
}

/// One file a step produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetupFile {
    /// The tracker option that names the file (e.g. `registration`).
    pub option: String,
    /// The file name to store it under, beside the cell (e.g. `registration.json`).
    pub file_name: String,
    /// The contents.
    pub contents: Vec<u8>,
}
