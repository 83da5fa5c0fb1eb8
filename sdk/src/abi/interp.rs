//! [`Interpolator`] across the boundary: the fitted paths and profiles stay
//! on the side that fitted them and are called through [`RemotePath`].

use nalgebra::{Point3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::path::{PathServer, RemotePath, RemoteRotation, RemoteScalar, RotationServer, ScalarServer};
use super::wire::{Answer, Remote, Serve, own};
use crate::error::InterpError;
use crate::interp::{FitOptions, Interpolator, RotationProfile, ScalarProfile, SmoothedCurve};
use crate::path::GeometricPath;

/// Requests to an interpolator.
#[derive(Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum InterpCall {
    Fit(Vec<Point3<f64>>, FitOptions),
    InterpolateScalar(Vec<f64>, Vec<f64>, Vec<f64>),
    FitSmoothing(Vec<Point3<f64>>),
    FitScalar(Vec<f64>, Vec<f64>),
    FitRotations(Vec<f64>, Vec<UnitQuaternion<f64>>),
}

/// The figures of a [`SmoothedCurve`] (its path comes as an object).
type SmoothingFigures = (u64, u64, f64);

/// Serves an [`Interpolator`].
pub struct InterpServer;

impl Serve for InterpServer {
    type Target = dyn Interpolator;
    type Request = InterpCall;
    fn answer(interp: &dyn Interpolator, request: InterpCall, _: &[Object]) -> Result<Answer, String> {
        fn with<T: ?Sized, F: Serialize>(result: Result<(F, Box<T>), InterpError>, give: impl FnOnce(Box<T>) -> Object) -> Result<Answer, String> {
            match result {
                Ok((figures, object)) => Answer::with_object(&Ok::<F, InterpError>(figures), give(object)),
                Err(e) => Answer::value(&Err::<F, InterpError>(e)),
            }
        }
        match request {
            InterpCall::Fit(points, options) => with(interp.fit(&points, &options).map(|p| ((), p)), own::<PathServer>),
            InterpCall::InterpolateScalar(params, values, at) => Answer::value(&interp.interpolate_scalar(&params, &values, &at)),
            InterpCall::FitSmoothing(samples) => with(
                interp.fit_smoothing(&samples).map(|c| ((c.samples_used as u64, c.interior_knots as u64, c.noise_sigma), c.path)),
                own::<PathServer>,
            ),
            InterpCall::FitScalar(params, values) => with(interp.fit_scalar(&params, &values).map(|p| ((), p)), own::<ScalarServer>),
            InterpCall::FitRotations(params, keys) => with(interp.fit_rotations(&params, &keys).map(|p| ((), p)), own::<RotationServer>),
        }
    }
}

/// An interpolator on the other side.
pub struct RemoteInterpolator {
    remote: Remote,
}

impl RemoteInterpolator {
    /// Wraps an interpolator object.
    pub fn new(remote: Remote) -> Self {
        Self { remote }
    }

    fn fitted_object<F: serde::de::DeserializeOwned>(&self, call: &str, request: InterpCall) -> Result<(F, Remote), InterpError> {
        let (result, object) = self.remote.call_with::<Result<F, InterpError>>(call, &request, &[])?;
        let figures = result?;
        let object = object.ok_or_else(|| self.remote.fault(call, "no object came back"))?;
        Ok((figures, object))
    }

    fn fitted<F: serde::de::DeserializeOwned>(&self, call: &str, request: InterpCall) -> Result<(F, RemotePath), InterpError> {
        self.fitted_object(call, request).map(|(f, o)| (f, RemotePath::new(o)))
    }

    /// A fitted path is probed once before a host uses it: a path that
    /// answers with non-finite values is refused here, not deep in a plan.
    fn checked(&self, call: &str, path: RemotePath) -> Result<RemotePath, InterpError> {
        let probe_ok = (0..=8).all(|k| {
            let s = k as f64 / 8.0;
            let p = path.position(s);
            p.coords.iter().chain(path.d1(s).iter()).chain(path.d2(s).iter()).all(|v| v.is_finite())
        });
        match path.take_fault() {
            Some(fault) => Err(fault.into()),
            None if !probe_ok => Err(self.remote.fault(call, "the fitted path has non-finite values").into()),
            None => Ok(path),
        }
    }
}

impl Interpolator for RemoteInterpolator {
    fn fit(&self, points: &[Point3<f64>], options: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
        let ((), path) = self.fitted("fit", InterpCall::Fit(points.to_vec(), *options))?;
        Ok(Box::new(self.checked("fit", path)?))
    }

    fn interpolate_scalar(&self, params: &[f64], values: &[f64], at: &[f64]) -> Result<Vec<f64>, InterpError> {
        let out: Vec<f64> = self.remote.call::<Result<Vec<f64>, InterpError>>("interpolate_scalar", &InterpCall::InterpolateScalar(params.to_vec(), values.to_vec(), at.to_vec()))??;
        if out.len() != at.len() || !out.iter().all(|v| v.is_finite()) {
            return Err(self.remote.fault("interpolate_scalar", format!("{} values for {} parameters, or non-finite values", out.len(), at.len())).into());
        }
        Ok(out)
    }

    fn fit_smoothing(&self, samples: &[Point3<f64>]) -> Result<SmoothedCurve, InterpError> {
        let ((used, knots, sigma), path): (SmoothingFigures, _) = self.fitted("fit_smoothing", InterpCall::FitSmoothing(samples.to_vec()))?;
        Ok(SmoothedCurve { path: Box::new(self.checked("fit_smoothing", path)?), samples_used: used as usize, interior_knots: knots as usize, noise_sigma: sigma })
    }

    fn fit_scalar(&self, params: &[f64], values: &[f64]) -> Result<Box<dyn ScalarProfile>, InterpError> {
        let ((), profile) = self.fitted_object("fit_scalar", InterpCall::FitScalar(params.to_vec(), values.to_vec()))?;
        Ok(Box::new(RemoteScalar::new(profile)))
    }

    fn fit_rotations(&self, params: &[f64], keys: &[UnitQuaternion<f64>]) -> Result<Box<dyn RotationProfile>, InterpError> {
        let ((), profile) = self.fitted_object("fit_rotations", InterpCall::FitRotations(params.to_vec(), keys.to_vec()))?;
        Ok(Box::new(RemoteRotation::new(profile)))
    }
}
