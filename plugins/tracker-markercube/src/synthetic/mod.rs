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

mod recording;
mod render;
mod sequence;

pub use recording::*;
pub use render::*;
pub use sequence::*;
