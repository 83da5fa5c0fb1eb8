//! The collision-free volume (eq. 4.1): a union of spheres of radius r0,
//! CFV = ∪ᵢ { X : |cᵢ − X| ≤ r0 }, for both modes.
//!
//! The index is a dense uniform grid over the spheres' bounding box (CSR:
//! one offset per cell, no hashing), cell edge ≥ 2·r0, each sphere binned
//! into every cell its bounding box overlaps (at most 2×2×2): a point query
//! — and a ball query, since a ball inside a sphere has its centre inside it
//! too — reads exactly one cell. Spheres added one at a time (a probe sweep)
//! wait in a short pending list, scanned by every query, and are binned in
//! one O(N) rebuild when the list grows past an eighth of the indexed ones.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The most cells a grid may have; beyond it the cell edge grows.
const MAX_CELLS: f64 = (1u64 << 21) as f64;
/// Pending spheres always tolerated before a rebuild.
const MIN_PENDING: usize = 256;

/// Why a CFV could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CfvError {
    /// r0 is not a positive finite length.
    #[error("CFV sphere radius r0 = {0} m must be finite and > 0")]
    BadRadius(f64),
    /// A centre is NaN or infinite.
    #[error("CFV sphere {index} has a non-finite centre")]
    NotFinite {
        /// Index of the sphere.
        index: usize,
    },
    /// The spheres span more than a floating-point extent can hold.
    #[error("CFV sphere {index} at {coordinate_m:e} m: the volume's extent is not finite (centres must be within ±1e150 m)")]
    TooLarge {
        /// Index of the sphere farthest out.
        index: usize,
        /// Its offending coordinate (m).
        coordinate_m: f64,
    },
    /// More spheres than the index holds.
    #[error("{0} CFV spheres: at most 2³² − 1")]
    TooMany(usize),
}

/// The largest |coordinate| accepted (m): far beyond any work cell, small
/// enough that extents and cell counts stay finite.
const MAX_COORDINATE: f64 = 1e150;

/// A union of equal spheres with O(1) point and ball queries.
#[derive(Clone, Debug)]
pub struct Cfv {
    r0: f64,
    centres: Vec<Point3<f64>>,
    origin: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    /// CSR offsets into `binned`, one per cell plus one.
    starts: Vec<u32>,
    /// Sphere centres, grouped by cell.
    binned: Vec<[f64; 3]>,
    /// Centres `indexed..` are not in the grid yet.
    indexed: usize,
}

/// What a CFV looks like in a file: the radius and the centres.
#[derive(Serialize, Deserialize)]
struct CfvFile {
    radius: f64,
    centres: Vec<Point3<f64>>,
}

/// |x − c|².
#[inline]
fn dist2(x: &Point3<f64>, c: &[f64; 3]) -> f64 {
    (x.x - c[0]).powi(2) + (x.y - c[1]).powi(2) + (x.z - c[2]).powi(2)
}

impl Serialize for Cfv {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        CfvFile { radius: self.r0, centres: self.centres.clone() }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Cfv {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let f = CfvFile::deserialize(d)?;
        Cfv::new(f.centres, f.radius).map_err(serde::de::Error::custom)
    }
}

fn check_centre(index: usize, c: &Point3<f64>) -> Result<(), CfvError> {
    if !c.coords.iter().all(|v| v.is_finite()) {
        return Err(CfvError::NotFinite { index });
    }
    if let Some(v) = c.coords.iter().find(|v| v.abs() > MAX_COORDINATE) {
        return Err(CfvError::TooLarge { index, coordinate_m: *v });
    }
    Ok(())
}

impl Cfv {
    /// Builds the index of `centres` with sphere radius `r0` (m). An empty
    /// set is allowed (it contains nothing).
    pub fn new(centres: Vec<Point3<f64>>, r0: f64) -> Result<Self, CfvError> {
        if !(r0.is_finite() && r0 > 0.0 && r0 <= MAX_COORDINATE) {
            return Err(CfvError::BadRadius(r0));
        }
        if centres.len() >= u32::MAX as usize {
            return Err(CfvError::TooMany(centres.len()));
        }
        for (index, c) in centres.iter().enumerate() {
            check_centre(index, c)?;
        }
        let mut cfv = Self { r0, centres, origin: [0.0; 3], cell: 2.0 * r0, dims: [1; 3], starts: vec![0, 0], binned: Vec::new(), indexed: 0 };
        cfv.rebuild();
        Ok(cfv)
    }

    /// An empty CFV of spheres of radius `r0` (m).
    pub fn empty(r0: f64) -> Result<Self, CfvError> {
        Self::new(Vec::new(), r0)
    }

    /// Adds one sphere (e.g. one probe sample of a sweep).
    pub fn push(&mut self, c: Point3<f64>) -> Result<(), CfvError> {
        check_centre(self.centres.len(), &c)?;
        if self.centres.len() + 1 >= u32::MAX as usize {
            return Err(CfvError::TooMany(self.centres.len() + 1));
        }
        self.centres.push(c);
        if self.centres.len() - self.indexed > MIN_PENDING.max(self.indexed / 8) {
            self.rebuild();
        }
        Ok(())
    }

    /// Bins every centre into a fresh grid over their bounding box.
    fn rebuild(&mut self) {
        let r0 = self.r0;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for c in &self.centres {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - r0);
                hi[k] = hi[k].max(c[k] + r0);
            }
        }
        if self.centres.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        // Centres are within ±1e150 m: the extents are finite, and so are
        // the cell counts computed in f64 (never an integer overflow).
        let extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let mut cell = 2.0 * r0;
        let cells_for = |cell: f64| -> f64 { extent.iter().map(|e| (e / cell).floor() + 1.0).product() };
        while cells_for(cell) > MAX_CELLS {
            cell *= 1.25;
        }
        let dims = [0, 1, 2].map(|k| ((extent[k] / cell).floor() as usize + 1).max(1));
        let ncells = dims[0] * dims[1] * dims[2];
        self.origin = lo;
        self.cell = cell;
        self.dims = dims;
        // Pass 1: count; pass 2: fill.
        let mut counts = vec![0u32; ncells + 1];
        for c in &self.centres {
            self.for_cells_of(c, |f| counts[f + 1] += 1);
        }
        for i in 0..ncells {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut binned = vec![[0.0; 3]; counts[ncells] as usize];
        for c in &self.centres {
            self.for_cells_of(c, |f| {
                binned[fill[f] as usize] = [c.x, c.y, c.z];
                fill[f] += 1;
            });
        }
        // Each cell's centres nearest its middle first: a `contains` query
        // (any centre within r0) then stops after a few for most points.
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let f = self.flat([x, y, z]);
                    let mid = [x, y, z].map(|i| i as f64 + 0.5);
                    let mid = [0, 1, 2].map(|k| lo[k] + mid[k] * cell);
                    let d2 = |c: &[f64; 3]| (0..3).map(|k| (c[k] - mid[k]).powi(2)).sum::<f64>();
                    binned[counts[f] as usize..counts[f + 1] as usize].sort_unstable_by(|a, b| d2(a).total_cmp(&d2(b)));
                }
            }
        }
        self.starts = counts;
        self.binned = binned;
        self.indexed = self.centres.len();
    }

    fn cell_of(&self, v: f64, k: usize) -> usize {
        (((v - self.origin[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
    }

    /// Calls `f` with every cell the bounding box of sphere `c` overlaps.
    fn for_cells_of(&self, c: &Point3<f64>, mut f: impl FnMut(usize)) {
        let a = [0, 1, 2].map(|k| self.cell_of(c[k] - self.r0, k));
        let b = [0, 1, 2].map(|k| self.cell_of(c[k] + self.r0, k));
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    f(self.flat([x, y, z]));
                }
            }
        }
    }

    fn flat(&self, i: [usize; 3]) -> usize {
        (i[2] * self.dims[1] + i[1]) * self.dims[0] + i[0]
    }

    /// Sphere radius r0 (m).
    pub fn radius(&self) -> f64 {
        self.r0
    }

    /// The sphere centres cᵢ, in insertion order.
    pub fn centres(&self) -> &[Point3<f64>] {
        &self.centres
    }

    /// N₀, the number of spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether the CFV has no sphere.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Whether some centre lies within `reach` of `x` (`reach ≤ r0`).
    fn any_within(&self, x: &Point3<f64>, reach: f64) -> bool {
        self.centre_within(x, reach).is_some()
    }

    /// A centre within `reach` of `x` (`reach ≤ r0`), if there is one.
    fn centre_within(&self, x: &Point3<f64>, reach: f64) -> Option<[f64; 3]> {
        let r2 = reach * reach;
        let near = |c: &[f64; 3]| dist2(x, c) <= r2;
        if let Some(c) = self.centres[self.indexed..].iter().map(|c| [c.x, c.y, c.z]).find(near) {
            return Some(c);
        }
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let u = (x[k] - self.origin[k]) / self.cell;
            // NaN-safe: a NaN coordinate is outside.
            if u.is_nan() || u < 0.0 || u >= self.dims[k] as f64 {
                return None;
            }
            idx[k] = u as usize;
        }
        let f = self.flat(idx);
        self.binned[self.starts[f] as usize..self.starts[f + 1] as usize].iter().copied().find(near)
    }

    /// Whether X ∈ CFV (eq. 4.1): some centre within r0.
    pub fn contains(&self, x: &Point3<f64>) -> bool {
        self.any_within(x, self.r0)
    }

    /// Whether the ball B(x, r) lies inside one sphere of the CFV
    /// (`|c − x| + r ≤ r0`, the containment test of eq. 4.2–4.3).
    pub fn contains_ball(&self, x: &Point3<f64>, r: f64) -> bool {
        let reach = self.r0 - r;
        // NaN-safe: a NaN radius contains nothing.
        reach >= 0.0 && self.any_within(x, reach)
    }

    /// Distance from `x` to the nearest sphere centre, `None` for an empty
    /// CFV. Inside the CFV (the common case: every sample of a valid
    /// motion) only `x`'s own cell is read: a centre within r0 of `x` has
    /// `x` in its bounding box, so it is binned there, and any centre that
    /// is not lies farther than r0. Otherwise the 3×3×3 cells around `x`
    /// (every centre within one cell edge of `x` is binned there), and all
    /// centres when none is that near (depths of violations).
    pub fn nearest_centre_distance(&self, x: &Point3<f64>) -> Option<f64> {
        let d = |c: &[f64; 3]| dist2(x, c).sqrt();
        let mut best = self.centres[self.indexed..].iter().map(|c| d(&[c.x, c.y, c.z])).fold(f64::INFINITY, f64::min);
        let u = [0, 1, 2].map(|k| (x[k] - self.origin[k]) / self.cell);
        let inside = self.indexed > 0 && (0..3).all(|k| u[k] >= 0.0 && u[k] < self.dims[k] as f64);
        if inside {
            let i = [0, 1, 2].map(|k| u[k] as usize);
            let own = self.flat(i);
            let own_best = self.binned[self.starts[own] as usize..self.starts[own + 1] as usize].iter().map(|c| dist2(x, c)).fold(f64::INFINITY, f64::min);
            if own_best <= self.r0 * self.r0 {
                return Some(best.min(own_best.sqrt()));
            }
            for z in i[2].saturating_sub(1)..=(i[2] + 1).min(self.dims[2] - 1) {
                for y in i[1].saturating_sub(1)..=(i[1] + 1).min(self.dims[1] - 1) {
                    for xi in i[0].saturating_sub(1)..=(i[0] + 1).min(self.dims[0] - 1) {
                        let f = self.flat([xi, y, z]);
                        for c in &self.binned[self.starts[f] as usize..self.starts[f + 1] as usize] {
                            best = best.min(d(c));
                        }
                    }
                }
            }
        }
        if !(inside && best <= self.cell) {
            best = best.min(self.centres[..self.indexed].iter().map(|c| d(&[c.x, c.y, c.z])).fold(f64::INFINITY, f64::min));
        }
        best.is_finite().then_some(best)
    }

    /// How far the ball B(x, r) lies inside one sphere of the CFV (m):
    /// `r0 − r − min |c − x|`; negative when it is outside every sphere
    /// (by that much, towards the nearest one). `None` for an empty CFV.
    pub fn ball_margin(&self, x: &Point3<f64>, r: f64) -> Option<f64> {
        self.nearest_centre_distance(x).map(|d| self.r0 - r - d)
    }

    /// The least [`ball_margin`](Self::ball_margin) over `points` (balls of
    /// radius `r`), to the bit; `None` when no point has one (an empty CFV).
    /// A point with a centre within `r0 − r − least` of it cannot lower the
    /// least so far, and one is usually found in the first few centres of
    /// its cell (nearest its middle first), so only the points that might
    /// are measured in full.
    pub fn least_ball_margin(&self, points: &[Point3<f64>], r: f64) -> Option<f64> {
        let mut least: Option<f64> = None;
        for x in points {
            if let Some(m) = least {
                let reach = self.r0 - r - m;
                // The same expression as the margin, so `≥ m` is exact.
                if let Some(c) = self.centre_within(x, reach)
                    && self.r0 - r - dist2(x, &c).sqrt() >= m
                {
                    continue;
                }
            }
            if let Some(m) = self.ball_margin(x, r) {
                least = Some(least.map_or(m, |l| l.min(m)));
            }
        }
        least
    }

    /// Whether every point is in the CFV.
    pub fn contains_all(&self, points: &[Point3<f64>]) -> bool {
        points.iter().all(|p| self.contains(p))
    }

    /// Index of the first point outside the CFV, if any (whole-path query).
    /// The points of one query are usually close together (a tool's
    /// cylinder), so the sphere that held the last one is tried first.
    pub fn first_outside(&self, points: &[Point3<f64>]) -> Option<usize> {
        let r2 = self.r0 * self.r0;
        let mut last: Option<[f64; 3]> = None;
        points.iter().position(|x| {
            if last.as_ref().is_some_and(|c| dist2(x, c) <= r2) {
                return false;
            }
            last = self.centre_within(x, self.r0);
            last.is_none()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(centres: &[Point3<f64>], reach: f64, x: &Point3<f64>) -> bool {
        centres.iter().any(|c| (c - x).norm() <= reach)
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn grid_agrees_with_brute_force_built_at_once_and_incrementally() {
        let mut seed = 12345u64;
        let centres: Vec<Point3<f64>> = (0..1500).map(|_| Point3::new(lcg(&mut seed) * 0.6, lcg(&mut seed) * 0.6, lcg(&mut seed) * 0.3)).collect();
        let whole = Cfv::new(centres.clone(), 0.03).expect("cfv");
        let mut swept = Cfv::empty(0.03).expect("empty");
        for c in &centres {
            swept.push(*c).expect("finite");
        }
        assert!(swept.indexed > 0 && swept.indexed < centres.len(), "some rebuilt, some pending");
        for _ in 0..5000 {
            let x = Point3::new(lcg(&mut seed) * 0.8, lcg(&mut seed) * 0.8, lcg(&mut seed) * 0.5);
            assert_eq!(whole.contains(&x), brute(&centres, 0.03, &x), "at {x:?}");
            assert_eq!(swept.contains(&x), brute(&centres, 0.03, &x), "at {x:?}");
            assert_eq!(swept.contains_ball(&x, 0.01), brute(&centres, 0.02, &x), "ball at {x:?}");
        }
    }

    #[test]
    fn nearest_centre_agrees_with_brute_force() {
        let mut seed = 777u64;
        let centres: Vec<Point3<f64>> = (0..800).map(|_| Point3::new(lcg(&mut seed) * 0.6, lcg(&mut seed) * 0.6, lcg(&mut seed) * 0.3)).collect();
        let mut swept = Cfv::empty(0.02).expect("empty");
        assert_eq!(swept.nearest_centre_distance(&Point3::origin()), None);
        for c in &centres {
            swept.push(*c).expect("finite");
        }
        for _ in 0..3000 {
            // Points inside the volume's box and up to twice as far out.
            let x = Point3::new(lcg(&mut seed) * 1.6, lcg(&mut seed) * 1.6, lcg(&mut seed) * 0.9);
            let brute = centres.iter().map(|c| (c - x).norm()).fold(f64::INFINITY, f64::min);
            let got = swept.nearest_centre_distance(&x).expect("non-empty");
            assert!((got - brute).abs() < 1e-12, "at {x:?}: {got} vs {brute}");
            let m = swept.ball_margin(&x, 0.005).expect("non-empty");
            assert_eq!(m >= 0.0, swept.contains_ball(&x, 0.005), "margin sign is containment at {x:?}");
        }
        // Points near a centre (up to 1.5 r0 off): inside the CFV the
        // answer comes from the point's own cell alone.
        let mut inside = 0;
        for k in 0..3000 {
            let c = centres[k % centres.len()];
            let x = c + nalgebra::Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5) * 0.06;
            let brute = centres.iter().map(|c| (c - x).norm()).fold(f64::INFINITY, f64::min);
            let got = swept.nearest_centre_distance(&x).expect("non-empty");
            assert!((got - brute).abs() < 1e-12, "near a centre at {x:?}: {got} vs {brute}");
            inside += usize::from(swept.contains(&x));
        }
        assert!(inside > 300 && inside < 2700, "{inside} of 3000 near points inside: both branches exercised");
    }

    #[test]
    fn the_least_ball_margin_of_a_cluster_is_the_least_of_its_points_to_the_bit() {
        let mut seed = 99u64;
        let r0 = 0.03;
        // Strokes of spheres 5 mm apart, as a probe sweep leaves them.
        let mut centres = Vec::new();
        for _ in 0..12 {
            let (a, d) = (Point3::new(lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.2), nalgebra::Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)).normalize());
            centres.extend((0..60).map(|k| a + d * (0.005 * k as f64)));
        }
        let cfv = Cfv::new(centres, r0).expect("cfv");
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..2000 {
            let mid = cfv.centres()[(lcg(&mut seed).abs() * 700.0) as usize] + nalgebra::Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.02;
            let pts: Vec<Point3<f64>> = (0..64).map(|_| mid + nalgebra::Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.03).collect();
            for r in [0.0, 0.004] {
                let each = pts.iter().filter_map(|p| cfv.ball_margin(p, r)).fold(f64::INFINITY, f64::min);
                let least = cfv.least_ball_margin(&pts, r).expect("non-empty");
                assert_eq!(least.to_bits(), each.to_bits(), "cluster at {mid:?}, r = {r}");
                if least >= 0.0 { inside += 1 } else { outside += 1 }
            }
        }
        assert!(inside > 100 && outside > 100, "{inside} clusters inside, {outside} reaching out");
        assert_eq!(Cfv::empty(r0).expect("empty").least_ball_margin(&[Point3::origin()], 0.0), None);
        assert_eq!(cfv.least_ball_margin(&[], 0.0), None);
    }

    #[test]
    fn first_outside_agrees_with_brute_force_on_clustered_points() {
        let mut seed = 4242u64;
        let r0 = 0.03;
        let centres: Vec<Point3<f64>> = (0..400).map(|_| Point3::new(lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.2)).collect();
        let cfv = Cfv::new(centres.clone(), r0).expect("cfv");
        let (mut some, mut none) = (0, 0);
        for _ in 0..2000 {
            // A cluster of 12 points within 4 cm, as a tool's cylinder.
            let mid = Point3::new(lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.2);
            let pts: Vec<Point3<f64>> = (0..12).map(|_| mid + nalgebra::Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5) * 0.04).collect();
            let brute = pts.iter().position(|x| !brute(&centres, r0, x));
            assert_eq!(cfv.first_outside(&pts), brute);
            if brute.is_some() { some += 1 } else { none += 1 }
        }
        assert!(some > 100 && none > 100, "{some} clusters with a point outside, {none} inside");
    }

    #[test]
    fn empty_huge_and_bad_inputs_are_errors_not_panics() {
        let empty = Cfv::new(Vec::new(), 0.02).expect("empty is allowed");
        assert!(!empty.contains(&Point3::origin()));
        assert!(matches!(Cfv::new(Vec::new(), 0.0), Err(CfvError::BadRadius(_))));
        assert!(matches!(Cfv::new(vec![Point3::new(f64::NAN, 0.0, 0.0)], 0.1), Err(CfvError::NotFinite { index: 0 })));
        // Extents that overflow (−1e308 and a far point) or cell counts that would.
        let far = vec![Point3::new(-1e308, 0.0, 0.0), Point3::new(1e308, 0.0, 0.0)];
        assert!(matches!(Cfv::new(far, 0.05), Err(CfvError::TooLarge { index: 0, .. })));
        let wide = Cfv::new(vec![Point3::new(-1e20, 0.0, 0.0), Point3::new(1e20, 1e20, 1e20)], 0.05).expect("finite extents are indexed");
        assert!(wide.contains(&Point3::new(1e20, 1e20, 1e20)) && !wide.contains(&Point3::origin()));
        let mut c = Cfv::empty(0.05).expect("empty");
        assert!(c.push(Point3::new(f64::INFINITY, 0.0, 0.0)).is_err() && c.is_empty());
        let text = ron::to_string(&wide).expect("serialise");
        let back: Cfv = ron::from_str(&text).expect("the file form reloads");
        assert_eq!((back.radius(), back.centres()), (wide.radius(), wide.centres()));
        assert!(ron::from_str::<Cfv>("(radius: -1.0, centres: [])").is_err(), "a bad file is refused by the same checks");
    }
}
