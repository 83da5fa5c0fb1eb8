//! The recorded probe motion format (`replay`, JSON in the base frame B).

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::cube::CubeModel;
use crate::error::{MarkerCubeError, Result};


/// One recorded probe tip pose `T_B_tip` (tip frame: z along the probe, from the tip towards the cube).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedTipPose {
    /// Time (s) from the start of the recording.
    pub t: f64,
    /// Tip position in B (mm).
    pub position_mm: [f64; 3],
    /// Tip orientation in B, unit quaternion `[w, x, y, z]`.
    pub quaternion: [f64; 4],
}

impl RecordedTipPose {
    /// From `T_B_tip` (metres), rounded to 0.001 mm and 1e-7 for a compact file.
    pub fn from_isometry(t: f64, iso: &Isometry3<f64>) -> Self {
        let p = iso.translation.vector * 1e3;
        let q = iso.rotation.quaternion();
        let r = |v: f64, s: f64| (v * s).round() / s;
        Self {
            t: r(t, 1e9),
            position_mm: [r(p.x, 1e3), r(p.y, 1e3), r(p.z, 1e3)],
            quaternion: [r(q.w, 1e7), r(q.i, 1e7), r(q.j, 1e7), r(q.k, 1e7)],
        }
    }

    /// `T_B_tip` in metres (the quaternion re-normalised).
    pub fn isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.quaternion;
        let [px, py, pz] = self.position_mm;
        Isometry3::from_parts(
            Translation3::new(px * 1e-3, py * 1e-3, pz * 1e-3),
            UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z)),
        )
    }
}

/// A recorded probe motion in the robot base frame B (provider key `replay`):
/// JSON `{"fps": 30, "tip_poses_b": [{"t": s, "position_mm": [x, y, z], "quaternion": [w, x, y, z]}, …]}`,
/// times strictly increasing, quaternions of unit norm (±1e-3); an optional
/// `"description"` string says where the recording came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeRecording {
    /// Where the recording came from (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Frame rate (Hz) at which the recording is replayed.
    pub fps: f64,
    /// The tip poses `T_B_tip`, in time order.
    pub tip_poses_b: Vec<RecordedTipPose>,
}

/// Largest accepted deviation of a recorded quaternion's norm from 1.
pub const RECORDING_QUATERNION_TOLERANCE: f64 = 1e-3;

impl ProbeRecording {
    /// Reads and validates a recording; errors name the file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates recording JSON; `path` names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let rec: Self = serde_json::from_str(text).map_err(|e| MarkerCubeError::Json {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        rec.validate(path)?;
        Ok(rec)
    }

    /// Checks the frame rate, that there are poses, that times increase and
    /// every value is finite, and that quaternions have unit norm.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let bad = |reason: String| MarkerCubeError::Invalid { what: "probe recording", reason: format!("{}: {reason}", path.display()) };
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(bad(format!("fps must be in (0, 1000], got {}", self.fps)));
        }
        if self.tip_poses_b.is_empty() {
            return Err(bad("tip_poses_b is empty: a recording needs at least one pose".into()));
        }
        let mut last_t = f64::NEG_INFINITY;
        for (k, p) in self.tip_poses_b.iter().enumerate() {
            if !p.t.is_finite() || !(p.t > last_t) {
                return Err(bad(format!("tip_poses_b[{k}]: time {} s must be finite and later than the previous one ({last_t} s)", p.t)));
            }
            last_t = p.t;
            if p.position_mm.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("tip_poses_b[{k}]: position_mm {:?} is not finite", p.position_mm)));
            }
            let n = p.quaternion.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && (n - 1.0).abs() <= RECORDING_QUATERNION_TOLERANCE) {
                return Err(bad(format!(
                    "tip_poses_b[{k}]: quaternion {:?} has norm {n:.6}; expected a unit quaternion [w, x, y, z] (±{RECORDING_QUATERNION_TOLERANCE})",
                    p.quaternion
                )));
            }
        }
        Ok(())
    }

    /// Writes the recording as JSON, one pose per line.
    pub fn save(&self, path: &Path) -> Result<()> {
        let json = |v: &dyn erased::Json| v.to_json().map_err(|e| MarkerCubeError::Invalid { what: "probe recording", reason: e.to_string() });
        let mut text = String::from("{\n");
        if let Some(d) = &self.description {
            text += &format!("  \"description\": {},\n", json(d)?);
        }
        text += &format!("  \"fps\": {},\n  \"tip_poses_b\": [\n", json(&self.fps)?);
        for (k, p) in self.tip_poses_b.iter().enumerate() {
            let sep = if k + 1 < self.tip_poses_b.len() { "," } else { "" };
            text += &format!("    {}{sep}\n", json(p)?);
        }
        text += "  ]\n}\n";
        std::fs::write(path, text).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })
    }

    /// Time span (s) from the first to the last pose.
    pub fn duration(&self) -> f64 {
        match (self.tip_poses_b.first(), self.tip_poses_b.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        }
    }

    /// `T_B_tip` at time `t` (s, on the recording's clock), interpolated
    /// (linear position, slerp orientation) and clamped to the recorded span.
    pub fn sample(&self, t: f64) -> Isometry3<f64> {
        let poses = &self.tip_poses_b;
        let Some(first) = poses.first() else { return Isometry3::identity() };
        let k = poses.partition_point(|p| p.t <= t);
        if k == 0 {
            return first.isometry();
        }
        if k >= poses.len() {
            return poses[poses.len() - 1].isometry();
        }
        let (a, b) = (&poses[k - 1], &poses[k]);
        let s = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let (ia, ib) = (a.isometry(), b.isometry());
        let p = ia.translation.vector.lerp(&ib.translation.vector, s);
        let r = ia.rotation.try_slerp(&ib.rotation, s, 1e-12).unwrap_or(ia.rotation);
        Isometry3::from_parts(Translation3::from(p), r)
    }

    /// Number of frames replayed at `fps` over the recorded span.
    pub fn frames(&self) -> usize {
        (self.duration() * self.fps + 1e-6).floor() as usize + 1
    }

    /// `T_B_tip` of replayed frame `i` (time `t₀ + i/fps`).
    pub fn frame_tip_pose_b(&self, i: usize) -> Isometry3<f64> {
        let t0 = self.tip_poses_b.first().map_or(0.0, |p| p.t);
        self.sample(t0 + i as f64 / self.fps)
    }

    /// The cube poses `T_C_T = T_C_B · T_B_tip · T_tip_T` of every replayed frame.
    pub fn cube_poses_c(&self, t_c_b: &Isometry3<f64>, cube: &CubeModel) -> Vec<Isometry3<f64>> {
        let t_tip_t = Isometry3::from_parts(Translation3::from(-cube.tip), UnitQuaternion::identity());
        (0..self.frames()).map(|i| t_c_b * self.frame_tip_pose_b(i) * t_tip_t).collect()
    }
}

mod erased {
    /// Compact JSON of a serialisable value (object-safe, for [`super::ProbeRecording::save`]).
    pub trait Json {
        fn to_json(&self) -> serde_json::Result<String>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> serde_json::Result<String> {
            serde_json::to_string(self)
        }
    }
}
