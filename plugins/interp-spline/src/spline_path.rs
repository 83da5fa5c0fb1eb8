//! [`SplinePath`]: the [`GeometricPath`] every scheme of this crate returns.
//!
//! The path parameter `s ∈ [0, 1]` is the normalised knot stamp (eq. 4.5 or
//! uniform; for the curve model, the normalised B-spline parameter). So
//! `dp/ds` is *not* a unit tangent: with chord-length stamps `|dp/ds|` is
//! roughly the total chord length `D = Σ d_i` (m per unit s) and exactly
//! `D` on a straight piecewise-linear path; with uniform stamps it is about
//! `(N + 1) · d_j` on segment j. Use [`SplinePath::param_at_length`] or
//! [`GeometricPath::arc_length_samples`] (eq. 5.4) for an arc-length parameter.

use std::sync::OnceLock;

use nalgebra::{Point3, Vector3};
use rpar_sdk::GeometricPath;

use crate::arc_length::ArcTable;
use crate::piecewise::PiecewiseCubic;

/// The interpolation scheme that produced a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scheme {
    /// Cubic spline with given end tangents (Appendix A, eq. A.5–A.6).
    ClampedCubic,
    /// Cubic spline with zero end second derivatives (Appendix A, natural case).
    NaturalCubic,
    /// Straight segments between the control points.
    Linear,
    /// Least-squares cubic B-spline of a traced curve (§5.3.2, [`crate::curve_model`]).
    SmoothingBSpline,
}

impl Scheme {
    /// The provider id of the scheme (`interp/clamped-cubic`, …). The curve
    /// model's `interp/smoothing-bspline` names the scheme only: it is a
    /// library API ([`crate::CurveModel`]), not a registered provider.
    pub fn id(self) -> &'static str {
        match self {
            Scheme::ClampedCubic => "interp/clamped-cubic",
            Scheme::NaturalCubic => "interp/natural-cubic",
            Scheme::Linear => "interp/linear",
            Scheme::SmoothingBSpline => "interp/smoothing-bspline",
        }
    }
}

/// A piecewise cubic Cartesian path `p(s)`, `s ∈ [0, 1]`, with exact
/// derivatives, per-segment adaptive Gauss–Legendre arc length and a fast
/// arc-length inverse (built lazily on first use, then cached).
#[derive(Clone, Debug)]
pub struct SplinePath {
    scheme: Scheme,
    poly: PiecewiseCubic<3>,
    arc: OnceLock<ArcTable>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl SplinePath {
    /// Wraps a piecewise cubic whose knots span `[0, 1]`.
    pub(crate) fn new(scheme: Scheme, poly: PiecewiseCubic<3>) -> Self {
        Self {
            scheme,
            poly,
            arc: OnceLock::new(),
        }
    }

    /// The scheme that produced this path.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The underlying piecewise polynomial (eq. A.1 coefficients).
    pub fn polynomial(&self) -> &PiecewiseCubic<3> {
        &self.poly
    }

    /// The knot stamps `t_0 = 0 < … < t_n = 1` (eq. 4.5 or uniform).
    pub fn knots(&self) -> &[f64] {
        self.poly.knots()
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.poly.segments()
    }

    /// The path at its knots: the control points for interpolating schemes.
    pub fn knot_points(&self) -> Vec<Point3<f64>> {
        self.poly
            .knots()
            .iter()
            .map(|&t| Point3::from(v3(self.poly.eval(t)[0])))
            .collect()
    }

    /// `s''` at every knot (the unknowns of eq. A.2), taken from the right
    /// segment (the left one at the last knot).
    pub fn second_derivatives(&self) -> Vec<Vector3<f64>> {
        let n = self.poly.segments();
        let mut out: Vec<Vector3<f64>> = (0..n).map(|k| v3(self.poly.eval_segment(k, 0.0)[2])).collect();
        let h = self.poly.knots()[n] - self.poly.knots()[n - 1];
        out.push(v3(self.poly.eval_segment(n - 1, h)[2]));
        out
    }

    /// Position, dp/ds and d²p/ds² of segment `k` at local coordinate
    /// `τ = s − t_k`: a one-sided evaluation, e.g. to check continuity at knots.
    pub fn eval_segment(&self, k: usize, tau: f64) -> (Point3<f64>, Vector3<f64>, Vector3<f64>) {
        let e = self.poly.eval_segment(k, tau);
        (Point3::from(v3(e[0])), v3(e[1]), v3(e[2]))
    }

    /// Geometric curvature `κ = |p' × p''| / |p'|³` (1/m) at `s`; `None`
    /// where the path is stationary (`|p'| = 0`, e.g. at clamped ends with
    /// zero tangents, where κ is unbounded).
    pub fn curvature(&self, s: f64) -> Option<f64> {
        let e = self.poly.eval(s);
        let (d1, d2) = (v3(e[1]), v3(e[2]));
        let speed = d1.norm();
        (speed > 0.0).then(|| d1.cross(&d2).norm() / speed.powi(3))
    }

    fn table(&self) -> &ArcTable {
        self.arc.get_or_init(|| ArcTable::new(&self.poly))
    }

    /// Arc length (m) from `s = 0` to `s`.
    pub fn length_at(&self, s: f64) -> f64 {
        self.table().length_at(&self.poly, s)
    }

    /// The parameter at which the arc length from the start is `length` (m),
    /// clamped to `[0, arc_length]`.
    pub fn param_at_length(&self, length: f64) -> f64 {
        self.table().param_at(&self.poly, length)
    }

    /// The `n + 1` points evenly spaced in arc length (eq. 5.4).
    pub fn resample_by_arc_length(&self, n: usize) -> Vec<Point3<f64>> {
        self.arc_length_samples(n)
            .into_iter()
            .map(|s| self.position(s))
            .collect()
    }
}

impl GeometricPath for SplinePath {
    fn position(&self, s: f64) -> Point3<f64> {
        Point3::from(v3(self.poly.value_d1(s).0))
    }

    fn d1(&self, s: f64) -> Vector3<f64> {
        v3(self.poly.value_d1(s).1)
    }

    fn d2(&self, s: f64) -> Vector3<f64> {
        v3(self.poly.eval(s)[2])
    }

    fn arc_length(&self) -> f64 {
        self.table().total()
    }

    fn arc_length_samples(&self, n: usize) -> Vec<f64> {
        self.table().samples(&self.poly, n)
    }

    fn param_at_length(&self, length: f64) -> f64 {
        SplinePath::param_at_length(self, length)
    }
}
