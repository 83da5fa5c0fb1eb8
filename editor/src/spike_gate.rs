//! Tracker outliers never move the robot (issue 18): a fresh pose whose tip
//! lies farther from the last accepted one than a hand-held probe can move
//! in the time between them is held back as a possible wrong-pose spike;
//! only a second pose near it confirms the move (a real relocation, e.g.
//! after a drop-out the tracker never saw). While held back, the last
//! accepted pose stays, marked stale: the mode refuses actions on it and
//! the robot holds.

use nalgebra::Point3;
use rpar_sdk::TrackedPose;

/// The fastest a hand-held probe tip moves (m/s).
pub const MAX_PROBE_SPEED: f64 = 3.0;
/// Tracker noise and frame-time slack on every gate (m).
pub const GATE_SLACK: f64 = 0.02;

/// The gate's memory: the last accepted tip and a held-back candidate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpikeGate {
    last: Option<(f64, Point3<f64>)>,
    candidate: Option<(f64, Point3<f64>)>,
}

impl SpikeGate {
    /// Whether `pose` (fresh, finite) is accepted; a rejected pose becomes
    /// the candidate a next pose may confirm.
    pub fn admit(&mut self, pose: &TrackedPose) -> bool {
        let p = pose.tip_position();
        let reach = |from: f64| MAX_PROBE_SPEED * (pose.stamp - from).max(0.0) + GATE_SLACK;
        let ok = match (self.last, self.candidate) {
            (None, _) => true,
            (Some((t, q)), _) if (p - q).norm() <= reach(t) => true,
            (_, Some((t, c))) => (p - c).norm() <= reach(t),
            _ => false,
        };
        if ok {
            self.last = Some((pose.stamp, p));
            self.candidate = None;
        } else {
            self.candidate = Some((pose.stamp, p));
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;
    use rpar_sdk::{Frame, Pose};

    fn at(stamp: f64, x: f64) -> TrackedPose {
        TrackedPose { stamp, tip: Pose::new(Frame::Base, Frame::Tip, Isometry3::translation(x, 0.0, 0.3)), confidence: 1.0, stale: false }
    }

    #[test]
    fn a_one_frame_spike_is_held_back_and_a_confirmed_move_is_taken() {
        let mut g = SpikeGate::default();
        assert!(g.admit(&at(0.0, 0.20)), "the first pose");
        assert!(g.admit(&at(0.033, 0.25)), "1.5 m/s: a quick hand");
        assert!(!g.admit(&at(0.066, 0.75)), "0.5 m in one frame: a spike");
        assert!(g.admit(&at(0.100, 0.26)), "back where the probe is");
        // A real relocation: two poses that agree with each other.
        assert!(!g.admit(&at(0.133, 0.80)));
        assert!(g.admit(&at(0.166, 0.81)), "confirmed by the next pose");
        // After a 1 s drop-out the probe may be anywhere within 3 m/s · 1 s.
        assert!(g.admit(&at(1.166, 0.30)));
    }
}
