//! Rotation interpolation along a path (§5.3.4.2 for a full wrist): the
//! [`SphericalCubic`], a C¹ cubic Bézier curve on the unit quaternions
//! (Shoemake's construction, evaluated by de Casteljau's algorithm with
//! slerp), with Bessel tangents for unevenly spaced keys (the linear scheme
//! uses the SDK's piecewise slerp). Keys are sign-aligned first (q and −q
//! are the same rotation), so every segment takes the shorter arc.
//! The 5-DOF β(a) profile and the ruled surface (eq. 5.6–5.7) are path
//! following's, on any interpolator's scalar profile
//! ([`Interpolator::fit_scalar`](rpar_sdk::Interpolator::fit_scalar)).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rpar_sdk::InterpError;

use crate::stamps;

/// End conditions of a [`SphericalCubic`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RotationEnds {
    /// End angular velocities from the first / last segment (one-sided).
    #[default]
    Free,
    /// Zero angular velocity at both ends (start and stop at rest, like §4.4's zero tangents).
    Zero,
}

/// Geodesic interpolation on SO(3), `a · exp(u · log(a⁻¹ b))`, taking the
/// shorter arc whatever the signs of `a` and `b`; the result has `a`'s sign at u = 0.
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    let v = (a.inverse() * b).scaled_axis();
    a * UnitQuaternion::from_scaled_axis(v * u)
}

/// A C¹ spherical cubic through unit-quaternion keys at increasing parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SphericalCubic {
    params: Vec<f64>,
    keys: Vec<UnitQuaternion<f64>>,
    /// Inner Bézier control points `(a_i, b_i)` of each segment.
    inner: Vec<(UnitQuaternion<f64>, UnitQuaternion<f64>)>,
}

impl SphericalCubic {
    /// Fits through `keys` at strictly increasing `params` (at least two).
    ///
    /// Tangents (body angular velocities) are the Bessel estimates
    /// `ω_i = (h_i v_{i−1} + h_{i−1} v_i) / (h_{i−1} + h_i)`,
    /// `v_i = log(q_i⁻¹ q_{i+1}) / h_i`; the inner control points
    /// `a_i = q_i exp(ω_i h_i / 3)`, `b_i = q_{i+1} exp(−ω_{i+1} h_i / 3)`
    /// make the angular velocity continuous at the keys.
    ///
    /// ```
    /// use nalgebra::{UnitQuaternion, Vector3};
    /// use rpar_interp_spline::orientation::{RotationEnds, SphericalCubic};
    /// let keys = [UnitQuaternion::identity(), UnitQuaternion::from_euler_angles(0.3, 0.0, 1.0)];
    /// let q = SphericalCubic::fit(&[0.0, 1.0], &keys, RotationEnds::Free).unwrap();
    /// assert!(q.eval(1.0).angle_to(&keys[1]) < 1e-12);
    /// ```
    pub fn fit(params: &[f64], keys: &[UnitQuaternion<f64>], ends: RotationEnds) -> Result<Self, InterpError> {
        let dummy = vec![0.0; keys.len()];
        stamps::validate_params(params, &dummy, "spherical cubic", 2)?;
        let mut q: Vec<UnitQuaternion<f64>> = Vec::with_capacity(keys.len());
        for (index, k) in keys.iter().enumerate() {
            let c = k.quaternion().coords;
            if !c.iter().all(|v| v.is_finite()) || !(c.norm() > 0.0) {
                return Err(InterpError::NotFinite { index });
            }
            let mut k = UnitQuaternion::new_normalize(Quaternion::from(c));
            // Shortest arc: align signs with the previous key.
            if let Some(prev) = q.last()
                && prev.coords.dot(&k.coords) < 0.0 {
                    k = UnitQuaternion::new_unchecked(-k.into_inner());
                }
            q.push(k);
        }
        let n = q.len();
        let h: Vec<f64> = params.windows(2).map(|w| w[1] - w[0]).collect();
        let v: Vec<Vector3<f64>> = (0..n - 1).map(|i| (q[i].inverse() * q[i + 1]).scaled_axis() / h[i]).collect();
        let omega: Vec<Vector3<f64>> = (0..n)
            .map(|i| {
                if i == 0 || i == n - 1 {
                    match ends {
                        RotationEnds::Zero => Vector3::zeros(),
                        RotationEnds::Free => v[if i == 0 { 0 } else { n - 2 }],
                    }
                } else {
                    (v[i - 1] * h[i] + v[i] * h[i - 1]) / (h[i - 1] + h[i])
                }
            })
            .collect();
        let inner = (0..n - 1)
            .map(|i| {
                (
                    q[i] * UnitQuaternion::from_scaled_axis(omega[i] * (h[i] / 3.0)),
                    q[i + 1] * UnitQuaternion::from_scaled_axis(-omega[i + 1] * (h[i] / 3.0)),
                )
            })
            .collect();
        Ok(Self {
            params: params.to_vec(),
            keys: q,
            inner,
        })
    }

    /// The keys after sign alignment.
    pub fn keys(&self) -> &[UnitQuaternion<f64>] {
        &self.keys
    }

    /// The key parameters.
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// The rotation at `s` (clamped to the parameter range). Its sign is
    /// continuous along the curve (aligned with the keys).
    pub fn eval(&self, s: f64) -> UnitQuaternion<f64> {
        let n = self.keys.len();
        let s = if s.is_nan() { self.params[0] } else { s.clamp(self.params[0], self.params[n - 1]) };
        let i = self.params.partition_point(|&t| t <= s).saturating_sub(1).min(n - 2);
        let u = (s - self.params[i]) / (self.params[i + 1] - self.params[i]);
        let (q0, q3) = (&self.keys[i], &self.keys[i + 1]);
        let (a, b) = &self.inner[i];
        let p01 = slerp(q0, a, u);
        let p12 = slerp(a, b, u);
        let p23 = slerp(b, q3, u);
        let p012 = slerp(&p01, &p12, u);
        let p123 = slerp(&p12, &p23, u);
        let r = slerp(&p012, &p123, u);
        // Keep the quaternion sign continuous: align with the key geodesic.
        let reference = slerp(q0, q3, u);
        if reference.coords.dot(&r.coords) < 0.0 {
            UnitQuaternion::new_unchecked(-r.into_inner())
        } else {
            r
        }
    }

    /// Body angular velocity `dθ/ds` (rad per unit s) at `s`, by a central
    /// difference (one-sided at the ends).
    pub fn angular_velocity(&self, s: f64) -> Vector3<f64> {
        let (t0, t1) = (self.params[0], self.params[self.params.len() - 1]);
        let h = 1e-6 * (t1 - t0);
        let (a, b) = ((s - h).max(t0), (s + h).min(t1));
        if !(b > a) {
            return Vector3::zeros();
        }
        (self.eval(a).inverse() * self.eval(b)).scaled_axis() / (b - a)
    }
}
