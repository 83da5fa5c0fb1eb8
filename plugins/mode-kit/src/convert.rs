//! nalgebra ↔ parry (glam) conversions. parry 0.31 uses `glamx` math; the
//! rest of rpar uses nalgebra. Everything crossing into parry goes through here.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose3, Rot3, Vec3};

/// A nalgebra vector as a glam vector.
pub fn vec3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A nalgebra point as a glam vector.
pub fn point3(p: &Point3<f64>) -> Vec3 {
    Vec3::new(p.x, p.y, p.z)
}

/// A nalgebra isometry as a parry pose.
pub fn pose(iso: &Isometry3<f64>) -> Pose3 {
    let q = iso.rotation.quaternion();
    Pose3::from_parts(vec3(&iso.translation.vector), Rot3::from_xyzw(q.i, q.j, q.k, q.w))
}

/// A parry pose as a nalgebra isometry.
pub fn isometry(p: &Pose3) -> Isometry3<f64> {
    let r = p.rotation;
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    Isometry3::from_parts(Translation3::new(p.translation.x, p.translation.y, p.translation.z), q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip_and_transform_alike() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let p = pose(&iso);
        let x = Point3::new(0.7, 0.8, 0.9);
        let a = iso * x;
        let b = p.transform_point(point3(&x));
        assert!((a.x - b.x).abs() + (a.y - b.y).abs() + (a.z - b.z).abs() < 1e-12);
        let back = isometry(&p);
        assert!((back.to_homogeneous() - iso.to_homogeneous()).norm() < 1e-12);
    }
}
