//! The renderer: planar textured patches into both cameras by inverse
//! mapping (distorted, unrectified, anti-aliased), lighting, blur, noise.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use opencv::aruco;
use opencv::core::{self, Mat, MatTraitConst, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cube::CubeModel;
use crate::error::{MarkerCubeError, Result};
use crate::stereo_rig::{Side, StereoRig};


/// Rendering options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Gaussian blur σ range (px), drawn per frame.
    pub blur_sigma: (f64, f64),
    /// Sensor noise σ (grey levels).
    pub noise_sigma: f64,
    /// Sub-samples per pixel side (anti-aliasing).
    pub supersample: usize,
    /// Global illumination gain range, drawn per frame.
    pub gain: (f64, f64),
    /// Number of background markers of other ids.
    pub clutter_markers: usize,
    /// Probability that a finger occludes part of the cube.
    pub occlusion_probability: f64,
    /// White margin (m) printed around each cube marker.
    pub quiet_zone: f64,
    /// Motion-blur streak length range (px), drawn per frame; `(0, 0)`: none.
    /// The streak follows the cube's image motion (see [`Scene::streak_px`]).
    pub motion_blur_px: (f64, f64),
}

impl RenderOptions {
    /// The options of replayed recordings (provider key `replay`): the
    /// defaults, but the occluding finger crosses the cube on 3 % of the
    /// frames instead of 15 % (a replay shows a probe being used, not a stress test).
    pub fn replay() -> Self {
        Self { occlusion_probability: 0.03, ..Self::default() }
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            blur_sigma: (0.5, 1.0),
            noise_sigma: 2.0,
            supersample: 3,
            gain: (0.65, 1.15),
            clutter_markers: 8,
            occlusion_probability: 0.15,
            quiet_zone: 0.005,
            motion_blur_px: (0.0, 0.0),
        }
    }
}

/// What a patch shows.
#[derive(Clone, Debug)]
pub enum Texture {
    /// A uniform reflectance in [0, 1].
    Uniform(f32),
    /// An ArUco marker (cells row-major, 1 = white) of side `side` (m) with a
    /// white margin out to the patch border.
    Marker {
        /// Cell values, `cells × cells`, 1 = white.
        bits: Arc<Vec<u8>>,
        /// Cells per side (bits + 2 border cells).
        cells: usize,
        /// Side of the black-bordered marker (m).
        side: f64,
    },
    /// A grey image (row-major, top row first) stretched over the whole patch.
    Image {
        /// Pixels.
        data: Arc<Vec<u8>>,
        /// Width (px).
        width: usize,
        /// Height (px).
        height: usize,
    },
}

/// A textured planar rectangle, centred on its frame's origin in its xy plane
/// (x right, y up as printed, z out of the visible side).
#[derive(Clone, Debug)]
pub struct Patch {
    /// `T_C_patch`.
    pub pose: Isometry3<f64>,
    /// Half extents (m) along x and y.
    pub half: Vector2<f64>,
    /// The texture.
    pub texture: Texture,
    /// `true`: visible from the front side only (faces of a solid).
    pub one_sided: bool,
    /// Lambert shading applies.
    pub shaded: bool,
}

const WHITE: f32 = 0.85;
const BLACK: f32 = 0.06;

impl Patch {
    fn reflectance(&self, u: f64, v: f64) -> Option<f32> {
        if u.abs() > self.half.x || v.abs() > self.half.y {
            return None;
        }
        Some(match &self.texture {
            Texture::Uniform(r) => *r,
            Texture::Marker { bits, cells, side } => {
                let h = 0.5 * side;
                if u.abs() >= h || v.abs() >= h {
                    WHITE
                } else {
                    let col = (((u + h) / side) * *cells as f64).floor() as usize;
                    let row = (((h - v) / side) * *cells as f64).floor() as usize;
                    let b = bits.get(row.min(cells - 1) * cells + col.min(cells - 1)).copied().unwrap_or(0);
                    if b > 0 { WHITE } else { BLACK }
                }
            }
            Texture::Image { data, width, height } => {
                let col = (((u + self.half.x) / (2.0 * self.half.x)) * *width as f64).floor() as usize;
                let row = (((self.half.y - v) / (2.0 * self.half.y)) * *height as f64).floor() as usize;
                let p = data.get(row.min(height - 1) * width + col.min(width - 1)).copied().unwrap_or(0);
                BLACK + (WHITE - BLACK) * f32::from(p) / 255.0
            }
        })
    }
}

/// A scene for one frame: the patches (in C) and the lighting.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Patches, painted in order (far first).
    pub patches: Vec<Patch>,
    /// Illumination gain.
    pub gain: f64,
    /// Horizontal illumination gradient (relative change across the image).
    pub gradient: f64,
    /// Direction towards the light, in C.
    pub light: Vector3<f64>,
    /// Blur σ (px).
    pub blur_sigma: f64,
    /// Motion blur: the image displacement (px) during the exposure, as a
    /// uniform streak centred on the rendered pose, so the ground truth is the
    /// pose at mid-exposure. Zero: none. (The whole image is streaked, as when
    /// the camera shakes; the cube's own streak is what the tracker meets.)
    pub streak_px: Vector2<f64>,
    /// Seed of the background and the noise.
    pub seed: u64,
}

/// One rendered stereo frame with its ground truth.
#[derive(Debug)]
pub struct SyntheticFrame {
    /// Left image (8-bit grey).
    pub left: Mat,
    /// Right image.
    pub right: Mat,
    /// Time stamp (s).
    pub stamp: f64,
    /// True `T_C_T`, `None` when the cube is not in the scene.
    pub truth: Option<Isometry3<f64>>,
    /// Per cube marker: `(id, [visible left, visible right])` — facing the
    /// camera within [`VISIBLE_MAX_ANGLE_DEG`], fully inside the image, unoccluded.
    pub visible: Vec<(i32, [bool; 2])>,
}

impl SyntheticFrame {
    /// `true` when at least one marker is visible in both views.
    pub fn stereo_visible(&self) -> bool {
        self.visible.iter().any(|(_, v)| v[0] && v[1])
    }
}

/// Largest angle (deg) between a marker's normal and the viewing ray for the
/// marker to count as visible in the ground truth.
pub const VISIBLE_MAX_ANGLE_DEG: f64 = 70.0;

/// Renders scenes into both cameras of a rig.
pub struct SyntheticRenderer {
    rig: StereoRig,
    /// Undistorted normalised coordinates at each pixel centre, per camera, `(w+1)×(h+1)`.
    maps: [Vec<[f32; 2]>; 2],
    noise: Vec<f32>,
    bitmaps: HashMap<i32, Arc<Vec<u8>>>,
    dictionary: core::Ptr<aruco::Dictionary>,
    pub(super) cells: usize,
    /// Options.
    pub options: RenderOptions,
}

impl std::fmt::Debug for SyntheticRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SyntheticRenderer").field("options", &self.options).finish()
    }
}

impl SyntheticRenderer {
    /// A renderer for `rig` drawing markers of `cube`'s dictionary.
    pub fn new(rig: StereoRig, cube: &CubeModel, options: RenderOptions) -> Result<Self> {
        let (w, h) = (rig.image_width as usize, rig.image_height as usize);
        let map = |cam: &crate::camera::CameraModel| -> Vec<[f32; 2]> {
            let mut m = Vec::with_capacity((w + 1) * (h + 1));
            for y in 0..=h {
                for x in 0..=w {
                    let n = cam.pixel_to_normalized(Point2::new(x as f64, y as f64));
                    m.push([n.x as f32, n.y as f32]);
                }
            }
            m
        };
        let maps = [map(&rig.left), map(&rig.right)];
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
        let noise = (0..1 << 20)
            .map(|_| {
                let u1: f64 = rng.random::<f64>().max(1e-300);
                let u2: f64 = rng.random::<f64>();
                ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
            })
            .collect();
        Ok(Self {
            rig,
            maps,
            noise,
            bitmaps: HashMap::new(),
            dictionary: cube.dictionary.opencv()?,
            cells: cube.dictionary.bits() + 2,
            options,
        })
    }

    /// The rig.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The cell bitmap (1 = white) of marker `id`, from OpenCV's dictionary.
    pub fn marker_bits(&mut self, id: i32) -> Result<Arc<Vec<u8>>> {
        if let Some(b) = self.bitmaps.get(&id) {
            return Ok(b.clone());
        }
        let mut img = Mat::default();
        aruco::draw_marker(&self.dictionary, id, self.cells as i32, &mut img, 1)
            .map_err(MarkerCubeError::cv("aruco::drawMarker"))?;
        let data = img.data_bytes().map_err(MarkerCubeError::cv("Mat::data_bytes"))?;
        let bits: Arc<Vec<u8>> = Arc::new(data.iter().map(|&v| u8::from(v > 127)).collect());
        self.bitmaps.insert(id, bits.clone());
        Ok(bits)
    }

    /// A printed marker `id` of side `side` (m) with its white quiet zone at
    /// `T_C_M` (e.g. a registration fiducial lying on the table).
    pub fn marker_patch(&mut self, id: i32, side: f64, t_c_m: &Isometry3<f64>) -> Result<Patch> {
        let bits = self.marker_bits(id)?;
        let h = 0.5 * side + self.options.quiet_zone;
        Ok(Patch { pose: *t_c_m, half: Vector2::new(h, h), texture: Texture::Marker { bits, cells: self.cells, side }, one_sided: true, shaded: true })
    }

    /// Patches of the probe (cube body, markers, handle) at `T_C_T`.
    pub fn probe_patches(&mut self, cube: &CubeModel, t_c_t: &Isometry3<f64>) -> Result<Vec<Patch>> {
        let mut out = Vec::new();
        // Handle: a dark ribbon from the cube centre to the tip, turned towards the camera.
        let tip = t_c_t.transform_point(&Point3::from(cube.tip));
        let centre = t_c_t.transform_point(&Point3::origin());
        let axis = tip - centre;
        let mid = Point3::from((tip.coords + centre.coords) * 0.5);
        if let Some(x) = axis.try_normalize(1e-9) {
            let view = mid.coords.normalize();
            if let Some(y) = view.cross(&x).try_normalize(1e-6) {
                let z = x.cross(&y);
                let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]));
                out.push(Patch {
                    pose: Isometry3::from_parts(Translation3::from(mid.coords), rot),
                    half: Vector2::new(0.5 * axis.norm(), 0.006),
                    texture: Texture::Uniform(0.25),
                    one_sided: false,
                    shaded: false,
                });
            }
        }
        // Cube body (grey faces), then the markers with their white quiet zones.
        let edge = cube.markers.iter().map(|m| m.side).fold(0.0, f64::max) + 2.0 * self.options.quiet_zone;
        for (n, up) in [
            (Vector3::x(), Vector3::z()),
            (-Vector3::x(), Vector3::z()),
            (Vector3::y(), Vector3::z()),
            (-Vector3::y(), Vector3::z()),
            (Vector3::z(), Vector3::x()),
            (-Vector3::z(), Vector3::x()),
        ] {
            let right = up.cross(&n);
            let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[right, up, n]));
            let face = Isometry3::from_parts(Translation3::from(n * (0.5 * edge - 0.0002)), rot);
            out.push(Patch {
                pose: t_c_t * face,
                half: Vector2::new(0.5 * edge, 0.5 * edge),
                texture: Texture::Uniform(0.45),
                one_sided: true,
                shaded: true,
            });
        }
        for m in &cube.markers {
            out.push(self.marker_patch(m.id, m.side, &(t_c_t * m.pose))?);
        }
        Ok(out)
    }

    /// Renders a scene into both cameras.
    pub fn render(&self, scene: &Scene) -> Result<[Mat; 2]> {
        Ok([self.render_side(scene, Side::Left)?, self.render_side(scene, Side::Right)?])
    }

    fn render_side(&self, scene: &Scene, side: Side) -> Result<Mat> {
        let (w, h) = (self.rig.image_width as usize, self.rig.image_height as usize);
        let mut rng = ChaCha8Rng::seed_from_u64(scene.seed ^ ((side.index() as u64 + 1) * 0x9e37_79b9));
        // Background: smooth grey with random boxes, lines and blobs.
        let mut bg = Mat::new_rows_cols_with_default(h as i32, w as i32, core::CV_8UC1, Scalar::all(90.0 + 60.0 * rng.random::<f64>()))
            .map_err(MarkerCubeError::cv("Mat::new"))?;
        for _ in 0..25 {
            let x = rng.random_range(0..w as i32);
            let y = rng.random_range(0..h as i32);
            let c = Scalar::all(rng.random_range(20.0..235.0));
            match rng.random_range(0..3) {
                0 => imgproc::rectangle(&mut bg, Rect::new(x, y, rng.random_range(10..200), rng.random_range(10..200)), c, -1, imgproc::LINE_8, 0),
                1 => imgproc::circle(&mut bg, core::Point::new(x, y), rng.random_range(5..80), c, -1, imgproc::LINE_AA, 0),
                _ => imgproc::line(&mut bg, core::Point::new(x, y), core::Point::new(rng.random_range(0..w as i32), rng.random_range(0..h as i32)), c, rng.random_range(1..6), imgproc::LINE_AA, 0),
            }
            .map_err(MarkerCubeError::cv("imgproc draw"))?;
        }
        let bgd = bg.data_bytes().map_err(MarkerCubeError::cv("Mat::data_bytes"))?;
        let gain = scene.gain as f32;
        let mut buf: Vec<f32> = bgd.iter().map(|&v| f32::from(v) * gain).collect();
        let t_s_c = match side {
            Side::Left => Isometry3::identity(),
            Side::Right => self.rig.right_from_left(),
        };
        let cam = *self.rig.camera(side);
        let map = &self.maps[side.index()];
        let s = self.options.supersample.max(1);
        let inv = 1.0 / (s * s) as f32;
        for patch in &scene.patches {
            let pose = t_s_c * patch.pose;
            let o = pose.translation.vector;
            let n = pose.rotation * Vector3::z();
            if patch.one_sided && n.dot(&(-o)) <= 0.0 {
                continue;
            }
            let shade = if patch.shaded {
                let l = (t_s_c.rotation * scene.light).normalize();
                (0.45 + 0.55 * n.dot(&l).max(0.0)) as f32
            } else {
                1.0
            };
            // Bounding box of the projected patch.
            let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
            let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
            let mut ok = true;
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)] {
                let p = pose.transform_point(&Point3::new(sx * patch.half.x, sy * patch.half.y, 0.0));
                match cam.project(&p) {
                    Some(q) => {
                        lo = Point2::new(lo.x.min(q.x), lo.y.min(q.y));
                        hi = Point2::new(hi.x.max(q.x), hi.y.max(q.y));
                    }
                    None => ok = false,
                }
            }
            if !ok {
                continue;
            }
            let x0 = (lo.x - 3.0).floor().max(0.0) as usize;
            let y0 = (lo.y - 3.0).floor().max(0.0) as usize;
            let x1 = ((hi.x + 3.0).ceil().max(0.0) as usize).min(w - 1);
            let y1 = ((hi.y + 3.0).ceil().max(0.0) as usize).min(h - 1);
            if x0 > x1 || y0 > y1 {
                continue;
            }
            let rinv = pose.rotation.inverse();
            let nd = n.dot(&o);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let gx = 1.0 + scene.gradient as f32 * (x as f32 / w as f32 - 0.5);
                    let mut acc = 0.0f32;
                    let mut hits = 0usize;
                    for j in 0..s {
                        let fy = (j as f32 + 0.5) / s as f32 - 0.5;
                        for i in 0..s {
                            let fx = (i as f32 + 0.5) / s as f32 - 0.5;
                            let ray = ray_at(map, w, x, y, fx, fy);
                            let d = Vector3::new(f64::from(ray[0]), f64::from(ray[1]), 1.0);
                            let denom = n.dot(&d);
                            if denom.abs() < 1e-12 {
                                continue;
                            }
                            let t = nd / denom;
                            if t <= 0.0 {
                                continue;
                            }
                            let local = rinv * (d * t - o);
                            if let Some(r) = patch.reflectance(local.x, local.y) {
                                acc += 255.0 * r * shade * gain * gx;
                                hits += 1;
                            }
                        }
                    }
                    if hits > 0 {
                        let idx = y * w + x;
                        let cover = hits as f32 * inv;
                        buf[idx] = buf[idx] * (1.0 - cover) + acc * inv;
                    }
                }
            }
        }
        let img = Mat::new_rows_cols_with_data(h as i32, w as i32, &buf).map_err(MarkerCubeError::cv("Mat::new_rows_cols_with_data"))?;
        let mut blurred = Mat::default();
        imgproc::gaussian_blur(&img, &mut blurred, Size::new(0, 0), scene.blur_sigma, scene.blur_sigma, core::BORDER_REPLICATE)
            .map_err(MarkerCubeError::cv("GaussianBlur"))?;
        // The streak after the optics' blur: both are convolutions, so the order does not matter.
        if let Some(kernel) = streak_kernel(&scene.streak_px)? {
            let sharp = std::mem::take(&mut blurred);
            imgproc::filter_2d(&sharp, &mut blurred, -1, &kernel, core::Point::new(-1, -1), 0.0, core::BORDER_REPLICATE).map_err(MarkerCubeError::cv("filter2D"))?;
        }
        let mut noisy: Vec<f32> = Vec::with_capacity(w * h);
        let data = blurred.data_typed::<f32>().map_err(MarkerCubeError::cv("Mat::data_typed"))?;
        let mask = self.noise.len() - 1;
        let off = rng.random_range(0..self.noise.len());
        let sigma = self.options.noise_sigma as f32;
        for (i, v) in data.iter().enumerate() {
            noisy.push(v + sigma * self.noise[(i.wrapping_mul(7919) + off) & mask]);
        }
        let noisy = Mat::new_rows_cols_with_data(h as i32, w as i32, &noisy).map_err(MarkerCubeError::cv("Mat::new_rows_cols_with_data"))?;
        let mut out = Mat::default();
        noisy.convert_to(&mut out, core::CV_8U, 1.0, 0.0).map_err(MarkerCubeError::cv("Mat::convertTo"))?;
        Ok(out)
    }

    /// Visibility of each cube marker in each camera (see [`SyntheticFrame::visible`]).
    pub fn visibility(&self, cube: &CubeModel, t_c_t: &Isometry3<f64>, occluders: &[Patch]) -> Vec<(i32, [bool; 2])> {
        let cos_max = VISIBLE_MAX_ANGLE_DEG.to_radians().cos();
        cube.markers
            .iter()
            .map(|m| {
                let mut vis = [false; 2];
                for side in Side::BOTH {
                    let t_s_c = match side {
                        Side::Left => Isometry3::identity(),
                        Side::Right => self.rig.right_from_left(),
                    };
                    let pose = t_s_c * t_c_t * m.pose;
                    let c = pose.translation.vector;
                    let n = pose.rotation * Vector3::z();
                    let facing = n.dot(&(-c)) / c.norm();
                    let inside = m.corners.iter().all(|p| {
                        self.rig
                            .project(side, &t_c_t.transform_point(p))
                            .is_some_and(|q| self.rig.in_image(&q, 3.0))
                    });
                    let occluded = occluders.iter().any(|occ| {
                        let op = t_s_c * occ.pose;
                        (0..5).any(|i| {
                            (0..5).any(|j| {
                                let local = Point3::new((i as f64 / 4.0 - 0.5) * m.side, (j as f64 / 4.0 - 0.5) * m.side, 0.0);
                                hits(&op, occ.half, &pose.transform_point(&local).coords)
                            })
                        })
                    });
                    vis[side.index()] = facing > cos_max && inside && !occluded;
                }
                (m.id, vis)
            })
            .collect()
    }
}

/// `true` when the segment from the camera centre to `x` crosses the patch.
fn hits(pose: &Isometry3<f64>, half: Vector2<f64>, x: &Vector3<f64>) -> bool {
    let n = pose.rotation * Vector3::z();
    let o = pose.translation.vector;
    let denom = n.dot(x);
    if denom.abs() < 1e-12 {
        return false;
    }
    let t = n.dot(&o) / denom;
    if !(t > 0.0 && t < 1.0) {
        return false;
    }
    let local = pose.rotation.inverse() * (x * t - o);
    local.x.abs() <= half.x && local.y.abs() <= half.y
}

fn ray_at(map: &[[f32; 2]], w: usize, x: usize, y: usize, fx: f32, fy: f32) -> [f32; 2] {
    // Bilinear interpolation of the undistortion map around pixel (x, y).
    let (bx, tx) = if fx < 0.0 { (x.saturating_sub(1), 1.0 + fx) } else { (x, fx) };
    let (by, ty) = if fy < 0.0 { (y.saturating_sub(1), 1.0 + fy) } else { (y, fy) };
    let stride = w + 1;
    let i = by * stride + bx;
    let a = map[i];
    let b = map[i + 1];
    let c = map[i + stride];
    let d = map[i + stride + 1];
    let mut out = [0.0f32; 2];
    for k in 0..2 {
        let top = a[k] * (1.0 - tx) + b[k] * tx;
        let bot = c[k] * (1.0 - tx) + d[k] * tx;
        out[k] = top * (1.0 - ty) + bot * ty;
    }
    out
}

/// The CV_32F kernel of a uniform line of `streak` px centred on the pixel
/// (the exposure's box-shaped time window); `None` below 0.5 px.
fn streak_kernel(streak: &Vector2<f64>) -> Result<Option<Mat>> {
    let len = streak.norm();
    if !(len >= 0.5) {
        return Ok(None);
    }
    // An odd kernel wide enough for the streak, filled by sub-sampling the segment.
    let half = (0.5 * len).ceil() as i32 + 1;
    let side = 2 * half + 1;
    let mut kernel = vec![0.0f32; (side * side) as usize];
    let samples = (8.0 * len).ceil() as usize;
    for k in 0..samples {
        let s = (k as f64 + 0.5) / samples as f64 - 0.5;
        let (x, y) = (f64::from(half) + s * streak.x, f64::from(half) + s * streak.y);
        // Bilinear splat keeps the streak's position sub-pixel exact.
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        for (dx, dy, wgt) in [(0, 0, (1.0 - fx) * (1.0 - fy)), (1, 0, fx * (1.0 - fy)), (0, 1, (1.0 - fx) * fy), (1, 1, fx * fy)] {
            let (xi, yi) = (x0 as i32 + dx, y0 as i32 + dy);
            if (0..side).contains(&xi) && (0..side).contains(&yi) {
                kernel[(yi * side + xi) as usize] += (wgt / samples as f64) as f32;
            }
        }
    }
    let kernel = Mat::new_rows_cols_with_data(side, side, &kernel).map_err(MarkerCubeError::cv("Mat::new_rows_cols_with_data"))?;
    kernel.try_clone().map(Some).map_err(MarkerCubeError::cv("Mat::clone"))
}
