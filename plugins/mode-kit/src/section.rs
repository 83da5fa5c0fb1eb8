//! File-edge types of task sections shared by the modes: lengths in mm and
//! angles in deg, named so in the fields (DESIGN §7), converted to SI here.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::obstacle::Obstacle;

/// A point in B as task files write it (mm).
pub type PointMm = (f64, f64, f64);

/// A [`PointMm`] in m.
pub fn point_mm(p: PointMm) -> Point3<f64> {
    Point3::new(p.0 * 1e-3, p.1 * 1e-3, p.2 * 1e-3)
}

/// An obstacle primitive.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ObstacleShape {
    /// A box with full side lengths (mm).
    Box {
        /// Side lengths.
        size_mm: (f64, f64, f64),
    },
    /// A sphere.
    Sphere {
        /// Radius (mm).
        radius_mm: f64,
    },
    /// A cylinder along its local z.
    Cylinder {
        /// Radius (mm).
        radius_mm: f64,
        /// Height (mm).
        height_mm: f64,
    },
}

/// A static obstacle in B as task files write it (mm, deg).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Obstacle", deny_unknown_fields)]
pub struct ObstacleMm {
    /// Name, for reports.
    pub name: String,
    /// The shape.
    pub shape: ObstacleShape,
    /// Centre (mm, in B).
    pub xyz_mm: (f64, f64, f64),
    /// Roll-pitch-yaw (deg).
    #[serde(default)]
    pub rpy_deg: (f64, f64, f64),
}

impl ObstacleMm {
    /// The pose in B (SI).
    pub fn pose(&self) -> Isometry3<f64> {
        let (x, y, z) = self.xyz_mm;
        let (r, p, w) = self.rpy_deg;
        Isometry3::from_parts(
            nalgebra::Translation3::new(x * 1e-3, y * 1e-3, z * 1e-3),
            nalgebra::UnitQuaternion::from_euler_angles(r.to_radians(), p.to_radians(), w.to_radians()),
        )
    }

    /// A triangle mesh of the obstacle in B (for drawing): boxes exact,
    /// spheres and cylinders faceted (24 segments).
    pub fn mesh(&self) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let pose = self.pose();
        let (mut v, mut t): (Vec<Point3<f64>>, Vec<[u32; 3]>) = (Vec::new(), Vec::new());
        match self.shape {
            ObstacleShape::Box { size_mm: (a, b, c) } => {
                let h = Vector3::new(a, b, c) * 0.5e-3;
                for k in 0..8u32 {
                    let s = |bit: u32| if k & bit != 0 { 1.0 } else { -1.0 };
                    v.push(Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z));
                }
                // Two triangles per face, corners indexed by their sign bits.
                for f in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
                    t.push([f[0], f[1], f[2]]);
                    t.push([f[0], f[2], f[3]]);
                }
            }
            ObstacleShape::Cylinder { radius_mm, height_mm } => {
                let (r, hz, n) = (radius_mm * 1e-3, height_mm * 0.5e-3, 24u32);
                for k in 0..n {
                    let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
                    v.push(Point3::new(r * a.cos(), r * a.sin(), -hz));
                    v.push(Point3::new(r * a.cos(), r * a.sin(), hz));
                }
                v.push(Point3::new(0.0, 0.0, -hz));
                v.push(Point3::new(0.0, 0.0, hz));
                let (bottom, top) = (2 * n, 2 * n + 1);
                for k in 0..n {
                    let (a0, a1, b0, b1) = (2 * k, 2 * k + 1, 2 * ((k + 1) % n), 2 * ((k + 1) % n) + 1);
                    t.push([a0, b0, b1]);
                    t.push([a0, b1, a1]);
                    t.push([bottom, b0, a0]);
                    t.push([top, a1, b1]);
                }
            }
            ObstacleShape::Sphere { radius_mm } => {
                let (r, rings, around) = (radius_mm * 1e-3, 12u32, 24u32);
                for i in 0..=rings {
                    let polar = std::f64::consts::PI * f64::from(i) / f64::from(rings);
                    for k in 0..around {
                        let a = std::f64::consts::TAU * f64::from(k) / f64::from(around);
                        v.push(Point3::new(r * polar.sin() * a.cos(), r * polar.sin() * a.sin(), r * polar.cos()));
                    }
                }
                for i in 0..rings {
                    for k in 0..around {
                        let (p, q) = (i * around + k, i * around + (k + 1) % around);
                        t.push([p, p + around, q + around]);
                        t.push([p, q + around, q]);
                    }
                }
            }
        }
        (v.into_iter().map(|p| pose * p).collect(), t)
    }

    /// The obstacle in SI, for the modes' checks.
    pub fn to_obstacle(&self) -> Obstacle {
        let pose = self.pose();
        match self.shape {
            ObstacleShape::Box { size_mm: (a, b, c) } => Obstacle::Cuboid { pose, half_extents: Vector3::new(a, b, c) * 0.5e-3 },
            ObstacleShape::Sphere { radius_mm } => Obstacle::Sphere { centre: Point3::from(pose.translation.vector), radius: radius_mm * 1e-3 },
            ObstacleShape::Cylinder { radius_mm, height_mm } => Obstacle::Cylinder { pose, radius: radius_mm * 1e-3, half_height: height_mm * 0.5e-3 },
        }
    }

    /// The shape in rpar's SI link-shape form.
    pub fn link_shape(&self) -> rpar_sdk::robot::LinkShape {
        use rpar_sdk::robot::LinkShape;
        match self.shape {
            ObstacleShape::Box { size_mm: (a, b, c) } => LinkShape::Cuboid { half_extents: Vector3::new(a, b, c) * 0.5e-3 },
            ObstacleShape::Sphere { radius_mm } => LinkShape::Sphere { radius: radius_mm * 1e-3 },
            ObstacleShape::Cylinder { radius_mm, height_mm } => {
                LinkShape::Cylinder { radius: radius_mm * 1e-3, half_height: height_mm * 0.5e-3 }
            }
        }
    }
}
