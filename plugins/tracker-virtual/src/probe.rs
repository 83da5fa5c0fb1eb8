//! The interactive virtual probe.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::{Frame, Pose, TrackedPose, Tracker, TrackerError, TrackerStatus};

/// One batch of user input since the last [`VirtualProbe::apply`], as
/// plain data: the SDK's host-input type (wheel positive: −x of B, keys
/// W/S, A/D, Q/E in the editor).
pub use rpar_sdk::ManualInput as InputDelta;

/// A probe moved by [`InputDelta`]s; its pose is in the base frame B.
#[derive(Clone, Debug)]
pub struct VirtualProbe {
    start: Isometry3<f64>,
    pose: Isometry3<f64>,
    /// Tip translation per mouse pixel (m/px).
    pub metres_per_px: f64,
    /// Rotation per mouse pixel (rad/px).
    pub radians_per_px: f64,
    /// Tip translation per wheel step (m).
    pub metres_per_wheel: f64,
    /// Key translation speed (m/s).
    pub key_speed: f64,
    /// Key rotation speed (rad/s).
    pub key_turn_speed: f64,
}

impl VirtualProbe {
    /// A probe with its tip at `start` (B), pointing down (tip z along −z of B).
    pub fn new(start: Point3<f64>) -> Self {
        let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let pose = Isometry3::from_parts(Translation3::from(start.coords), rot);
        Self {
            start: pose,
            pose,
            metres_per_px: 0.0005,
            radians_per_px: 0.005,
            metres_per_wheel: 0.01,
            key_speed: 0.2,
            key_turn_speed: 1.0,
        }
    }

    /// The current tip pose `T_B_tip`.
    pub fn pose(&self) -> Isometry3<f64> {
        self.pose
    }

    /// Applies one batch of input. Non-finite values are ignored.
    pub fn apply(&mut self, d: &InputDelta) {
        if d.reset {
            self.pose = self.start;
            return;
        }
        let fin = |v: f64| if v.is_finite() { v } else { 0.0 };
        let [mx, my] = [fin(d.mouse_px[0]), fin(d.mouse_px[1])];
        let dt = fin(d.dt).max(0.0);
        // The viewer looks along −x of B: screen right is +y, screen up is +z.
        let mut t = Vector3::zeros();
        if d.drag_translate {
            t += Vector3::new(0.0, mx, -my) * self.metres_per_px;
        }
        t += Vector3::new(-fin(d.wheel) * self.metres_per_wheel, 0.0, 0.0);
        t += Vector3::new(fin(d.keys_move[0]), fin(d.keys_move[1]), fin(d.keys_move[2])).map(|v| v.clamp(-1.0, 1.0)) * self.key_speed * dt;
        let mut r = UnitQuaternion::identity();
        if d.drag_rotate {
            r = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, my, mx) * self.radians_per_px);
        }
        let k = Vector3::new(fin(d.keys_turn[0]), fin(d.keys_turn[1]), fin(d.keys_turn[2])).map(|v| v.clamp(-1.0, 1.0));
        r = UnitQuaternion::from_scaled_axis(k * self.key_turn_speed * dt) * r;
        if t.norm() > 0.0 || r.angle() > 0.0 {
            // Rotations turn the probe about its tip, in B's axes.
            self.pose = Isometry3::from_parts(Translation3::from(self.pose.translation.vector + t), r * self.pose.rotation);
        }
    }
}

impl Tracker for VirtualProbe {
    fn manual_input(&mut self, input: &rpar_sdk::ManualInput) -> bool {
        self.apply(input);
        true
    }

    /// The probe is always seen: every poll reports its pose, fresh, whether
    /// or not input moved it (a probe held still is still tracked; a stale
    /// pose would make modes refuse every action).
    fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError> {
        Ok(Some(TrackedPose { stamp: now, tip: Pose::new(Frame::Base, Frame::Tip, self.pose), confidence: 1.0, stale: false }))
    }

    fn status(&self) -> TrackerStatus {
        TrackerStatus::Tracking
    }

    /// The virtual probe reports poses in B directly; there is no camera, so no registration.
    fn registration(&self) -> Option<Pose> {
        None
    }
}

#[cfg(test)]
mod manual_input_tests {
    use super::*;

    #[test]
    fn host_input_moves_the_probe_through_the_tracker_trait() {
        let mut tracker: Box<dyn Tracker> = Box::new(VirtualProbe::new(Point3::new(0.4, 0.0, 0.3)));
        let before = tracker.poll(0.0).unwrap().unwrap().tip_position();
        let input = rpar_sdk::ManualInput { keys_move: [0.0, 0.0, 1.0], dt: 0.5, ..Default::default() };
        assert!(tracker.manual_input(&input));
        let after = tracker.poll(0.1).unwrap().unwrap();
        assert!(!after.stale);
        // 0.2 m/s for 0.5 s along +z of B.
        assert!((after.tip_position() - before - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
    }

    #[test]
    fn a_probe_held_still_stays_fresh() {
        let mut tracker = VirtualProbe::new(Point3::new(0.4, 0.0, 0.3));
        let first = tracker.poll(0.0).unwrap().unwrap();
        for k in 1..5 {
            let again = tracker.poll(f64::from(k) * 0.03).unwrap().unwrap();
            assert!(!again.stale, "poll {k} without input");
            assert_eq!(again.tip, first.tip);
            assert_eq!(again.stamp, f64::from(k) * 0.03);
        }
    }
}
