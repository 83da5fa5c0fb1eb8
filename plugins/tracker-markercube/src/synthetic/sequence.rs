//! Sequences of rendered frames: random, swept or replayed probe motion.


use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cube::{CubeModel, local_square};
use crate::error::Result;
use crate::stereo_rig::{Side, StereoRig};

use super::*;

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
    /// A printed marker lying in the scene in every frame: (id, side m, `T_C_M`).
    fiducial: Option<(i32, f64, Isometry3<f64>)>,
}

impl SyntheticSequence {
    /// A sequence of `cube` on `rig`.
    pub fn new(rig: StereoRig, cube: CubeModel, render: RenderOptions, config: SequenceConfig) -> Result<Self> {
        let renderer = SyntheticRenderer::new(rig, &cube, render)?;
        Ok(Self { renderer, cube, config, fiducial: None })
    }

    /// Also shows a printed marker `id` of side `side_m` lying at `T_C_M` in
    /// every frame (a registration fiducial on the table).
    pub fn with_fiducial(mut self, id: i32, side_m: f64, t_c_m: Isometry3<f64>) -> Self {
        self.fiducial = Some((id, side_m, t_c_m));
        self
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
        if let Some((id, side, t_c_m)) = self.fiducial {
            patches.push(self.renderer.marker_patch(id, side, &t_c_m)?);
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
        let streak_px = self.streak(i, &mut rng);
        let scene = Scene {
            patches,
            gain: rng.random_range(opts.gain.0..opts.gain.1),
            gradient: rng.random_range(-0.3..0.3),
            light: Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..0.0), -1.0),
            blur_sigma: rng.random_range(opts.blur_sigma.0..opts.blur_sigma.1),
            streak_px,
            seed: rng.random::<u64>(),
        };
        let [left, right] = self.renderer.render(&scene)?;
        let visible = match &truth {
            Some(t) => self.renderer.visibility(&self.cube, t, &occluders),
            None => self.cube.markers.iter().map(|m| (m.id, [false, false])).collect(),
        };
        Ok(SyntheticFrame { left, right, stamp: i as f64 / self.config.fps, truth, visible })
    }

    /// The motion-blur streak of frame `i` (px): a length drawn from
    /// [`RenderOptions::motion_blur_px`] along the cube centre's image motion
    /// between the neighbouring frames (a random direction when it does not move).
    fn streak(&self, i: usize, rng: &mut ChaCha8Rng) -> Vector2<f64> {
        let (lo, hi) = self.renderer.options.motion_blur_px;
        if !(hi > 0.0) {
            return Vector2::zeros();
        }
        let len = if hi > lo { rng.random_range(lo..hi) } else { hi };
        let centre = |k: usize| self.renderer.rig().project(Side::Left, &Point3::from(self.pose(k).translation.vector));
        let motion = match (centre(i.saturating_sub(1)), centre(i + 1)) {
            (Some(a), Some(b)) => (b - a).try_normalize(1e-6),
            _ => None,
        };
        let dir = motion.unwrap_or_else(|| {
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            Vector2::new(a.cos(), a.sin())
        });
        dir * len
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

/// One stereo pair of a printed marker lying at `T_C_M` on a grey table
/// (a registration fiducial), lit and blurred as a frame of a sequence drawn
/// from `seed`.
pub fn fiducial_pair(renderer: &mut SyntheticRenderer, id: i32, side_m: f64, t_c_m: &Isometry3<f64>, seed: u64) -> Result<[opencv::core::Mat; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(7));
    let opts = renderer.options;
    let table = Patch { pose: *t_c_m * Translation3::new(0.0, 0.0, -0.0005), half: Vector2::new(0.4, 0.3), texture: Texture::Uniform(0.5), one_sided: false, shaded: true };
    let marker = renderer.marker_patch(id, side_m, t_c_m)?;
    let scene = Scene {
        patches: vec![table, marker],
        gain: rng.random_range(opts.gain.0..opts.gain.1),
        gradient: rng.random_range(-0.3..0.3),
        light: Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..0.0), -1.0),
        blur_sigma: rng.random_range(opts.blur_sigma.0..opts.blur_sigma.1),
        streak_px: Vector2::zeros(),
        seed: rng.random::<u64>(),
    };
    renderer.render(&scene)
}
