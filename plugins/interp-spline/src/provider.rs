//! The three [`Interpolator`] providers: `interp/clamped-cubic`,
//! `interp/natural-cubic` and `interp/linear`.
//!
//! Configuration ([`ProviderConfig`] keys):
//!
//! | key | values | default |
//! |---|---|---|
//! | `stamps` | `chord-length` (eq. 4.5) \| `uniform` (Fig. 4.6) | unset: use [`FitOptions::stamps`] (itself `chord-length` by default) |
//!
//! A `stamps` key in the configuration fixes the stamps of that provider
//! instance (a study profile can lock them); without it each fit uses
//! [`FitOptions::stamps`]. Clamped fits use `FitOptions::start_tangent` /
//! `end_tangent` (dp/ds in m per unit s; default zero, §4.4); the natural and
//! linear schemes ignore them.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rpar_sdk::{
    FitOptions, GeometricPath, InterpError, Interpolator, KnotStamps, ProviderConfig, ProviderError, RotationProfile,
    ScalarProfile, SmoothedCurve,
};

use crate::cubic::{self, CubicEnds, ScalarEnds, ScalarSpline};
use crate::curve_model::{CurveModel, CurveModelOptions};
use crate::linear;
use crate::orientation::{RotationEnds, SphericalCubic};
use crate::spline_path::{Scheme, SplinePath};

/// The interpolating schemes offered as providers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InterpScheme {
    /// `interp/clamped-cubic`: cubic spline with given end tangents (default zero).
    ClampedCubic,
    /// `interp/natural-cubic`: cubic spline with zero end curvature.
    NaturalCubic,
    /// `interp/linear`: straight segments.
    Linear,
}

impl InterpScheme {
    /// All three, in registration order.
    pub const ALL: [InterpScheme; 3] = [
        InterpScheme::ClampedCubic,
        InterpScheme::NaturalCubic,
        InterpScheme::Linear,
    ];

    /// The path scheme.
    pub fn scheme(self) -> Scheme {
        match self {
            InterpScheme::ClampedCubic => Scheme::ClampedCubic,
            InterpScheme::NaturalCubic => Scheme::NaturalCubic,
            InterpScheme::Linear => Scheme::Linear,
        }
    }

    /// The provider id.
    pub fn id(self) -> &'static str {
        self.scheme().id()
    }

    /// One line for `rpar plugins`.
    pub fn description(self) -> &'static str {
        match self {
            InterpScheme::ClampedCubic => {
                "clamped cubic spline (App. A), user end tangents (default zero), chord-length or uniform stamps"
            }
            InterpScheme::NaturalCubic => {
                "natural cubic spline (App. A), zero end curvature, chord-length or uniform stamps"
            }
            InterpScheme::Linear => "piecewise-linear path, chord-length or uniform stamps",
        }
    }
}

/// Parses a `stamps` option value.
pub fn parse_stamps(value: &str) -> Option<KnotStamps> {
    match value {
        "chord-length" => Some(KnotStamps::ChordLength),
        "uniform" => Some(KnotStamps::Uniform),
        _ => None,
    }
}

/// One interpolating scheme, optionally with stamps fixed by its configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplineInterpolator {
    scheme: InterpScheme,
    stamps: Option<KnotStamps>,
}

impl SplineInterpolator {
    /// A provider of `scheme` that takes the stamps from each fit's options.
    pub const fn new(scheme: InterpScheme) -> Self {
        Self { scheme, stamps: None }
    }

    /// A provider whose stamps are fixed, whatever the fit options say.
    pub fn with_stamps(scheme: InterpScheme, stamps: KnotStamps) -> Self {
        Self {
            scheme,
            stamps: Some(stamps),
        }
    }

    /// Creates the provider from its configuration (see the module docs);
    /// unknown keys and values are rejected with a message naming them.
    pub fn from_config(scheme: InterpScheme, config: &ProviderConfig) -> Result<Self, ProviderError> {
        let err = |message: String| ProviderError {
            id: scheme.id().to_owned(),
            message,
        };
        if let Some(key) = config.options.keys().find(|k| k.as_str() != "stamps") {
            return Err(err(format!("unknown option {key:?} (known: stamps)")));
        }
        match config.get("stamps") {
            None => Ok(Self::new(scheme)),
            Some(v) => parse_stamps(v)
                .map(|s| Self::with_stamps(scheme, s))
                .ok_or_else(|| err(format!("option stamps = {v:?}: expected chord-length or uniform"))),
        }
    }

    /// The scheme.
    pub fn scheme(&self) -> InterpScheme {
        self.scheme
    }

    /// The stamps fixed by the configuration, if any.
    pub fn fixed_stamps(&self) -> Option<KnotStamps> {
        self.stamps
    }

    /// Like [`Interpolator::fit`], returning the concrete [`SplinePath`].
    pub fn fit_spline(&self, points: &[Point3<f64>], options: &FitOptions) -> Result<SplinePath, InterpError> {
        let stamps = self.stamps.unwrap_or(options.stamps);
        match self.scheme {
            InterpScheme::ClampedCubic => cubic::fit(
                points,
                stamps,
                CubicEnds::Clamped {
                    start: options.start_tangent.unwrap_or_else(Vector3::zeros),
                    end: options.end_tangent.unwrap_or_else(Vector3::zeros),
                },
            ),
            InterpScheme::NaturalCubic => cubic::fit(points, stamps, CubicEnds::Natural),
            InterpScheme::Linear => linear::fit(points, stamps),
        }
    }

    /// The scalar spline of this scheme: clamped with zero end slopes,
    /// natural, or linear.
    pub fn scalar_spline(&self, params: &[f64], values: &[f64]) -> Result<ScalarSpline, InterpError> {
        let ends = match self.scheme {
            InterpScheme::ClampedCubic => ScalarEnds::Clamped { start: 0.0, end: 0.0 },
            InterpScheme::NaturalCubic => ScalarEnds::Natural,
            InterpScheme::Linear => ScalarEnds::Linear,
        };
        ScalarSpline::fit(params, values, ends)
    }
}

impl Interpolator for SplineInterpolator {
    fn fit(&self, points: &[Point3<f64>], options: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
        Ok(Box::new(self.fit_spline(points, options)?))
    }

    /// The §5.3.2 curve model (robust least-squares B-spline, GCV knots);
    /// the same for every scheme.
    fn fit_smoothing(&self, samples: &[Point3<f64>]) -> Result<SmoothedCurve, InterpError> {
        let model = CurveModel::fit(samples, &CurveModelOptions::default())?;
        let (samples_used, interior_knots, noise_sigma) = (model.samples().len(), model.interior_knots(), model.noise_sigma());
        Ok(SmoothedCurve { path: Box::new(model.into_path()), samples_used, interior_knots, noise_sigma })
    }

    /// [`scalar_spline`](Self::scalar_spline) as a profile (clamped: zero
    /// end slopes); `interpolate_scalar` evaluates it (the SDK default).
    fn fit_scalar(&self, params: &[f64], values: &[f64]) -> Result<Box<dyn ScalarProfile>, InterpError> {
        Ok(Box::new(self.scalar_spline(params, values)?))
    }

    /// The spherical cubic (clamped: zero end angular velocity; natural:
    /// one-sided end tangents); the linear scheme slerps between the keys.
    fn fit_rotations(&self, params: &[f64], keys: &[UnitQuaternion<f64>]) -> Result<Box<dyn RotationProfile>, InterpError> {
        let ends = match self.scheme {
            InterpScheme::ClampedCubic => RotationEnds::Zero,
            InterpScheme::NaturalCubic => RotationEnds::Free,
            InterpScheme::Linear => return rpar_sdk::interp::piecewise_slerp(params, keys),
        };
        Ok(Box::new(SphericalCubic::fit(params, keys, ends)?))
    }
}

impl ScalarProfile for ScalarSpline {
    fn value(&self, t: f64) -> f64 {
        ScalarSpline::value(self, t)
    }
    fn d1(&self, t: f64) -> f64 {
        ScalarSpline::d1(self, t)
    }
}

impl RotationProfile for SphericalCubic {
    fn rotation(&self, t: f64) -> UnitQuaternion<f64> {
        self.eval(t)
    }
}
