//! The [`Interpolator`] plugin kind: control points → a smooth Cartesian path.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::InterpError;
use crate::path::GeometricPath;

/// How knots are placed in the path parameter.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum KnotStamps {
    /// Proportional to cumulative chord length (eq. 4.5).
    #[default]
    ChordLength,
    /// Equally spaced ("equal data spacing", Fig. 4.6).
    Uniform,
}

/// Options of a fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct FitOptions {
    /// Knot placement.
    pub stamps: KnotStamps,
    /// Tangent dp/ds at s = 0 for clamped schemes (default: zero, §4.4).
    pub start_tangent: Option<Vector3<f64>>,
    /// Tangent dp/ds at s = 1 for clamped schemes (default: zero).
    pub end_tangent: Option<Vector3<f64>>,
}

/// Fits a [`GeometricPath`] through (or near) control points.
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::InterpError;
/// use nalgebra::{Point3, Vector3};
///
/// struct Polyline(Vec<Point3<f64>>);
/// impl GeometricPath for Polyline {
///     fn position(&self, s: f64) -> Point3<f64> {
///         let n = (self.0.len() - 1) as f64;
///         let k = ((s.clamp(0.0, 1.0) * n).floor() as usize).min(self.0.len() - 2);
///         let u = s * n - k as f64;
///         self.0[k] + (self.0[k + 1] - self.0[k]) * u
///     }
///     fn d1(&self, s: f64) -> Vector3<f64> {
///         let n = (self.0.len() - 1) as f64;
///         let k = ((s.clamp(0.0, 1.0) * n).floor() as usize).min(self.0.len() - 2);
///         (self.0[k + 1] - self.0[k]) * n
///     }
///     fn d2(&self, _s: f64) -> Vector3<f64> { Vector3::zeros() }
/// }
///
/// struct Linear;
/// impl Interpolator for Linear {
///     fn fit(&self, points: &[Point3<f64>], _o: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
///         if points.len() < 2 {
///             return Err(InterpError::TooFewPoints { scheme: "linear", needed: 2, got: points.len() });
///         }
///         Ok(Box::new(Polyline(points.to_vec())))
///     }
/// }
///
/// let path = Linear.fit(&[Point3::origin(), Point3::new(1.0, 0.0, 0.0)], &FitOptions::default()).unwrap();
/// assert!((path.arc_length() - 1.0).abs() < 1e-12);
/// assert!(Linear.fit(&[Point3::origin()], &FitOptions::default()).is_err());
/// ```
pub trait Interpolator: Send + Sync {
    /// Fits a path through `points` (in order).
    fn fit(
        &self,
        points: &[Point3<f64>],
        options: &FitOptions,
    ) -> Result<Box<dyn GeometricPath>, InterpError>;

    /// Interpolates scalar values (e.g. the EE angle β to the base z-axis,
    /// §5.3.4.2) given at increasing path parameters, with the same scheme.
    /// Returns the interpolated values at `at`.
    /// Default: evaluates [`fit_scalar`](Self::fit_scalar).
    fn interpolate_scalar(&self, params: &[f64], values: &[f64], at: &[f64]) -> Result<Vec<f64>, InterpError> {
        if at.iter().any(|a| !a.is_finite()) {
            return Err(InterpError::Unsupported("non-finite evaluation parameters"));
        }
        let profile = self.fit_scalar(params, values)?;
        Ok(at.iter().map(|&a| profile.value(a)).collect())
    }

    /// A smoothing fit of a noisy traced curve (thesis §5.3.2: the tracked
    /// probe tip sampled along a visible curve), in trace order. The path
    /// need not pass through the samples. Default: unsupported.
    fn fit_smoothing(&self, _samples: &[Point3<f64>]) -> Result<SmoothedCurve, InterpError> {
        Err(InterpError::Unsupported("a smoothing fit of a traced curve"))
    }

    /// A scalar profile through `values` at strictly increasing `params`
    /// (e.g. the EE angle β(a) along a curve, eq. 5.6), with this
    /// interpolator's scheme. Default: piecewise linear.
    fn fit_scalar(&self, params: &[f64], values: &[f64]) -> Result<Box<dyn ScalarProfile>, InterpError> {
        linear_scalar(params, values)
    }

    /// A rotation profile through unit-quaternion `keys` at strictly
    /// increasing `params` (the EE orientation along a path, §5.3.4.2 for a
    /// full wrist). Default: piecewise geodesic (slerp) between the keys.
    fn fit_rotations(&self, params: &[f64], keys: &[UnitQuaternion<f64>]) -> Result<Box<dyn RotationProfile>, InterpError> {
        piecewise_slerp(params, keys)
    }
}

/// The piecewise-linear scalar profile through `values` at strictly
/// increasing `params` (the default of [`Interpolator::fit_scalar`]).
pub fn linear_scalar(params: &[f64], values: &[f64]) -> Result<Box<dyn ScalarProfile>, InterpError> {
    validate_keys(params, values.len(), "linear scalar profile")?;
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(InterpError::NotFinite { index });
    }
    Ok(Box::new(LinearScalar { params: params.to_vec(), values: values.to_vec() }))
}

/// The piecewise geodesic (slerp) rotation profile through unit-quaternion
/// `keys` at strictly increasing `params`, the shorter arc between
/// neighbours (the default of [`Interpolator::fit_rotations`]).
pub fn piecewise_slerp(params: &[f64], keys: &[UnitQuaternion<f64>]) -> Result<Box<dyn RotationProfile>, InterpError> {
    validate_keys(params, keys.len(), "piecewise slerp")?;
    if let Some(index) = keys.iter().position(|k| !k.coords.iter().all(|c| c.is_finite())) {
        return Err(InterpError::NotFinite { index });
    }
    Ok(Box::new(PiecewiseSlerp { params: params.to_vec(), keys: keys.to_vec() }))
}

/// A fitted traced curve with the figures of the fit (see
/// [`Interpolator::fit_smoothing`]).
pub struct SmoothedCurve {
    /// The smoothed curve p(s), s ∈ [0, 1].
    pub path: Box<dyn GeometricPath>,
    /// Samples the fit used (after removing duplicates).
    pub samples_used: usize,
    /// Degrees of freedom of the fit beyond a single segment (e.g. interior
    /// knots of a smoothing spline).
    pub interior_knots: usize,
    /// Estimated noise σ of the samples about the curve (m).
    pub noise_sigma: f64,
}

impl std::fmt::Debug for SmoothedCurve {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SmoothedCurve")
            .field("length_m", &self.path.arc_length())
            .field("samples_used", &self.samples_used)
            .field("interior_knots", &self.interior_knots)
            .field("noise_sigma", &self.noise_sigma)
            .finish()
    }
}

/// A scalar function of a path parameter (see [`Interpolator::fit_scalar`]).
/// Arguments outside the key range are clamped to it.
pub trait ScalarProfile: Send + Sync {
    /// The value at `t`.
    fn value(&self, t: f64) -> f64;
    /// Its derivative d/dt at `t`.
    fn d1(&self, t: f64) -> f64;
}

/// A rotation as a function of a path parameter (see
/// [`Interpolator::fit_rotations`]). Arguments outside the key range are
/// clamped to it.
pub trait RotationProfile: Send + Sync {
    /// The rotation at `t`.
    fn rotation(&self, t: f64) -> UnitQuaternion<f64>;
}

/// Checks that `params` has `n ≥ 2` finite, strictly increasing entries.
pub fn validate_keys(params: &[f64], n: usize, scheme: &'static str) -> Result<(), InterpError> {
    if params.len() != n {
        return Err(InterpError::LengthMismatch { params: params.len(), values: n });
    }
    if n < 2 {
        return Err(InterpError::TooFewPoints { scheme, needed: 2, got: n });
    }
    if let Some(index) = params.iter().position(|p| !p.is_finite()) {
        return Err(InterpError::NotFinite { index });
    }
    if let Some(index) = params.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(InterpError::CoincidentPoints { index });
    }
    Ok(())
}

/// The segment of `t` (clamped) in strictly increasing `params`, and the
/// fraction along it.
fn locate(params: &[f64], t: f64) -> (usize, f64) {
    let n = params.len();
    let t = if t.is_nan() { params[0] } else { t.clamp(params[0], params[n - 1]) };
    let k = params.partition_point(|&p| p <= t).clamp(1, n - 1) - 1;
    (k, (t - params[k]) / (params[k + 1] - params[k]))
}

struct LinearScalar {
    params: Vec<f64>,
    values: Vec<f64>,
}

impl ScalarProfile for LinearScalar {
    fn value(&self, t: f64) -> f64 {
        let (k, u) = locate(&self.params, t);
        self.values[k] + (self.values[k + 1] - self.values[k]) * u
    }

    fn d1(&self, t: f64) -> f64 {
        let (k, _) = locate(&self.params, t);
        (self.values[k + 1] - self.values[k]) / (self.params[k + 1] - self.params[k])
    }
}

struct PiecewiseSlerp {
    params: Vec<f64>,
    keys: Vec<UnitQuaternion<f64>>,
}

impl RotationProfile for PiecewiseSlerp {
    fn rotation(&self, t: f64) -> UnitQuaternion<f64> {
        let (k, u) = locate(&self.params, t);
        let (a, b) = (&self.keys[k], &self.keys[k + 1]);
        // The shorter arc whatever the keys' signs.
        a * UnitQuaternion::from_scaled_axis((a.inverse() * b).scaled_axis() * u)
    }
}
