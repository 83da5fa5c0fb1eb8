//! Paths: the Cartesian [`GeometricPath`] an interpolator produces and the
//! [`JointPath`] (q, q', q'' on a grid) the optimiser consumes.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::PlanError;
use crate::joint::JointTable;

/// A smooth Cartesian curve p(s), s ∈ [0, 1], with derivatives w.r.t. s.
///
/// Arguments outside [0, 1] are clamped. Providers should override
/// [`arc_length`](Self::arc_length) when they can integrate exactly or faster.
///
/// ```
/// use rpar_sdk::GeometricPath;
/// use nalgebra::{Point3, Vector3};
///
/// /// The segment from the origin to (3, 4, 0): length 5.
/// struct Segment;
/// impl GeometricPath for Segment {
///     fn position(&self, s: f64) -> Point3<f64> { Point3::new(3.0 * s, 4.0 * s, 0.0) }
///     fn d1(&self, _s: f64) -> Vector3<f64> { Vector3::new(3.0, 4.0, 0.0) }
///     fn d2(&self, _s: f64) -> Vector3<f64> { Vector3::zeros() }
/// }
/// assert!((Segment.arc_length() - 5.0).abs() < 1e-12);
/// let s = Segment.arc_length_samples(4);
/// assert!((s[2] - 0.5).abs() < 1e-12);
/// ```
pub trait GeometricPath: Send + Sync {
    /// p(s).
    fn position(&self, s: f64) -> Point3<f64>;
    /// dp/ds.
    fn d1(&self, s: f64) -> Vector3<f64>;
    /// d²p/ds².
    fn d2(&self, s: f64) -> Vector3<f64>;

    /// Arc length ∫₀¹ |p'(s)| ds (m), by composite Gauss–Legendre quadrature.
    fn arc_length(&self) -> f64 {
        arc_length_between(self, 0.0, 1.0, DEFAULT_QUADRATURE_INTERVALS)
    }

    /// The N+1 parameters s_k at which the arc length is k/N of the total
    /// (eq. 5.4: re-parameterisation by arc length). `s_0 = 0`, `s_N = 1`.
    fn arc_length_samples(&self, n: usize) -> Vec<f64> {
        arc_length_samples_numeric(self, n)
    }

    /// The parameter s at which the arc length from s = 0 is `length` (m),
    /// clamped to [0, 1]: the inverse of eq. 5.4's re-parameterisation.
    /// Default: bisection on the quadrature of [`arc_length`](Self::arc_length)
    /// (to ~1e-12 in s); providers with a cumulative length table override it.
    fn param_at_length(&self, length: f64) -> f64 {
        param_at_length_numeric(self, length)
    }
}

fn param_at_length_numeric<P: GeometricPath + ?Sized>(path: &P, length: f64) -> f64 {
    // NaN-safe: a non-finite or non-positive target is the start.
    if !(length > 0.0) {
        return 0.0;
    }
    let total = path.arc_length();
    if !(length < total) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut at_lo = 0.0;
    for _ in 0..42 {
        let mid = 0.5 * (lo + hi);
        let l = at_lo + arc_length_between(path, lo, mid, 4);
        if l < length {
            lo = mid;
            at_lo = l;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

const DEFAULT_QUADRATURE_INTERVALS: usize = 128;

// 5-point Gauss–Legendre nodes and weights on [-1, 1].
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// ∫_a^b |p'(s)| ds on `intervals` equal sub-intervals, 5-point Gauss–Legendre each.
pub fn arc_length_between<P: GeometricPath + ?Sized>(
    path: &P,
    a: f64,
    b: f64,
    intervals: usize,
) -> f64 {
    let intervals = intervals.max(1);
    let h = (b - a) / intervals as f64;
    (0..intervals)
        .map(|k| {
            let mid = a + (k as f64 + 0.5) * h;
            GL5.iter()
                .map(|(x, w)| w * path.d1(mid + 0.5 * h * x).norm())
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

fn arc_length_samples_numeric<P: GeometricPath + ?Sized>(path: &P, n: usize) -> Vec<f64> {
    let n = n.max(1);
    // Cumulative arc length on a fine table, then Newton on each target length.
    let m = DEFAULT_QUADRATURE_INTERVALS * 4;
    let mut cum = Vec::with_capacity(m + 1);
    cum.push(0.0);
    for k in 0..m {
        let a = k as f64 / m as f64;
        let b = (k + 1) as f64 / m as f64;
        let last = *cum.last().unwrap_or(&0.0);
        cum.push(last + arc_length_between(path, a, b, 1));
    }
    let total = cum[m];
    let mut out = Vec::with_capacity(n + 1);
    out.push(0.0);
    for k in 1..n {
        let target = total * k as f64 / n as f64;
        let j = cum.partition_point(|&c| c < target).clamp(1, m);
        let (c0, c1) = (cum[j - 1], cum[j]);
        let (s0, s1) = ((j - 1) as f64 / m as f64, j as f64 / m as f64);
        let mut s = if c1 > c0 {
            s0 + (target - c0) / (c1 - c0) * (s1 - s0)
        } else {
            s0
        };
        for _ in 0..4 {
            let speed = path.d1(s).norm();
            if speed <= 1e-15 {
                break;
            }
            let err = c0 + arc_length_between(path, s0, s, 1) - target;
            s = (s - err / speed).clamp(s0, s1);
        }
        out.push(s);
    }
    out.push(1.0);
    out
}

/// A path in joint space sampled on a uniform grid of N segments, with exact
/// derivatives w.r.t. the path coordinate s ∈ [0, 1].
///
/// Row `2i` is grid point `s_i = i/N`, row `2i+1` the midpoint of segment `i`
/// (the optimiser evaluates torques there, eq. 4.15–4.18): `2N+1` rows in all,
/// `s_k = k/(2N)`. Serialises to the joint path file format
/// `{"ndof", "N", "s", "q", "dq", "ddq"}`.
///
/// ```
/// use rpar_sdk::{JointPath, JointTable};
///
/// // A straight line q(s) = s·(1, 2) on N = 2 segments.
/// let n = 2;
/// let s: Vec<f64> = (0..=2 * n).map(|k| k as f64 / (2 * n) as f64).collect();
/// let q = JointTable::from_rows(&s.iter().map(|&s| [s, 2.0 * s]).collect::<Vec<_>>()).unwrap();
/// let dq = JointTable::from_rows(&vec![[1.0, 2.0]; 2 * n + 1]).unwrap();
/// let ddq = JointTable::zeros(2 * n + 1, 2);
/// let path = JointPath::new(n, s, q, dq, ddq).unwrap();
/// assert_eq!(path.midpoint_q(1), &[0.75, 1.5]);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "JointPathFile", into = "JointPathFile")]
pub struct JointPath {
    n_segments: usize,
    s: Vec<f64>,
    q: JointTable,
    dq: JointTable,
    ddq: JointTable,
}

impl JointPath {
    /// A validated joint path: `2N+1` rows of equal width, `s_k = k/(2N)`
    /// (to 1e-9), every value finite.
    pub fn new(
        n_segments: usize,
        s: Vec<f64>,
        q: JointTable,
        dq: JointTable,
        ddq: JointTable,
    ) -> Result<Self, PlanError> {
        let bad = |m: String| Err(PlanError::InvalidPath(m));
        if n_segments == 0 {
            return bad("N must be at least 1".into());
        }
        let rows = 2 * n_segments + 1;
        if s.len() != rows {
            return bad(format!("s has {} values, expected 2N+1 = {rows}", s.len()));
        }
        for (k, &sk) in s.iter().enumerate() {
            let expected = k as f64 / (2 * n_segments) as f64;
            // Written so that a NaN stamp fails too.
            if (sk - expected).abs().partial_cmp(&1e-9) != Some(std::cmp::Ordering::Less) {
                return bad(format!("s[{k}] = {sk}, expected k/(2N) = {expected}"));
            }
        }
        let ndof = q.ndof();
        for (name, t) in [("q", &q), ("dq", &dq), ("ddq", &ddq)] {
            if t.rows() != rows {
                return bad(format!("{name} has {} rows, expected {rows}", t.rows()));
            }
            if t.ndof() != ndof || ndof == 0 {
                return bad(format!("{name} has {} joints, q has {ndof}", t.ndof()));
            }
            if let Some((r, j, v)) = t.first_non_finite() {
                return bad(format!("{name}[{r}][{j}] is not finite ({v})"));
            }
        }
        Ok(Self {
            n_segments,
            s,
            q,
            dq,
            ddq,
        })
    }

    /// Number of segments N.
    pub fn n_segments(&self) -> usize {
        self.n_segments
    }

    /// Number of joints.
    pub fn ndof(&self) -> usize {
        self.q.ndof()
    }

    /// The 2N+1 path coordinates.
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// q at all 2N+1 rows.
    pub fn q(&self) -> &JointTable {
        &self.q
    }

    /// dq/ds at all rows.
    pub fn dq(&self) -> &JointTable {
        &self.dq
    }

    /// d²q/ds² at all rows.
    pub fn ddq(&self) -> &JointTable {
        &self.ddq
    }

    /// q at grid point i (0 ≤ i ≤ N).
    pub fn grid_q(&self, i: usize) -> &[f64] {
        self.q.row(2 * i)
    }

    /// q at the midpoint of segment i (0 ≤ i < N).
    pub fn midpoint_q(&self, i: usize) -> &[f64] {
        self.q.row(2 * i + 1)
    }
}

/// The on-disk form of [`JointPath`].
#[derive(Serialize, Deserialize)]
struct JointPathFile {
    ndof: usize,
    #[serde(rename = "N")]
    n: usize,
    s: Vec<f64>,
    q: Vec<Vec<f64>>,
    dq: Vec<Vec<f64>>,
    ddq: Vec<Vec<f64>>,
}

impl TryFrom<JointPathFile> for JointPath {
    type Error = PlanError;
    fn try_from(f: JointPathFile) -> Result<Self, PlanError> {
        let table = |name: &str, rows: &[Vec<f64>]| {
            if let Some(k) = rows.iter().position(|r| r.len() != f.ndof) {
                return Err(PlanError::InvalidPath(format!(
                    "{name}[{k}] has {} values, ndof is {}",
                    rows[k].len(),
                    f.ndof
                )));
            }
            JointTable::from_rows(rows).ok_or_else(|| PlanError::InvalidPath(format!("{name} is empty")))
        };
        let q = table("q", &f.q)?;
        let dq = table("dq", &f.dq)?;
        let ddq = table("ddq", &f.ddq)?;
        JointPath::new(f.n, f.s, q, dq, ddq)
    }
}

impl From<JointPath> for JointPathFile {
    fn from(p: JointPath) -> Self {
        let rows = |t: &JointTable| t.iter_rows().map(<[f64]>::to_vec).collect();
        Self {
            ndof: p.ndof(),
            n: p.n_segments,
            q: rows(&p.q),
            dq: rows(&p.dq),
            ddq: rows(&p.ddq),
            s: p.s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A circle of radius r, traversed once: length 2πr, derivatives exact.
    struct Circle(f64);
    impl GeometricPath for Circle {
        fn position(&self, s: f64) -> Point3<f64> {
            let a = std::f64::consts::TAU * s;
            Point3::new(self.0 * a.cos(), self.0 * a.sin(), 0.0)
        }
        fn d1(&self, s: f64) -> Vector3<f64> {
            let a = std::f64::consts::TAU * s;
            std::f64::consts::TAU * self.0 * Vector3::new(-a.sin(), a.cos(), 0.0)
        }
        fn d2(&self, s: f64) -> Vector3<f64> {
            let a = std::f64::consts::TAU * s;
            -std::f64::consts::TAU.powi(2) * self.0 * Vector3::new(a.cos(), a.sin(), 0.0)
        }
    }

    /// p(s) = (s², 0, 0): speed 2s, so equal arc length at s = sqrt(k/N).
    struct Quadratic;
    impl GeometricPath for Quadratic {
        fn position(&self, s: f64) -> Point3<f64> {
            Point3::new(s * s, 0.0, 0.0)
        }
        fn d1(&self, s: f64) -> Vector3<f64> {
            Vector3::new(2.0 * s, 0.0, 0.0)
        }
        fn d2(&self, _s: f64) -> Vector3<f64> {
            Vector3::new(2.0, 0.0, 0.0)
        }
    }

    #[test]
    fn default_arc_length_is_exact_on_a_circle() {
        let c = Circle(0.1);
        assert!((c.arc_length() - std::f64::consts::TAU * 0.1).abs() < 1e-12);
    }

    #[test]
    fn arc_length_samples_invert_a_nonuniform_speed() {
        let s = Quadratic.arc_length_samples(10);
        assert_eq!(s.len(), 11);
        for (k, sk) in s.iter().enumerate() {
            let expected = (k as f64 / 10.0).sqrt();
            assert!((sk - expected).abs() < 1e-9, "s[{k}] = {sk}, expected {expected}");
        }
    }

    fn line_path(n: usize) -> JointPath {
        let s: Vec<f64> = (0..=2 * n).map(|k| k as f64 / (2 * n) as f64).collect();
        let q = JointTable::from_rows(&s.iter().map(|&s| [s, -s]).collect::<Vec<_>>()).expect("rows");
        let dq = JointTable::from_rows(&vec![[1.0, -1.0]; 2 * n + 1]).expect("rows");
        JointPath::new(n, s, q, dq, JointTable::zeros(2 * n + 1, 2)).expect("valid")
    }

    #[test]
    fn joint_path_file_round_trips() {
        let p = line_path(3);
        let json = serde_json::to_string(&p).expect("serialise");
        assert!(json.contains("\"N\":3"));
        let back: JointPath = serde_json::from_str(&json).expect("parse");
        assert_eq!(back, p);
    }

    #[test]
    fn malformed_joint_path_files_say_what_is_wrong() {
        let cases = [
            (r#"{"ndof":1,"N":1,"s":[0,0.5,1],"q":[[0],[0]],"dq":[[0],[0],[0]],"ddq":[[0],[0],[0]]}"#, "q has 2 rows"),
            (r#"{"ndof":1,"N":1,"s":[0,0.4,1],"q":[[0],[0],[0]],"dq":[[0],[0],[0]],"ddq":[[0],[0],[0]]}"#, "s[1] = 0.4"),
            (r#"{"ndof":2,"N":1,"s":[0,0.5,1],"q":[[0,1],[0],[0,1]],"dq":[[0],[0],[0]],"ddq":[[0],[0],[0]]}"#, "q[1] has 1 values"),
        ];
        for (text, needle) in cases {
            let err = serde_json::from_str::<JointPath>(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should mention {needle:?}");
        }
    }
}
