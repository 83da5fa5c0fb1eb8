//! Static obstacle primitives in the base frame B (m), as task files give
//! them (`obstacles_si`), with their distance and their parry shape.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape};
use serde::{Deserialize, Serialize};

use crate::convert;

/// A static obstacle in B (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Obstacle {
    /// A sphere.
    Sphere {
        /// Centre.
        centre: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// An oriented box.
    Cuboid {
        /// Pose of the box centre.
        pose: Isometry3<f64>,
        /// Half-extents along the box axes.
        half_extents: Vector3<f64>,
    },
    /// A cylinder along the local z-axis of `pose`.
    Cylinder {
        /// Pose of the cylinder's centre.
        pose: Isometry3<f64>,
        /// Radius.
        radius: f64,
        /// Half of the height.
        half_height: f64,
    },
    /// A capsule between two points.
    Capsule {
        /// First end.
        a: Point3<f64>,
        /// Second end.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
}

impl Obstacle {
    /// Euclidean distance from `x` to the obstacle (0 inside).
    pub fn distance(&self, x: &Point3<f64>) -> f64 {
        match self {
            Obstacle::Sphere { centre, radius } => ((x - centre).norm() - radius).max(0.0),
            Obstacle::Cuboid { pose, half_extents } => {
                let l = pose.inverse_transform_point(x).coords;
                let d = l.abs() - half_extents;
                d.map(|v| v.max(0.0)).norm()
            }
            Obstacle::Cylinder { pose, radius, half_height } => {
                let l = pose.inverse_transform_point(x);
                let radial = (l.x.hypot(l.y) - radius).max(0.0);
                let axial = (l.z.abs() - half_height).max(0.0);
                radial.hypot(axial)
            }
            Obstacle::Capsule { a, b, radius } => {
                let ab = b - a;
                let t = if ab.norm_squared() > 0.0 { ((x - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                ((x - (a + ab * t)).norm() - radius).max(0.0)
            }
        }
    }

    /// Whether every size is finite and positive and every position finite.
    pub fn is_valid(&self) -> bool {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Obstacle::Sphere { centre, radius } => finite(centre.coords.as_slice()) && *radius > 0.0 && radius.is_finite(),
            Obstacle::Cuboid { pose, half_extents } => {
                finite(pose.translation.vector.as_slice()) && finite(pose.rotation.coords.as_slice()) && half_extents.iter().all(|h| h.is_finite() && *h > 0.0)
            }
            Obstacle::Cylinder { pose, radius, half_height } => {
                finite(pose.translation.vector.as_slice()) && finite(pose.rotation.coords.as_slice()) && [*radius, *half_height].iter().all(|v| v.is_finite() && *v > 0.0)
            }
            Obstacle::Capsule { a, b, radius } => finite(a.coords.as_slice()) && finite(b.coords.as_slice()) && *radius > 0.0 && radius.is_finite(),
        }
    }

    /// The parry shape and its pose in B, for the link–obstacle checks of
    /// [`Collider`](crate::Collider).
    pub fn to_parry(&self) -> (SharedShape, Isometry3<f64>) {
        match self {
            Obstacle::Sphere { centre, radius } => (SharedShape::new(Ball::new(*radius)), Isometry3::translation(centre.x, centre.y, centre.z)),
            Obstacle::Cuboid { pose, half_extents } => (SharedShape::new(Cuboid::new(convert::vec3(half_extents))), *pose),
            Obstacle::Cylinder { pose, radius, half_height } => {
                // parry's cylinders are along y.
                let z_to_y = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
                (SharedShape::new(Cylinder::new(*half_height, *radius)), pose * Isometry3::from_parts(Translation3::identity(), z_to_y))
            }
            Obstacle::Capsule { a, b, radius } => {
                // A capsule along z of half-height |ab|/2, rotated onto ab, at the midpoint.
                let ab = b - a;
                let mid = a + ab * 0.5;
                let rot = UnitQuaternion::rotation_between(&Vector3::z(), &ab).unwrap_or_else(|| {
                    if ab.z < 0.0 { UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI) } else { UnitQuaternion::identity() }
                });
                (SharedShape::new(Capsule::new_z(0.5 * ab.norm(), *radius)), Isometry3::from_parts(Translation3::from(mid.coords), rot))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// parry's distance to the shape agrees with the closed forms.
    #[test]
    fn parry_shapes_agree_with_the_distances() {
        let obstacles = [
            Obstacle::Sphere { centre: Point3::new(0.1, 0.2, 0.3), radius: 0.05 },
            Obstacle::Cuboid {
                pose: Isometry3::from_parts(Translation3::new(0.3, -0.1, 0.2), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.9)),
                half_extents: Vector3::new(0.05, 0.1, 0.02),
            },
            Obstacle::Capsule { a: Point3::new(-0.2, 0.0, 0.1), b: Point3::new(0.1, 0.3, 0.4), radius: 0.03 },
            Obstacle::Capsule { a: Point3::new(0.0, 0.0, 0.5), b: Point3::new(0.0, 0.0, 0.1), radius: 0.03 },
            Obstacle::Cylinder {
                pose: Isometry3::from_parts(Translation3::new(0.2, 0.1, 0.3), UnitQuaternion::from_euler_angles(0.5, 0.2, -0.4)),
                radius: 0.06,
                half_height: 0.09,
            },
        ];
        for o in &obstacles {
            assert!(o.is_valid());
            let (shape, pose) = o.to_parry();
            let pose = convert::pose(&pose);
            for k in 0..200 {
                let f = f64::from(k);
                let x = Point3::new((f * 0.37).sin() * 0.5, (f * 0.71).cos() * 0.5, 0.25 + (f * 0.13).sin() * 0.4);
                let d = shape.distance_to_point(&pose, convert::point3(&x), true);
                assert!((d - o.distance(&x)).abs() < 1e-9, "{o:?} at {x:?}: parry {d} vs {}", o.distance(&x));
            }
        }
        assert!(!Obstacle::Sphere { centre: Point3::origin(), radius: -1.0 }.is_valid());
    }
}
