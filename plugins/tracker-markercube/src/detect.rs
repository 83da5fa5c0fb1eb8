//! ArUco detection with sub-pixel corner refinement by edge-line fitting.
//!
//! OpenCV 4.6's legacy `aruco::detectMarkers` finds the markers (corner
//! refinement off); each of the four marker edges is then located to a
//! fraction of a pixel by sampling the signed intensity gradient across it
//! (white outside, black border inside) at many points, the edge points are
//! undistorted, a straight line is fitted to each edge in normalised
//! coordinates (straight there, since the lens distortion is removed), and the
//! corners are the intersections of adjacent lines. This is unaffected by the
//! width of the white quiet zone, unlike `cornerSubPix` with its fixed window.
//!
//! **Thresholding windows.** OpenCV's default adaptive thresholding runs three
//! window sizes (3, 13, 23 px), each followed by a contour search: most of a
//! full-image detection. One 13-px window finds the cube's markers on the
//! synthetic test frames (1.0–1.5 m, 1024×768) as well and better (tip RMS
//! 2.08 → 1.12 mm, orientation 0.38 → 0.35° on `accuracy.rs`'s 33 frames;
//! fewer spurious candidates) in 40 % of the time, so it is tried first; an
//! image where it finds no wanted marker is searched again with the default
//! windows, so frames with much smaller or larger markers lose nothing.

use nalgebra::{Matrix2, Point2, Vector2};
use opencv::aruco;
use opencv::core::{self, Mat, MatTraitConst, Point2f, Ptr, Rect, Vector};
use opencv::prelude::*;

use crate::camera::CameraModel;
use crate::cube::DictionaryName;
use crate::error::{MarkerCubeError, Result};

/// One detected marker.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// ArUco id.
    pub id: i32,
    /// Corners in (distorted) pixels, ArUco order.
    pub pixels: [Point2<f64>; 4],
    /// Corners in undistorted normalised coordinates.
    pub normalized: [Vector2<f64>; 4],
    /// `true` when the edge-line refinement succeeded on all four edges.
    pub refined: bool,
    /// RMS distance (px) of the edge points from their fitted lines.
    pub edge_rms_px: f64,
}

impl Detection {
    /// Perimeter in pixels.
    pub fn perimeter(&self) -> f64 {
        (0..4).map(|k| (self.pixels[(k + 1) % 4] - self.pixels[k]).norm()).sum()
    }
}

/// Options of the corner refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// Run the edge-line refinement at all (off: OpenCV's contour corners).
    pub enabled: bool,
    /// Refinement passes (each re-centres the edge search on the last lines).
    pub passes: usize,
    /// Largest corner correction (px) accepted; beyond it the raw corner is kept.
    pub max_shift_px: f64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self { enabled: true, passes: 2, max_shift_px: 3.0 }
    }
}

/// ArUco detector for one dictionary.
pub struct Detector {
    dictionary: Ptr<aruco::Dictionary>,
    /// One thresholding window (13 px): tried first.
    params: Ptr<aruco::DetectorParameters>,
    /// OpenCV's default windows (3, 13, 23 px): when the first finds nothing.
    fallback_params: Ptr<aruco::DetectorParameters>,
    bits: usize,
    /// Corner refinement options.
    pub refine: RefineOptions,
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector").field("bits", &self.bits).field("refine", &self.refine).finish()
    }
}

/// A borrowed 8-bit grey image with bilinear sampling.
#[derive(Clone, Copy)]
pub struct GreyView<'a> {
    data: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
}

impl<'a> GreyView<'a> {
    /// Views a continuous CV_8UC1 matrix.
    pub fn new(img: &'a Mat) -> Result<Self> {
        if img.typ() != core::CV_8UC1 || !img.is_continuous() {
            return Err(MarkerCubeError::Invalid { what: "image", reason: "expected a continuous 8-bit grey image".into() });
        }
        let data = img.data_bytes().map_err(MarkerCubeError::cv("Mat::data_bytes"))?;
        let width = img.cols().max(0) as usize;
        Ok(Self { data, width, height: img.rows().max(0) as usize, stride: width })
    }

    /// Bilinear intensity at a sub-pixel position; `None` outside the image.
    pub fn sample(&self, x: f64, y: f64) -> Option<f64> {
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        if x0 + 1 >= self.width || y0 + 1 >= self.height {
            return None;
        }
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let i = y0 * self.stride + x0;
        let d = self.data;
        let a = f64::from(d[i]) * (1.0 - fx) + f64::from(d[i + 1]) * fx;
        let b = f64::from(d[i + self.stride]) * (1.0 - fx) + f64::from(d[i + self.stride + 1]) * fx;
        Some(a * (1.0 - fy) + b * fy)
    }
}

/// A grey, continuous 8-bit copy of `img` (or `img` itself when it already is).
pub fn to_grey(img: &Mat) -> Result<Mat> {
    let grey = if img.channels() == 3 {
        let mut g = Mat::default();
        opencv::imgproc::cvt_color_def(img, &mut g, opencv::imgproc::COLOR_BGR2GRAY).map_err(MarkerCubeError::cv("cvtColor"))?;
        g
    } else if img.channels() == 1 {
        img.try_clone().map_err(MarkerCubeError::cv("Mat::clone"))?
    } else {
        return Err(MarkerCubeError::Invalid { what: "image", reason: format!("{} channels, expected 1 or 3", img.channels()) });
    };
    if grey.depth() != core::CV_8U {
        let mut g8 = Mat::default();
        grey.convert_to(&mut g8, core::CV_8U, 1.0, 0.0).map_err(MarkerCubeError::cv("Mat::convertTo"))?;
        return Ok(g8);
    }
    Ok(grey)
}

impl Detector {
    /// A detector for `dictionary` with parameters tuned for small markers.
    pub fn new(dictionary: &DictionaryName) -> Result<Self> {
        let dict = dictionary.opencv()?;
        let create = || -> Result<Ptr<aruco::DetectorParameters>> {
            let mut p = aruco::DetectorParameters::create().map_err(MarkerCubeError::cv("aruco::DetectorParameters::create"))?;
            p.set_corner_refinement_method(aruco::CornerRefineMethod::CORNER_REFINE_NONE as i32);
            p.set_min_marker_perimeter_rate(0.02);
            Ok(p)
        };
        let mut params = create()?;
        params.set_adaptive_thresh_win_size_min(13);
        params.set_adaptive_thresh_win_size_max(13);
        Ok(Self { dictionary: dict, params, fallback_params: create()?, bits: dictionary.bits(), refine: RefineOptions::default() })
    }

    /// Detects markers whose id passes `wanted` in `img` (continuous 8-bit
    /// grey), optionally only inside `roi`, and refines their corners.
    pub fn detect(&self, img: &Mat, cam: &CameraModel, roi: Option<Rect>, wanted: &dyn Fn(i32) -> bool) -> Result<Vec<Detection>> {
        let found = self.detect_with(&self.params, img, cam, roi, wanted)?;
        if !found.is_empty() {
            return Ok(found);
        }
        self.detect_with(&self.fallback_params, img, cam, roi, wanted)
    }

    /// [`Self::detect`] with one parameter set.
    fn detect_with(&self, params: &Ptr<aruco::DetectorParameters>, img: &Mat, cam: &CameraModel, roi: Option<Rect>, wanted: &dyn Fn(i32) -> bool) -> Result<Vec<Detection>> {
        let mut corners: Vector<Vector<Point2f>> = Vector::new();
        let mut ids: Vector<i32> = Vector::new();
        let mut rejected: Vector<Vector<Point2f>> = Vector::new();
        let full = Rect::new(0, 0, img.cols(), img.rows());
        let (ox, oy) = match roi {
            Some(r) => {
                let r = intersect(r, full);
                if r.width < 8 || r.height < 8 {
                    return Ok(Vec::new());
                }
                let sub = Mat::roi(img, r).map_err(MarkerCubeError::cv("Mat::roi"))?;
                aruco::detect_markers(&sub, &self.dictionary, &mut corners, &mut ids, params, &mut rejected)
                    .map_err(MarkerCubeError::cv("aruco::detectMarkers"))?;
                (f64::from(r.x), f64::from(r.y))
            }
            None => {
                aruco::detect_markers(img, &self.dictionary, &mut corners, &mut ids, params, &mut rejected)
                    .map_err(MarkerCubeError::cv("aruco::detectMarkers"))?;
                (0.0, 0.0)
            }
        };
        let view = GreyView::new(img)?;
        let mut out = Vec::with_capacity(ids.len());
        for (id, quad) in ids.iter().zip(corners.iter()) {
            if !wanted(id) || quad.len() != 4 {
                continue;
            }
            let mut raw = [Point2::origin(); 4];
            for (k, c) in quad.iter().enumerate().take(4) {
                raw[k] = Point2::new(f64::from(c.x) + ox, f64::from(c.y) + oy);
            }
            out.push(self.refine_marker(&view, cam, id, raw));
        }
        Ok(out)
    }

    /// Refines the four corners of one marker (see the module docs).
    pub fn refine_marker(&self, view: &GreyView<'_>, cam: &CameraModel, id: i32, raw: [Point2<f64>; 4]) -> Detection {
        let unrefined = Detection {
            id,
            pixels: raw,
            normalized: raw.map(|p| cam.pixel_to_normalized(p)),
            refined: false,
            edge_rms_px: f64::NAN,
        };
        if !self.refine.enabled {
            return unrefined;
        }
        let mut current = raw;
        let mut result = None;
        for pass in 0..self.refine.passes.max(1) {
            match refine_once(view, cam, &current, self.bits, pass > 0) {
                Some((pixels, normalized, rms)) => {
                    if pixels.iter().zip(&raw).any(|(p, r)| (p - r).norm() > self.refine.max_shift_px) {
                        return unrefined;
                    }
                    current = pixels;
                    result = Some(Detection { id, pixels, normalized, refined: true, edge_rms_px: rms });
                }
                None => break,
            }
        }
        result.unwrap_or(unrefined)
    }
}

fn intersect(a: Rect, b: Rect) -> Rect {
    let x0 = a.x.max(b.x);
    let y0 = a.y.max(b.y);
    let x1 = (a.x + a.width).min(b.x + b.width);
    let y1 = (a.y + a.height).min(b.y + b.height);
    Rect::new(x0, y0, (x1 - x0).max(0), (y1 - y0).max(0))
}

/// A line `{p : n·p = c}` in normalised coordinates, `|n| = 1`.
#[derive(Clone, Copy)]
struct Line {
    n: Vector2<f64>,
    c: f64,
}

fn intersect_lines(a: Line, b: Line) -> Option<Vector2<f64>> {
    let m = Matrix2::new(a.n.x, a.n.y, b.n.x, b.n.y);
    let det = m.determinant();
    if det.abs() < 1e-6 {
        return None;
    }
    m.try_inverse().map(|inv| inv * Vector2::new(a.c, b.c))
}

/// Refined corners: pixels, undistorted normalised coordinates, edge RMS (px).
type RefinedCorners = ([Point2<f64>; 4], [Vector2<f64>; 4], f64);

/// One refinement pass; `None` when an edge cannot be fitted.
fn refine_once(
    view: &GreyView<'_>,
    cam: &CameraModel,
    quad: &[Point2<f64>; 4],
    bits: usize,
    fine: bool,
) -> Option<RefinedCorners> {
    let centroid = Point2::from((quad[0].coords + quad[1].coords + quad[2].coords + quad[3].coords) / 4.0);
    let cells = (bits + 2) as f64;
    let f = cam.focal();
    let mut lines = [Line { n: Vector2::zeros(), c: 0.0 }; 4];
    let mut sq_sum = 0.0;
    let mut count = 0usize;
    for k in 0..4 {
        let a = quad[k];
        let b = quad[(k + 1) % 4];
        let d = b - a;
        let len = d.norm();
        if !(len > 4.0) {
            return None;
        }
        let dir = d / len;
        let mut n = Vector2::new(-dir.y, dir.x);
        if n.dot(&(centroid - a)) < 0.0 {
            n = -n;
        }
        // Cell width across this edge: distance to the opposite edge / cells.
        let opp = (quad[(k + 2) % 4].coords + quad[(k + 3) % 4].coords) * 0.5 - (a.coords + b.coords) * 0.5;
        let cell = opp.dot(&n).abs() / cells;
        let reach = if fine { (0.45 * cell).clamp(0.6, 1.5) } else { (0.6 * cell).clamp(0.75, 3.0) };
        let samples = ((len / 0.75) as usize).clamp(8, 64);
        let mut pts: Vec<(Vector2<f64>, f64)> = Vec::with_capacity(samples);
        for i in 0..samples {
            let t = 0.12 + 0.76 * (i as f64 + 0.5) / samples as f64;
            let p = a + d * t;
            if let Some((s, w)) = edge_offset(view, p, n, reach) {
                let q = p + n * s;
                pts.push((cam.pixel_to_normalized(q), w));
            }
        }
        if pts.len() < 5 {
            return None;
        }
        let wmed = {
            let mut w: Vec<f64> = pts.iter().map(|p| p.1).collect();
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        };
        pts.retain(|p| p.1 > 0.3 * wmed);
        let mut line = fit_line(&pts)?;
        // One robust pass: drop points far off the first fit.
        let res: Vec<f64> = pts.iter().map(|(p, _)| (line.n.dot(p) - line.c).abs() * f).collect();
        let rms = (res.iter().map(|r| r * r).sum::<f64>() / res.len() as f64).sqrt();
        let keep: Vec<(Vector2<f64>, f64)> =
            pts.iter().zip(&res).filter(|(_, r)| **r <= (3.0 * rms).max(0.05)).map(|(p, _)| *p).collect();
        if keep.len() >= 5 && keep.len() < pts.len() {
            line = fit_line(&keep)?;
        }
        for (p, _) in &keep {
            let r = (line.n.dot(p) - line.c) * f;
            sq_sum += r * r;
            count += 1;
        }
        lines[k] = line;
    }
    let mut pixels = [Point2::origin(); 4];
    let mut normalized = [Vector2::zeros(); 4];
    for k in 0..4 {
        // Corner k lies on edge k−1 (from corner k−1) and edge k.
        let c = intersect_lines(lines[(k + 3) % 4], lines[k])?;
        normalized[k] = c;
        pixels[k] = cam.normalized_to_pixel(c);
    }
    Some((pixels, normalized, (sq_sum / count.max(1) as f64).sqrt()))
}

/// Weighted total-least-squares line through points.
fn fit_line(pts: &[(Vector2<f64>, f64)]) -> Option<Line> {
    let wsum: f64 = pts.iter().map(|p| p.1).sum();
    if !(wsum > 0.0) {
        return None;
    }
    let mean = pts.iter().fold(Vector2::zeros(), |acc, (p, w)| acc + p * *w) / wsum;
    let mut cov = Matrix2::zeros();
    for (p, w) in pts {
        let d = p - mean;
        cov += d * d.transpose() * *w;
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let i = if eig.eigenvalues[0] < eig.eigenvalues[1] { 0 } else { 1 };
    let n = eig.eigenvectors.column(i).into_owned();
    let n = n.try_normalize(1e-300)?;
    Some(Line { n, c: n.dot(&mean) })
}

/// Sub-pixel offset along `n` (pointing into the dark border) of the
/// white→black edge nearest to `p` within `±reach` px, and its gradient strength.
fn edge_offset(view: &GreyView<'_>, p: Point2<f64>, n: Vector2<f64>, reach: f64) -> Option<(f64, f64)> {
    const STEP: f64 = 0.25;
    const H: f64 = 0.75;
    let steps = (reach / STEP).ceil() as i32;
    let g = |s: f64| -> Option<f64> {
        let a = p + n * (s - H);
        let b = p + n * (s + H);
        Some(view.sample(a.x, a.y)? - view.sample(b.x, b.y)?)
    };
    let mut best = (0i32, f64::NEG_INFINITY);
    let mut vals = Vec::with_capacity((2 * steps + 3) as usize);
    for i in -steps - 1..=steps + 1 {
        vals.push(g(f64::from(i) * STEP)?);
    }
    for i in -steps..=steps {
        let v = vals[(i + steps + 1) as usize];
        if v > best.1 {
            best = (i, v);
        }
    }
    let (i, v) = best;
    if !(v > 8.0) || i == -steps || i == steps {
        return None;
    }
    let l = vals[(i + steps) as usize];
    let r = vals[(i + steps + 2) as usize];
    let denom = l - 2.0 * v + r;
    let delta = if denom < 0.0 { (0.5 * (l - r) / denom).clamp(-0.5, 0.5) } else { 0.0 };
    Some(((f64::from(i) + delta) * STEP, v))
}
