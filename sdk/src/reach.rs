//! What tool orientations an arm can reach, and the arm-plane geometry of a
//! 5-DOF reduced wrist (thesis §5.3.1, Fig. 5.3–5.4, eq. 5.6).

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Which tool orientations the arm reaches at a position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum ToolReach {
    /// Any orientation (a 6-or-more-axis arm): a desired pose is used as is.
    #[default]
    Full,
    /// A 5-DOF reduced wrist whose (axis-symmetric) tool axis always lies in
    /// the vertical arm plane of the tool point (Scorbot type, §5.3.1).
    ArmPlane(ArmPlane),
}

/// The arm plane Π₀ of a reduced-wrist arm: the vertical plane through a
/// point at signed lateral offset `lateral_offset` from the base axis.
///
/// With `δ = 0` it is the thesis' plane through the base axis and the point.
///
/// ```
/// use rpar_sdk::reach::ArmPlane;
/// use nalgebra::{Isometry3, Point3};
///
/// let plane = ArmPlane { base: Isometry3::identity(), lateral_offset: 0.0 };
/// let p = Point3::new(0.3, 0.0, 0.2);
/// // β = 0 points the tool axis (tip → flange) straight up.
/// let w = plane.direction(&p, 0.0).unwrap();
/// assert!((w.z - 1.0).abs() < 1e-12);
/// assert!((plane.beta_of(&p, &w).unwrap()).abs() < 1e-12);
/// assert!(plane.axes(&Point3::new(0.0, 0.0, 0.2)).is_none()); // on the base axis
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmPlane {
    /// `T_B_0`: the frame whose z-axis is the base joint's axis.
    pub base: Isometry3<f64>,
    /// Signed lateral offset k·δ of the plane from the base axis (m).
    pub lateral_offset: f64,
}

impl ArmPlane {
    /// `(r̂, n̂)` at `p` (in B): the horizontal in-plane direction away from
    /// the base axis and the plane normal, of the front branch
    /// `θ₁ = φ − asin(kδ/r)`. `None` when `p` lies inside the offset
    /// cylinder (or is not finite), where the plane is undefined.
    pub fn axes(&self, p: &Point3<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let p0 = self.base.inverse_transform_point(p);
        let r = p0.x.hypot(p0.y);
        // NaN-safe: a non-finite radius is refused as well.
        if r.is_nan() || r <= self.lateral_offset.abs() + 1e-9 {
            return None;
        }
        let t1 = p0.y.atan2(p0.x) - (self.lateral_offset / r).asin();
        let (s1, c1) = t1.sin_cos();
        let rot = self.base.rotation;
        Some((rot * Vector3::new(c1, s1, 0.0), rot * Vector3::new(-s1, c1, 0.0)))
    }

    /// Distance of `p` from the base axis (m).
    pub fn radius(&self, p: &Point3<f64>) -> f64 {
        let p0 = self.base.inverse_transform_point(p);
        p0.x.hypot(p0.y)
    }

    /// The base z-axis in B.
    pub fn up(&self) -> Vector3<f64> {
        self.base.rotation * Vector3::z()
    }

    /// Signed β of a direction `o` at `p`: `atan2(o·r̂, o·ẑ)`.
    pub fn beta_of(&self, p: &Point3<f64>, o: &Vector3<f64>) -> Option<f64> {
        let (r, _) = self.axes(p)?;
        Some(o.dot(&r).atan2(o.dot(&self.up())))
    }

    /// `W(β) = cos β ẑ + sin β r̂` at `p` (eq. 5.6).
    pub fn direction(&self, p: &Point3<f64>, beta: f64) -> Option<Vector3<f64>> {
        let (r, _) = self.axes(p)?;
        Some(self.up() * beta.cos() + r * beta.sin())
    }

    /// The EE rotation with tool axis `−W(β)` and y-axis `sigma·n̂`.
    pub fn rotation(&self, p: &Point3<f64>, beta: f64, sigma: f64) -> Option<UnitQuaternion<f64>> {
        let (r, n) = self.axes(p)?;
        let w = self.up() * beta.cos() + r * beta.sin();
        let z = -w;
        let y = n * sigma;
        let x = y.cross(&z);
        Some(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]))))
    }
}
