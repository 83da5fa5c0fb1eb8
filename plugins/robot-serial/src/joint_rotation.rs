//! A joint's rotation `R_i` (body axes in the parent) at one configuration,
//! in the form the dynamics' hot loops apply it.
//!
//! The general form is the 3×3 matrix. A D-H chain has a cheaper one: when
//! the fixed origin rotates about x only (`Rx(α)`, the twist) and the joint
//! turns about its body z (or slides), `R = Rx(α) Rz(θ)` is applied as two
//! plane rotations — 8 multiplications for `R x` instead of 9 plus the
//! matrix product, 32 for `R S Rᵀ` instead of 45 — with the same result to
//! round-off.

use nalgebra::{Matrix3, Vector3};

/// What the spatial transforms need of a joint rotation.
pub trait JointRotation: Copy {
    /// No rotation.
    const IDENTITY: Self;
    /// `R x`.
    fn rotate(&self, x: &Vector3<f64>) -> Vector3<f64>;
    /// `Rᵀ x`.
    fn rotate_back(&self, x: &Vector3<f64>) -> Vector3<f64>;
    /// `R S Rᵀ` for a symmetric `S`.
    fn rotate_symmetric(&self, s: &Matrix3<f64>) -> Matrix3<f64>;
}

impl JointRotation for Matrix3<f64> {
    const IDENTITY: Self = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

    #[inline(always)]
    fn rotate(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self * x
    }

    #[inline(always)]
    fn rotate_back(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.tr_mul(x)
    }

    /// Six entries computed, three mirrored.
    #[inline(always)]
    fn rotate_symmetric(&self, s: &Matrix3<f64>) -> Matrix3<f64> {
        let r = self;
        let t = r * s;
        let e = |i: usize, j: usize| t[(i, 0)] * r[(j, 0)] + t[(i, 1)] * r[(j, 1)] + t[(i, 2)] * r[(j, 2)];
        let (m00, m01, m02, m11, m12, m22) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        Matrix3::new(m00, m01, m02, m01, m11, m12, m02, m12, m22)
    }
}

/// The twist of a D-H joint's fixed origin, `Rx(α)`, by cos α and sin α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twist {
    /// cos α.
    pub c: f64,
    /// sin α.
    pub s: f64,
}

impl Twist {
    /// α = 0.
    pub const NONE: Self = Self { c: 1.0, s: 0.0 };

    /// The twist of `rot`, if `rot` is a rotation about x (first row and
    /// column exactly e_x, as a D-H origin is built).
    pub fn of(rot: &Matrix3<f64>) -> Option<Self> {
        let ex = rot[(0, 0)] == 1.0 && rot[(0, 1)] == 0.0 && rot[(0, 2)] == 0.0 && rot[(1, 0)] == 0.0 && rot[(2, 0)] == 0.0;
        let about_x = ex && rot[(1, 1)] == rot[(2, 2)] && rot[(1, 2)] == -rot[(2, 1)];
        about_x.then(|| Self { c: rot[(1, 1)], s: rot[(2, 1)] })
    }
}

/// `R = Rx(α) Rz(θ)`: a D-H joint's rotation (θ = 0 for a prismatic joint).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRotation {
    /// The fixed twist.
    pub twist: Twist,
    /// cos θ.
    pub c: f64,
    /// sin θ.
    pub s: f64,
}

impl JointRotation for DhRotation {
    const IDENTITY: Self = Self { twist: Twist::NONE, c: 1.0, s: 0.0 };

    #[inline(always)]
    fn rotate(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let (y0, y1) = (self.c * x.x - self.s * x.y, self.s * x.x + self.c * x.y);
        let Twist { c, s } = self.twist;
        Vector3::new(y0, c * y1 - s * x.z, s * y1 + c * x.z)
    }

    #[inline(always)]
    fn rotate_back(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let Twist { c, s } = self.twist;
        let (y1, y2) = (c * x.y + s * x.z, c * x.z - s * x.y);
        Vector3::new(self.c * x.x + self.s * y1, self.c * y1 - self.s * x.x, y2)
    }

    #[inline(always)]
    fn rotate_symmetric(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        // T = Rz S Rzᵀ (the plane rotation of rows/columns 0, 1) …
        let (c, s) = (self.c, self.s);
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let (s00, s01, s11) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let t00 = cc * s00 - 2.0 * cs * s01 + ss * s11;
        let t11 = ss * s00 + 2.0 * cs * s01 + cc * s11;
        let t01 = cs * (s00 - s11) + (cc - ss) * s01;
        let t02 = c * m[(0, 2)] - s * m[(1, 2)];
        let t12 = s * m[(0, 2)] + c * m[(1, 2)];
        let t22 = m[(2, 2)];
        // … then Rx T Rxᵀ (rows/columns 1, 2).
        let Twist { c, s } = self.twist;
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let u01 = c * t01 - s * t02;
        let u02 = s * t01 + c * t02;
        let u11 = cc * t11 - 2.0 * cs * t12 + ss * t22;
        let u22 = ss * t11 + 2.0 * cs * t12 + cc * t22;
        let u12 = cs * (t11 - t22) + (cc - ss) * t12;
        Matrix3::new(t00, u01, u02, u01, u11, u12, u02, u12, u22)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn the_dh_form_equals_the_matrix_form() {
        let sym = Matrix3::new(2.0, 0.3, -0.4, 0.3, 1.5, 0.2, -0.4, 0.2, 0.9);
        let x = Vector3::new(0.7, -1.1, 0.4);
        for (alpha, theta) in [(0.0, 0.3), (std::f64::consts::FRAC_PI_2, -1.2), (-0.7, 2.9), (3.0, 0.0)] {
            let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), alpha).into_inner();
            let twist = Twist::of(&rx).expect("a rotation about x");
            let (s, c) = f64::sin_cos(theta);
            let dh = DhRotation { twist, c, s };
            let r = rx * Rotation3::from_axis_angle(&Vector3::z_axis(), theta).into_inner();
            assert!((dh.rotate(&x) - r * x).norm() < 1e-15);
            assert!((dh.rotate_back(&x) - r.transpose() * x).norm() < 1e-15);
            assert!((dh.rotate_symmetric(&sym) - r * sym * r.transpose()).norm() < 1e-14);
            assert!((r.rotate_symmetric(&sym) - r * sym * r.transpose()).norm() < 1e-14);
        }
    }

    #[test]
    fn only_a_rotation_about_x_is_a_twist() {
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.5).into_inner();
        assert_eq!(Twist::of(&ry), None);
        assert_eq!(Twist::of(&Matrix3::identity()), Some(Twist::NONE));
    }
}
