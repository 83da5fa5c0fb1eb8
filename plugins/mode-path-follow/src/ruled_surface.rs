//! The ruled surface of eq. 5.7: directrix = the curve model re-parameterised
//! by arc length (eq. 5.4), rulings = the interpolated EE directions (eq. 5.6),
//! ruling length ν = distance from the tool tip to the flange.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::GeometricPath;
use serde::{Deserialize, Serialize};

use crate::error::PathFollowError;
use crate::orientation::OrientationProfile;

/// One re-parameterised point `P_j(t_j, a_j, p_j)` (eq. 5.4) with its unit tangent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DirectrixSample {
    /// `t_j = j`.
    pub j: usize,
    /// `a_j = j / N_s`.
    pub a: f64,
    /// Curve parameter.
    pub s: f64,
    /// Position (m).
    pub p: Point3<f64>,
    /// Unit tangent.
    pub t: Vector3<f64>,
}

/// The curve model and its `N_s + 1` arc-length samples. The samples do not
/// change when orientations are edited, so they are computed once.
#[derive(Clone)]
pub struct Directrix {
    path: Arc<dyn GeometricPath>,
    length: f64,
    samples: Vec<DirectrixSample>,
}

impl std::fmt::Debug for Directrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Directrix").field("length", &self.length).field("n_s", &self.n_s()).finish_non_exhaustive()
    }
}

impl Directrix {
    /// Samples `path` at `n_s + 1` points of equal arc length.
    pub fn new(path: Arc<dyn GeometricPath>, n_s: usize) -> Result<Self, PathFollowError> {
        let n_s = n_s.max(1);
        let length = path.arc_length();
        if !(length.is_finite() && length > 0.0) {
            return Err(PathFollowError::Degenerate("curve of zero length".into()));
        }
        let samples = path
            .arc_length_samples(n_s)
            .into_iter()
            .enumerate()
            .map(|(j, s)| {
                let d = path.d1(s);
                let t = if d.norm() > 1e-12 { d.normalize() } else { Vector3::zeros() };
                DirectrixSample { j, a: j as f64 / n_s as f64, s, p: path.position(s), t }
            })
            .collect::<Vec<_>>();
        if samples.iter().any(|s| s.t == Vector3::zeros()) {
            return Err(PathFollowError::Degenerate("curve model has a stationary point".into()));
        }
        Ok(Self { path, length, samples })
    }

    /// The samples.
    pub fn samples(&self) -> &[DirectrixSample] {
        &self.samples
    }

    /// `N_s`.
    pub fn n_s(&self) -> usize {
        self.samples.len() - 1
    }

    /// Arc length D (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The curve model.
    pub fn path(&self) -> &Arc<dyn GeometricPath> {
        &self.path
    }

    /// The sample index nearest to normalised arc length `a`.
    pub fn index_of(&self, a: f64) -> usize {
        ((a.clamp(0.0, 1.0) * self.n_s() as f64).round() as usize).min(self.n_s())
    }

    /// The curve point at normalised arc length `a` (any a ∈ [0, 1]).
    pub fn point_at(&self, a: f64) -> Point3<f64> {
        self.path.position(self.path.param_at_length(a.clamp(0.0, 1.0) * self.length))
    }

    /// Eq. 4.4 over the re-parameterised points: the index of the sample
    /// nearest (Euclidean) to `x`.
    pub fn nearest(&self, x: &Point3<f64>) -> usize {
        let mut best = (0, f64::INFINITY);
        for s in &self.samples {
            let d = (s.p - x).norm_squared();
            if d < best.1 {
                best = (s.j, d);
            }
        }
        best.0
    }
}

/// One ruling of eq. 5.7.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ruling {
    /// `t_j = j`.
    pub j: usize,
    /// `a_j`.
    pub a: f64,
    /// Directrix point `P_j` (the tool tip, m).
    pub p: Point3<f64>,
    /// Ruling direction `W_j` (unit, tip → flange).
    pub w: Vector3<f64>,
    /// The EE rotation at the sample.
    pub rotation: UnitQuaternion<f64>,
}

impl Ruling {
    /// `P_j + ν W_j`.
    pub fn end(&self, nu: f64) -> Point3<f64> {
        self.p + self.w * nu
    }

    /// The EE pose `T_B_E` (tip position, EE rotation).
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.p.coords), self.rotation)
    }
}

/// The ruled surface `G_rs = {P_j + ν W_j}` (eq. 5.7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RuledSurface {
    nu: f64,
    rulings: Vec<Ruling>,
}

impl RuledSurface {
    /// Builds the surface on the directrix samples from an orientation profile.
    pub fn build(directrix: &Directrix, profile: &OrientationProfile, nu: f64) -> Result<Self, PathFollowError> {
        if !(nu.is_finite() && nu > 0.0) {
            return Err(PathFollowError::InvalidInput(format!("ruling length ν = {nu} must be positive")));
        }
        let rulings = directrix
            .samples()
            .iter()
            .map(|s| {
                let rotation = profile.rotation(s.a, &s.p)?;
                Ok(Ruling { j: s.j, a: s.a, p: s.p, w: -(rotation * Vector3::z()), rotation })
            })
            .collect::<Result<Vec<_>, PathFollowError>>()?;
        Ok(Self { nu, rulings })
    }

    /// ν (m).
    pub fn nu(&self) -> f64 {
        self.nu
    }

    /// The rulings, one per directrix sample.
    pub fn rulings(&self) -> &[Ruling] {
        &self.rulings
    }

    /// The surface as a triangle strip between directrix and `P + νW`.
    pub fn mesh(&self) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let mut v = Vec::with_capacity(2 * self.rulings.len());
        for r in &self.rulings {
            v.push(r.p);
            v.push(r.end(self.nu));
        }
        let mut t = Vec::new();
        for j in 0..self.rulings.len().saturating_sub(1) {
            let b = (2 * j) as u32;
            t.push([b, b + 2, b + 1]);
            t.push([b + 1, b + 2, b + 3]);
        }
        (v, t)
    }
}
