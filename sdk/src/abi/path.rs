//! [`GeometricPath`], [`ScalarProfile`] and [`RotationProfile`] across the boundary.

use std::sync::Mutex;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::wire::{Answer, Remote, Serve};
use crate::error::PluginFault;
use crate::interp::{RotationProfile, ScalarProfile};
use crate::path::GeometricPath;

/// Requests to a path.
#[derive(Serialize, Deserialize)]
pub enum PathCall {
    /// p(s).
    Position(f64),
    /// p'(s).
    D1(f64),
    /// p''(s).
    D2(f64),
    /// The arc length.
    ArcLength,
    /// N+1 arc-length samples.
    ArcLengthSamples(u64),
    /// The parameter at a length.
    ParamAtLength(f64),
}

/// Serves a [`GeometricPath`].
pub struct PathServer;

impl Serve for PathServer {
    type Target = dyn GeometricPath;
    type Request = PathCall;
    fn answer(path: &dyn GeometricPath, request: PathCall, _: &[Object]) -> Result<Answer, String> {
        match request {
            PathCall::Position(s) => Answer::value(&path.position(s)),
            PathCall::D1(s) => Answer::value(&path.d1(s)),
            PathCall::D2(s) => Answer::value(&path.d2(s)),
            PathCall::ArcLength => Answer::value(&path.arc_length()),
            PathCall::ArcLengthSamples(n) => Answer::value(&path.arc_length_samples(n as usize)),
            PathCall::ParamAtLength(l) => Answer::value(&path.param_at_length(l)),
        }
    }
}

/// Faults of calls whose trait signature cannot return an error: kept until
/// a host asks (see [`RemotePath::take_fault`]); the call returns NaN so the
/// host's finiteness checks stop the plan.
#[derive(Default)]
pub struct FaultLog(Mutex<Option<PluginFault>>);

impl FaultLog {
    /// Records a fault (the first one is kept).
    pub fn record(&self, fault: PluginFault) {
        let mut slot = self.0.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert(fault);
    }

    /// The first fault since the last take.
    pub fn take(&self) -> Option<PluginFault> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

/// A path on the other side.
pub struct RemotePath {
    remote: Remote,
    faults: FaultLog,
}

impl RemotePath {
    /// Wraps a path object.
    pub fn new(remote: Remote) -> Self {
        Self { remote, faults: FaultLog::default() }
    }

    /// The first fault of an infallible call since the last take.
    pub fn take_fault(&self) -> Option<PluginFault> {
        self.faults.take()
    }

    fn get<R: serde::de::DeserializeOwned>(&self, call: &str, request: impl Serialize, fallback: R) -> R {
        self.remote.call(call, &request).unwrap_or_else(|f| {
            self.faults.record(f);
            fallback
        })
    }
}

const NAN3: Vector3<f64> = Vector3::new(f64::NAN, f64::NAN, f64::NAN);

impl GeometricPath for RemotePath {
    fn position(&self, s: f64) -> Point3<f64> {
        self.get("position", PathCall::Position(s), Point3::from(NAN3))
    }
    fn d1(&self, s: f64) -> Vector3<f64> {
        self.get("d1", PathCall::D1(s), NAN3)
    }
    fn d2(&self, s: f64) -> Vector3<f64> {
        self.get("d2", PathCall::D2(s), NAN3)
    }
    fn arc_length(&self) -> f64 {
        self.get("arc_length", PathCall::ArcLength, f64::NAN)
    }
    fn arc_length_samples(&self, n: usize) -> Vec<f64> {
        let samples: Vec<f64> = self.get("arc_length_samples", PathCall::ArcLengthSamples(n as u64), Vec::new());
        if samples.len() == n.max(1) + 1 && samples.iter().all(|s| s.is_finite()) {
            samples
        } else {
            self.faults.record(self.remote.fault("arc_length_samples", format!("returned {} values for n = {n}", samples.len())));
            vec![f64::NAN; n.max(1) + 1]
        }
    }
    fn param_at_length(&self, length: f64) -> f64 {
        self.get("param_at_length", PathCall::ParamAtLength(length), f64::NAN)
    }
}

/// Requests to a scalar or rotation profile.
#[derive(Serialize, Deserialize)]
pub enum ProfileCall {
    /// The value (scalar) or rotation at t.
    At(f64),
    /// The derivative at t (scalar profiles).
    D1(f64),
}

/// Serves a [`ScalarProfile`].
pub struct ScalarServer;

impl Serve for ScalarServer {
    type Target = dyn ScalarProfile;
    type Request = ProfileCall;
    fn answer(profile: &dyn ScalarProfile, request: ProfileCall, _: &[Object]) -> Result<Answer, String> {
        match request {
            ProfileCall::At(t) => Answer::value(&profile.value(t)),
            ProfileCall::D1(t) => Answer::value(&profile.d1(t)),
        }
    }
}

/// Serves a [`RotationProfile`].
pub struct RotationServer;

impl Serve for RotationServer {
    type Target = dyn RotationProfile;
    type Request = ProfileCall;
    fn answer(profile: &dyn RotationProfile, request: ProfileCall, _: &[Object]) -> Result<Answer, String> {
        match request {
            ProfileCall::At(t) => Answer::value(&profile.rotation(t)),
            ProfileCall::D1(_) => Err("a rotation profile has no scalar derivative".into()),
        }
    }
}

/// A scalar profile on the other side.
pub struct RemoteScalar(RemotePath);

impl RemoteScalar {
    /// Wraps a scalar-profile object.
    pub fn new(remote: Remote) -> Self {
        Self(RemotePath::new(remote))
    }
}

impl ScalarProfile for RemoteScalar {
    fn value(&self, t: f64) -> f64 {
        self.0.get("value", ProfileCall::At(t), f64::NAN)
    }
    fn d1(&self, t: f64) -> f64 {
        self.0.get("d1", ProfileCall::D1(t), f64::NAN)
    }
}

/// A rotation profile on the other side.
pub struct RemoteRotation(RemotePath);

impl RemoteRotation {
    /// Wraps a rotation-profile object.
    pub fn new(remote: Remote) -> Self {
        Self(RemotePath::new(remote))
    }
}

impl RotationProfile for RemoteRotation {
    fn rotation(&self, t: f64) -> UnitQuaternion<f64> {
        let q: UnitQuaternion<f64> = self.0.get("rotation", ProfileCall::At(t), UnitQuaternion::identity());
        if q.coords.iter().all(|c| c.is_finite()) && (q.coords.norm() - 1.0).abs() < 1e-6 {
            q
        } else {
            self.0.faults.record(self.0.remote.fault("rotation", format!("a non-finite or non-unit rotation at t = {t}")));
            UnitQuaternion::identity()
        }
    }
}

