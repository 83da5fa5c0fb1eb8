//! A synthetic stereo renderer for ground-truth tests and the demo.
//!
//! Each planar patch (cube faces with their ArUco markers, the probe handle,
//! background markers of other ids, an occluding finger) is rendered into
//! both cameras of a [`StereoRig`] by *inverse mapping*: every pixel (3×3
//! sub-samples) is undistorted to a viewing ray, the ray is intersected with
//! the patch plane and the patch texture is looked up there. The images are
//! therefore distorted, unrectified and anti-aliased, as a real camera's.
//! Lighting (gain, gradient, Lambert shading per face), Gaussian blur,
//! sensor noise, background clutter and occlusion vary per frame from a seed.
//!
//! [`ProbeRecording`] is a recorded probe motion in the robot base frame B
//! (provider key `replay`); [`SyntheticSequence::replay`] renders it through a
//! stored registration `T_C_B`, so the real tracker pipeline (render → detect
//! → triangulate → fit → filter) reproduces it in B.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use opencv::aruco;
use opencv::core::{self, Mat, MatTraitConst, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::cube::{CubeModel, local_square};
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
    cells: usize,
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
            let bits = self.marker_bits(m.id)?;
            let h = 0.5 * m.side + self.options.quiet_zone;
            out.push(Patch {
                pose: t_c_t * m.pose,
                half: Vector2::new(h, h),
                texture: Texture::Marker { bits, cells: self.cells, side: m.side },
                one_sided: true,
                shaded: true,
            });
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

/// How the probe moves in a [`SyntheticSequence`].
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// An independent random pose per frame: depth in `depth` (m), uniform random orientation.
    RandomPoses {
        /// Depth range (m) of the cube centre.
        depth: (f64, f64),
    },
    /// A smooth Lissajous sweep at 1.0–1.5 m with a slowly turning cube.
    Smooth,
    /// Rotations about a fixed tip point `tip_c` (in C), up to `amplitude` rad.
    Pivot {
        /// The fixed tip position in C (m).
        tip_c: Point3<f64>,
        /// Largest tilt (rad).
        amplitude: f64,
    },
    /// Given poses `T_C_T`, one per frame (cycled).
    Scripted(Vec<Isometry3<f64>>),
}

/// A scripted sequence of synthetic stereo frames.
#[derive(Clone, Debug)]
pub struct SequenceConfig {
    /// Number of frames.
    pub frames: usize,
    /// Frame rate (Hz).
    pub fps: f64,
    /// The probe motion.
    pub motion: Motion,
    /// Every `n`-th frame has no cube in the scene (`None`: never).
    pub cube_absent_every: Option<usize>,
    /// Seed of everything random.
    pub seed: u64,
}

impl Default for SequenceConfig {
    fn default() -> Self {
        Self { frames: 60, fps: 30.0, motion: Motion::Smooth, cube_absent_every: None, seed: 1 }
    }
}

/// A deterministic synthetic stereo sequence.
#[derive(Debug)]
pub struct SyntheticSequence {
    renderer: SyntheticRenderer,
    cube: CubeModel,
    /// The configuration.
    pub config: SequenceConfig,
}

impl SyntheticSequence {
    /// A sequence of `cube` on `rig`.
    pub fn new(rig: StereoRig, cube: CubeModel, render: RenderOptions, config: SequenceConfig) -> Result<Self> {
        let renderer = SyntheticRenderer::new(rig, &cube, render)?;
        Ok(Self { renderer, cube, config })
    }

    /// The renderer.
    pub fn renderer(&self) -> &SyntheticRenderer {
        &self.renderer
    }

    /// The true probe pose `T_C_T` of frame `i` (ignoring `cube_absent_every`).
    pub fn pose(&self, i: usize) -> Isometry3<f64> {
        let t = i as f64 / self.config.fps;
        match &self.config.motion {
            Motion::RandomPoses { depth } => {
                let mut rng = ChaCha8Rng::seed_from_u64(self.config.seed.wrapping_mul(1_000_003).wrapping_add(i as u64));
                let z = rng.random_range(depth.0..depth.1);
                let x = 0.06 + rng.random_range(-0.3..0.3) * z;
                let y = rng.random_range(-0.22..0.22) * z;
                Isometry3::from_parts(Translation3::new(x, y, z), random_rotation(&mut rng))
            }
            Motion::Smooth => {
                let p = Vector3::new(0.06 + 0.25 * (0.7 * t).sin(), 0.12 * (1.1 * t).sin(), 1.25 + 0.22 * (0.5 * t).sin());
                let r = UnitQuaternion::from_euler_angles(-1.2 + 0.4 * (0.9 * t).sin(), 0.3 * (0.6 * t).cos(), 0.8 * t);
                Isometry3::from_parts(Translation3::from(p), r)
            }
            Motion::Pivot { tip_c, amplitude } => {
                let mut rng = ChaCha8Rng::seed_from_u64(self.config.seed.wrapping_mul(7_000_003).wrapping_add(i as u64));
                // Probe pointing away from the camera and down, tilted randomly about the tip.
                let base = UnitQuaternion::from_euler_angles(-1.9, 0.0, 0.0);
                let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(
                    rng.random_range(-1.0..1.0) * amplitude,
                    rng.random_range(-1.0..1.0) * amplitude,
                    rng.random_range(-1.0..1.0) * std::f64::consts::PI,
                ));
                let r = tilt * base;
                let t_ct = tip_c.coords - r * self.cube.tip;
                Isometry3::from_parts(Translation3::from(t_ct), r)
            }
            Motion::Scripted(poses) => poses.get(i % poses.len().max(1)).copied().unwrap_or_else(Isometry3::identity),
        }
    }

    /// A sequence replaying `recording` (tip poses in B) seen through the
    /// registration `t_c_b` (`T_C_B`): one frame per `1/fps` of the recording,
    /// `T_C_T = T_C_B · T_B_tip(t) · T_tip_T` with `T_tip_T` from the cube's tip offset.
    pub fn replay(rig: StereoRig, cube: CubeModel, render: RenderOptions, recording: &ProbeRecording, t_c_b: &Isometry3<f64>, seed: u64) -> Result<Self> {
        let poses = recording.cube_poses_c(t_c_b, &cube);
        let config = SequenceConfig { frames: poses.len(), fps: recording.fps, motion: Motion::Scripted(poses), cube_absent_every: None, seed };
        Self::new(rig, cube, render, config)
    }

    /// The cube model.
    pub fn cube(&self) -> &CubeModel {
        &self.cube
    }

    /// Renders frame `i`.
    pub fn frame(&mut self, i: usize) -> Result<SyntheticFrame> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.config.seed.wrapping_mul(31).wrapping_add(i as u64).wrapping_add(0xabcdef));
        let absent = self.config.cube_absent_every.is_some_and(|n| n > 0 && i % n == n - 1);
        let truth = (!absent).then(|| self.pose(i));
        let opts = self.renderer.options;
        let mut patches = Vec::new();
        // Background markers of other ids, 1.7–2.6 m away, roughly facing the camera.
        let cube_ids: Vec<i32> = self.cube.markers.iter().map(|m| m.id).collect();
        let n_ids = self.cube.dictionary.len();
        for _ in 0..opts.clutter_markers {
            let mut id = rng.random_range(0..n_ids);
            while cube_ids.contains(&id) {
                id = rng.random_range(0..n_ids);
            }
            let z = rng.random_range(1.7..2.6);
            let pos = Vector3::new(rng.random_range(-0.6..0.6) * z, rng.random_range(-0.45..0.45) * z, z);
            let rot = UnitQuaternion::from_euler_angles(
                std::f64::consts::PI + rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
                rng.random_range(-3.1..3.1),
            );
            let side = rng.random_range(0.04..0.12);
            let bits = self.renderer.marker_bits(id)?;
            patches.push(Patch {
                pose: Isometry3::from_parts(Translation3::from(pos), rot),
                half: Vector2::new(0.5 * side + 0.01, 0.5 * side + 0.01),
                texture: Texture::Marker { bits, cells: self.renderer.cells, side },
                one_sided: false,
                shaded: false,
            });
        }
        let mut occluders = Vec::new();
        if let Some(t_c_t) = truth {
            patches.extend(self.renderer.probe_patches(&self.cube, &t_c_t)?);
            if rng.random::<f64>() < opts.occlusion_probability {
                // A finger 0.1–0.2 m in front of the cube, crossing it.
                let c = t_c_t.translation.vector;
                let d = rng.random_range(0.1..0.2);
                let off = Vector3::new(rng.random_range(-0.03..0.03), rng.random_range(-0.03..0.03), 0.0);
                let pos = c * ((c.norm() - d) / c.norm()) + off;
                let rot = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, rng.random_range(0.0..std::f64::consts::PI));
                let finger = Patch {
                    pose: Isometry3::from_parts(Translation3::from(pos), rot),
                    half: Vector2::new(0.08, 0.009),
                    texture: Texture::Uniform(0.55),
                    one_sided: false,
                    shaded: false,
                };
                occluders.push(finger.clone());
                patches.push(finger);
            }
        }
        let scene = Scene {
            patches,
            gain: rng.random_range(opts.gain.0..opts.gain.1),
            gradient: rng.random_range(-0.3..0.3),
            light: Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..0.0), -1.0),
            blur_sigma: rng.random_range(opts.blur_sigma.0..opts.blur_sigma.1),
            seed: rng.random::<u64>(),
        };
        let [left, right] = self.renderer.render(&scene)?;
        let visible = match &truth {
            Some(t) => self.renderer.visibility(&self.cube, t, &occluders),
            None => self.cube.markers.iter().map(|m| (m.id, [false, false])).collect(),
        };
        Ok(SyntheticFrame { left, right, stamp: i as f64 / self.config.fps, truth, visible })
    }
}

/// A uniformly distributed random rotation (Shoemake).
pub fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let tau = std::f64::consts::TAU;
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// The marker's corners projected into a camera (for tests and overlays).
pub fn project_marker(rig: &StereoRig, side: Side, t_c_m: &Isometry3<f64>, side_m: f64) -> Option<[Point2<f64>; 4]> {
    let sq = local_square(side_m);
    let mut out = [Point2::origin(); 4];
    for (k, p) in sq.iter().enumerate() {
        out[k] = rig.project(side, &t_c_m.transform_point(p))?;
    }
    Some(out)
}

/// One recorded probe tip pose `T_B_tip` (tip frame: z along the probe, from the tip towards the cube).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedTipPose {
    /// Time (s) from the start of the recording.
    pub t: f64,
    /// Tip position in B (mm).
    pub position_mm: [f64; 3],
    /// Tip orientation in B, unit quaternion `[w, x, y, z]`.
    pub quaternion: [f64; 4],
}

impl RecordedTipPose {
    /// From `T_B_tip` (metres), rounded to 0.001 mm and 1e-7 for a compact file.
    pub fn from_isometry(t: f64, iso: &Isometry3<f64>) -> Self {
        let p = iso.translation.vector * 1e3;
        let q = iso.rotation.quaternion();
        let r = |v: f64, s: f64| (v * s).round() / s;
        Self {
            t: r(t, 1e9),
            position_mm: [r(p.x, 1e3), r(p.y, 1e3), r(p.z, 1e3)],
            quaternion: [r(q.w, 1e7), r(q.i, 1e7), r(q.j, 1e7), r(q.k, 1e7)],
        }
    }

    /// `T_B_tip` in metres (the quaternion re-normalised).
    pub fn isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.quaternion;
        let [px, py, pz] = self.position_mm;
        Isometry3::from_parts(
            Translation3::new(px * 1e-3, py * 1e-3, pz * 1e-3),
            UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z)),
        )
    }
}

/// A recorded probe motion in the robot base frame B (provider key `replay`):
/// JSON `{"fps": 30, "tip_poses_b": [{"t": s, "position_mm": [x, y, z], "quaternion": [w, x, y, z]}, …]}`,
/// times strictly increasing, quaternions of unit norm (±1e-3); an optional
/// `"description"` string says where the recording came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeRecording {
    /// Where the recording came from (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Frame rate (Hz) at which the recording is replayed.
    pub fps: f64,
    /// The tip poses `T_B_tip`, in time order.
    pub tip_poses_b: Vec<RecordedTipPose>,
}

/// Largest accepted deviation of a recorded quaternion's norm from 1.
pub const RECORDING_QUATERNION_TOLERANCE: f64 = 1e-3;

impl ProbeRecording {
    /// Reads and validates a recording; errors name the file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates recording JSON; `path` names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let rec: Self = serde_json::from_str(text).map_err(|e| MarkerCubeError::Json {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        rec.validate(path)?;
        Ok(rec)
    }

    /// Checks the frame rate, that there are poses, that times increase and
    /// every value is finite, and that quaternions have unit norm.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let bad = |reason: String| MarkerCubeError::Invalid { what: "probe recording", reason: format!("{}: {reason}", path.display()) };
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(bad(format!("fps must be in (0, 1000], got {}", self.fps)));
        }
        if self.tip_poses_b.is_empty() {
            return Err(bad("tip_poses_b is empty: a recording needs at least one pose".into()));
        }
        let mut last_t = f64::NEG_INFINITY;
        for (k, p) in self.tip_poses_b.iter().enumerate() {
            if !p.t.is_finite() || !(p.t > last_t) {
                return Err(bad(format!("tip_poses_b[{k}]: time {} s must be finite and later than the previous one ({last_t} s)", p.t)));
            }
            last_t = p.t;
            if p.position_mm.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("tip_poses_b[{k}]: position_mm {:?} is not finite", p.position_mm)));
            }
            let n = p.quaternion.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && (n - 1.0).abs() <= RECORDING_QUATERNION_TOLERANCE) {
                return Err(bad(format!(
                    "tip_poses_b[{k}]: quaternion {:?} has norm {n:.6}; expected a unit quaternion [w, x, y, z] (±{RECORDING_QUATERNION_TOLERANCE})",
                    p.quaternion
                )));
            }
        }
        Ok(())
    }

    /// Writes the recording as JSON, one pose per line.
    pub fn save(&self, path: &Path) -> Result<()> {
        let json = |v: &dyn erased::Json| v.to_json().map_err(|e| MarkerCubeError::Invalid { what: "probe recording", reason: e.to_string() });
        let mut text = String::from("{\n");
        if let Some(d) = &self.description {
            text += &format!("  \"description\": {},\n", json(d)?);
        }
        text += &format!("  \"fps\": {},\n  \"tip_poses_b\": [\n", json(&self.fps)?);
        for (k, p) in self.tip_poses_b.iter().enumerate() {
            let sep = if k + 1 < self.tip_poses_b.len() { "," } else { "" };
            text += &format!("    {}{sep}\n", json(p)?);
        }
        text += "  ]\n}\n";
        std::fs::write(path, text).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })
    }

    /// Time span (s) from the first to the last pose.
    pub fn duration(&self) -> f64 {
        match (self.tip_poses_b.first(), self.tip_poses_b.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        }
    }

    /// `T_B_tip` at time `t` (s, on the recording's clock), interpolated
    /// (linear position, slerp orientation) and clamped to the recorded span.
    pub fn sample(&self, t: f64) -> Isometry3<f64> {
        let poses = &self.tip_poses_b;
        let Some(first) = poses.first() else { return Isometry3::identity() };
        let k = poses.partition_point(|p| p.t <= t);
        if k == 0 {
            return first.isometry();
        }
        if k >= poses.len() {
            return poses[poses.len() - 1].isometry();
        }
        let (a, b) = (&poses[k - 1], &poses[k]);
        let s = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let (ia, ib) = (a.isometry(), b.isometry());
        let p = ia.translation.vector.lerp(&ib.translation.vector, s);
        let r = ia.rotation.try_slerp(&ib.rotation, s, 1e-12).unwrap_or(ia.rotation);
        Isometry3::from_parts(Translation3::from(p), r)
    }

    /// Number of frames replayed at `fps` over the recorded span.
    pub fn frames(&self) -> usize {
        (self.duration() * self.fps + 1e-6).floor() as usize + 1
    }

    /// `T_B_tip` of replayed frame `i` (time `t₀ + i/fps`).
    pub fn frame_tip_pose_b(&self, i: usize) -> Isometry3<f64> {
        let t0 = self.tip_poses_b.first().map_or(0.0, |p| p.t);
        self.sample(t0 + i as f64 / self.fps)
    }

    /// The cube poses `T_C_T = T_C_B · T_B_tip · T_tip_T` of every replayed frame.
    pub fn cube_poses_c(&self, t_c_b: &Isometry3<f64>, cube: &CubeModel) -> Vec<Isometry3<f64>> {
        let t_tip_t = Isometry3::from_parts(Translation3::from(-cube.tip), UnitQuaternion::identity());
        (0..self.frames()).map(|i| t_c_b * self.frame_tip_pose_b(i) * t_tip_t).collect()
    }
}

mod erased {
    /// Compact JSON of a serialisable value (object-safe, for [`super::ProbeRecording::save`]).
    pub trait Json {
        fn to_json(&self) -> serde_json::Result<String>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> serde_json::Result<String> {
            serde_json::to_string(self)
        }
    }
}
