//! The pick-and-place task section (RON), as read by
//! [`InteractionMode::load_task_section`](rpar_sdk::InteractionMode::load_task_section).
//! Lengths in mm and angles in degrees, named in the fields; converted to SI
//! on reading.
//!
//! ```ron
//! PickPlaceSection(
//!     start_mm: (300.0, -150.0, 250.0),
//!     goal_mm: (300.0, 150.0, 250.0),
//!     cfv: Sweep(radius_mm: 40.0, step_mm: 5.0, strokes_mm: [[(300.0, -150.0, 250.0), (300.0, 150.0, 250.0)]]),
//!     control_points_mm: [(320.0, 0.0, 300.0)],
//!     cylinder: (radius_mm: 30.0, height_mm: 120.0, origin_offset_mm: 65.0),
//!     obstacles: [Obstacle(name: "block", shape: Box(size_mm: (80.0, 80.0, 150.0)), xyz_mm: (300.0, 0.0, 75.0))],
//! )
//! ```

use nalgebra::Point3;
pub use rpar_mode_kit::section::{ObstacleMm as Obstacle, ObstacleShape, point_mm};
use serde::{Deserialize, Serialize};

/// How the CFV is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum CfvSpec {
    /// Explicit sphere centres (eq. 4.1).
    Spheres {
        /// r0 (mm).
        radius_mm: f64,
        /// Centres cᵢ (mm, in B).
        centres_mm: Vec<(f64, f64, f64)>,
    },
    /// A recorded demonstration: polylines swept by the probe, sampled every
    /// `step_mm` (as the tracker would at camera rate), one sphere per sample.
    Sweep {
        /// r0 (mm).
        radius_mm: f64,
        /// Sampling step along each stroke (mm).
        step_mm: f64,
        /// Strokes, each a polyline (mm, in B).
        strokes_mm: Vec<Vec<(f64, f64, f64)>>,
    },
}

/// The swept model's size (eq. 4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CylinderSpec {
    /// r (mm).
    pub radius_mm: f64,
    /// h (mm).
    pub height_mm: f64,
    /// Distance of o from the gripper frame towards the flange (mm).
    pub origin_offset_mm: f64,
    /// Rings of characteristic points (default 3).
    pub rings: usize,
    /// Points per ring (default 16; 3 × 16 + 2 × 8 cap points = 64).
    pub around: usize,
}

impl Default for CylinderSpec {
    fn default() -> Self {
        Self { radius_mm: 40.0, height_mm: 150.0, origin_offset_mm: 65.0, rings: crate::cylinder::DEFAULT_RINGS, around: crate::cylinder::DEFAULT_AROUND }
    }
}

/// Which edits are allowed (a study profile may forbid modification, §6.6).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Operations {
    /// Insert, delete and move control points.
    pub modify: bool,
    /// Undo and redo.
    pub undo: bool,
}

impl Default for Operations {
    fn default() -> Self {
        Self { modify: true, undo: true }
    }
}

/// The whole section. Unknown fields are errors (a misspelt field must not
/// be silently ignored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PickPlaceSection {
    /// Start point (mm, in B): where the object is picked.
    pub start_mm: (f64, f64, f64),
    /// Goal point (mm, in B).
    pub goal_mm: (f64, f64, f64),
    /// The collision-free volume.
    pub cfv: CfvSpec,
    /// Control points between start and goal (mm, in B).
    #[serde(default)]
    pub control_points_mm: Vec<(f64, f64, f64)>,
    /// The swept model.
    #[serde(default)]
    pub cylinder: CylinderSpec,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Extra link pairs excluded from the self-collision check.
    #[serde(default)]
    pub excluded_pairs: Vec<(usize, usize)>,
    /// IK seed for the start configuration (deg); default: mid-range.
    #[serde(default)]
    pub ik_seed_deg: Option<Vec<f64>>,
    /// Allowed edits.
    #[serde(default)]
    pub operations: Operations,
}


impl CfvSpec {
    /// r0 (m) and the sphere centres (m).
    pub fn spheres(&self) -> (f64, Vec<Point3<f64>>) {
        match self {
            CfvSpec::Spheres { radius_mm, centres_mm } => (radius_mm * 1e-3, centres_mm.iter().map(|&c| point_mm(c)).collect()),
            CfvSpec::Sweep { radius_mm, step_mm, strokes_mm } => {
                let step = (step_mm * 1e-3).max(1e-4);
                let mut out = Vec::new();
                for stroke in strokes_mm {
                    let pts: Vec<Point3<f64>> = stroke.iter().map(|&c| point_mm(c)).collect();
                    if let Some(first) = pts.first() {
                        out.push(*first);
                    }
                    for w in pts.windows(2) {
                        let d = w[1] - w[0];
                        let n = ((d.norm() / step).ceil() as usize).clamp(1, 1_000_000);
                        out.extend((1..=n).map(|k| w[0] + d * (k as f64 / n as f64)));
                    }
                }
                (radius_mm * 1e-3, out)
            }
        }
    }
}

#[cfg(test)]
mod mesh_tests {
    use super::*;

    fn closed(t: &[[u32; 3]]) -> bool {
        let mut edges = std::collections::HashMap::new();
        for f in t {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        edges.values().all(|&n| n == 2)
    }

    #[test]
    fn obstacle_meshes_are_closed_and_placed() {
        let at = |shape| Obstacle { name: "o".into(), shape, xyz_mm: (300.0, 0.0, 125.0), rpy_deg: (0.0, 0.0, 90.0) };
        let (v, t) = at(ObstacleShape::Box { size_mm: (80.0, 40.0, 250.0) }).mesh();
        assert_eq!((v.len(), t.len()), (8, 12));
        assert!(closed(&t));
        // Turned 90° about z: the 80 mm side lies along y.
        let ys: Vec<f64> = v.iter().map(|p| p.y).collect();
        assert!(ys.iter().all(|y| (y.abs() - 0.04).abs() < 1e-12), "{ys:?}");
        for shape in [ObstacleShape::Cylinder { radius_mm: 30.0, height_mm: 100.0 }, ObstacleShape::Sphere { radius_mm: 50.0 }] {
            let (v, t) = at(shape).mesh();
            let centre = Point3::new(0.3, 0.0, 0.125);
            assert!(v.iter().all(|p| (p - centre).norm() <= 0.06 + 1e-12));
            assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
        }
        let (_, t) = at(ObstacleShape::Cylinder { radius_mm: 30.0, height_mm: 100.0 }).mesh();
        assert!(closed(&t));
    }
}
