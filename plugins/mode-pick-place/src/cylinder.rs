//! The bounding-cylinder swept model BC(o, z, r, h) (eq. 4.2–4.3), checked
//! against the CFV by characteristic points on its discretised surface.
//!
//! z is the gripper's rotation axis (z_E, pointing from the flange to the
//! tool); the origin o lies on the flange–gripper segment, `origin_offset`
//! from the gripper frame E towards the flange (65 mm in the thesis, §4.3.2);
//! the cylinder spans o … o + h·z with radius r, enclosing gripper and object.

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

use rpar_mode_kit::Cfv;

/// Default rings of characteristic points (both rims and the middle).
pub const DEFAULT_RINGS: usize = 3;
/// Default points per ring.
pub const DEFAULT_AROUND: usize = 16;

/// BC(o, z, r, h) with its surface discretisation (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundingCylinder {
    /// r (m).
    pub radius: f64,
    /// h (m).
    pub height: f64,
    /// Distance of o from E towards the flange (m).
    pub origin_offset: f64,
    /// Rings of characteristic points along the axis (≥ 2: both rims).
    pub rings: usize,
    /// Points per ring.
    pub around: usize,
    /// The characteristic points in E (computed by [`new`](Self::new)).
    local: Vec<Point3<f64>>,
}

impl BoundingCylinder {
    /// A cylinder discretised into `rings × around` lateral points (rings
    /// evenly spaced from o to o + h·z, both rims included; `around` points
    /// per ring) plus, on each cap, `⌊around/2⌋` points on the circle of
    /// radius r/2 (rotated half a step against the rim points).
    ///
    /// Point count: `rings·around + 2·⌊around/2⌋`; the default
    /// `rings = 3, around = 16` gives 3·16 + 2·8 = 64. `rings < 2` is raised
    /// to 2 and `around < 3` to 3.
    pub fn new(radius: f64, height: f64, origin_offset: f64, rings: usize, around: usize) -> Self {
        let rings = rings.max(2);
        let around = around.max(3);
        let half = around / 2;
        let mut local = Vec::with_capacity(rings * around + 2 * half);
        let z0 = -origin_offset;
        for i in 0..rings {
            let z = z0 + height * i as f64 / (rings - 1) as f64;
            for j in 0..around {
                let u = std::f64::consts::TAU * j as f64 / around as f64;
                local.push(Point3::new(radius * u.cos(), radius * u.sin(), z));
            }
        }
        for z in [z0, z0 + height] {
            for j in 0..half {
                let u = std::f64::consts::TAU * (j as f64 + 0.5) / half as f64;
                local.push(Point3::new(0.5 * radius * u.cos(), 0.5 * radius * u.sin(), z));
            }
        }
        Self { radius, height, origin_offset, rings, around, local }
    }

    /// The thesis' default: r = 40 mm, h = 150 mm, o 65 mm from E (§4.3.2),
    /// 3 rings × 16 points + 2 caps × 8 points = 64 characteristic points.
    pub fn thesis_default() -> Self {
        Self::new(0.04, 0.15, 0.065, DEFAULT_RINGS, DEFAULT_AROUND)
    }

    /// Number of characteristic points.
    pub fn point_count(&self) -> usize {
        self.local.len()
    }

    /// The characteristic points in B for the gripper pose `T_B_E`, into `out`.
    pub fn points_into(&self, t_b_e: &Isometry3<f64>, out: &mut Vec<Point3<f64>>) {
        out.clear();
        out.extend(self.local.iter().map(|p| t_b_e * p));
    }

    /// Whether every characteristic point at `T_B_E` is inside the CFV.
    pub fn inside(&self, cfv: &Cfv, t_b_e: &Isometry3<f64>) -> bool {
        self.local.iter().all(|p| cfv.contains(&(t_b_e * p)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn sixty_four_points_on_the_surface_around_the_offset_origin() {
        let bc = BoundingCylinder::thesis_default();
        assert_eq!(bc.point_count(), 64);
        let pose = Isometry3::translation(0.3, 0.0, 0.2);
        let mut pts = Vec::new();
        bc.points_into(&pose, &mut pts);
        let zmin = pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let zmax = pts.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        assert!((zmin - (0.2 - 0.065)).abs() < 1e-12);
        assert!((zmax - (0.2 - 0.065 + 0.15)).abs() < 1e-12);
        let r = pts.iter().map(|p| (p.coords - Vector3::new(0.3, 0.0, p.z)).norm()).fold(0.0, f64::max);
        assert!((r - 0.04).abs() < 1e-12);
    }

    #[test]
    fn point_count_follows_the_documented_formula() {
        for (rings, around) in [(2, 3), (3, 16), (4, 12), (5, 7)] {
            let bc = BoundingCylinder::new(0.03, 0.1, 0.05, rings, around);
            assert_eq!(bc.point_count(), rings * around + 2 * (around / 2), "{rings} × {around}");
        }
        // Lateral points on the mantle, cap points at r/2 on the two caps.
        let bc = BoundingCylinder::new(0.03, 0.1, 0.05, 3, 16);
        let mut pts = Vec::new();
        bc.points_into(&Isometry3::identity(), &mut pts);
        let (lateral, caps) = pts.split_at(48);
        assert!(lateral.iter().all(|p| ((p.x * p.x + p.y * p.y).sqrt() - 0.03).abs() < 1e-12));
        assert!(caps.iter().all(|p| ((p.x * p.x + p.y * p.y).sqrt() - 0.015).abs() < 1e-12));
        assert!(caps[..8].iter().all(|p| (p.z + 0.05).abs() < 1e-12));
        assert!(caps[8..].iter().all(|p| (p.z - 0.05).abs() < 1e-12));
    }
}
