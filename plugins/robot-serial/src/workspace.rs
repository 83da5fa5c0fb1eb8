//! The 2-D workspace fan of §3.3.5 (Fig. 3.6–3.7): for a height z in B, the
//! radius range the TCP can reach (in at least one orientation) and the
//! angular range swept by the base joint.
//!
//! The thesis reads the radius off joint 2 (region I, θ₃ = 0) or joint 3
//! (region II, θ₂ at its bound). Here the same boundary is found for any
//! joint ranges: the (θ₂, θ₃) box is sampled on a grid and, for each sample,
//! the wrist-pitch arc of the TCP (centre o₄, radius = TCP lever, pitch within
//! the joint-4 range) is intersected with the plane z = const in closed form.
//! The radii are therefore exact up to the grid step in θ₂, θ₃
//! (`samples` per joint; 361 ≈ 0.5° gives sub-millimetre radii for the Scorbot).

use nalgebra::Vector3;

use crate::chain::Chain;
use crate::kinematics::motion_tf;
use crate::tf::Tf;

/// The fan-shaped region reachable at one height (the SDK's type; the
/// angular range is the base joint's — the TCP azimuth adds
/// `atan2(kδ, r)` for the lateral offset δ).
pub use rpar_sdk::robot::WorkspaceFan;

/// Computes the fan at height `z` for a [`crate::ik::FiveDofArm`] chain with
/// the base frame upright (`T_B_0` a pure z translation/rotation). `None` if
/// nothing is reachable at that height.
pub fn workspace_fan(chain: &Chain, z: f64, samples: usize) -> Option<WorkspaceFan> {
    let lim = chain.limits.joints();
    if lim.len() != 5 || samples < 2 {
        return None;
    }
    let lerp = |j: usize, k: usize| lim[j].position_min + (lim[j].position_max - lim[j].position_min) * k as f64 / (samples - 1) as f64;
    // The TCP offset from the frame-4 origin along the roll axis (axial tool).
    let mut frames = [Tf::IDENTITY; 6];
    let tfs: Vec<Tf> = std::iter::once(chain.base)
        .chain(chain.elements.iter().map(|e| e.origin))
        .chain(std::iter::once(chain.flange * chain.tool))
        .map(|i| Tf::from_iso(&i))
        .collect();
    let mut q = [0.0, 0.0, 0.0, 0.0, 0.0];
    let q4_mid = 0.5 * (lim[3].position_min + lim[3].position_max);
    let (mut r_min, mut r_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for i2 in 0..samples {
        q[1] = lerp(1, i2);
        for i3 in 0..samples {
            q[2] = lerp(2, i3);
            // Pitch arc: TCP(q4) = o4 + L·(cos ψ, sin ψ) in the (x, z) arm plane at q1 = 0.
            q[3] = q4_mid;
            tf_frames(&tfs, chain, &q, &mut frames);
            let o4 = Vector3::from(frames[3].p);
            let tcp_mid = Vector3::from(frames[5].p);
            q[3] = q4_mid + 0.5;
            tf_frames(&tfs, chain, &q, &mut frames);
            let tcp_b = Vector3::from(frames[5].p);
            let v_mid = tcp_mid - o4;
            let lever = Vector3::new(v_mid.x, 0.0, v_mid.z).norm();
            let y_off = tcp_mid.y;
            if lever < 1e-12 {
                consider(o4.x, y_off, o4.z, z, &mut r_min, &mut r_max);
                continue;
            }
            let psi_mid = v_mid.z.atan2(v_mid.x);
            let v_b = tcp_b - o4;
            let dpsi = wrap(v_b.z.atan2(v_b.x) - psi_mid);
            let sigma = if dpsi >= 0.0 { 1.0 } else { -1.0 };
            let half = 0.5 * (lim[3].position_max - lim[3].position_min);
            let s = (z - o4.z) / lever;
            if s.abs() > 1.0 {
                continue;
            }
            let base = s.asin();
            for psi in [base, std::f64::consts::PI - base] {
                // Is ψ within ψ_mid ± half (σ only flips the direction)?
                let rel = wrap(psi - psi_mid) * sigma;
                if rel.abs() <= half + 1e-12 || half >= std::f64::consts::PI {
                    let x = o4.x + lever * psi.cos();
                    consider(x, y_off, z, z, &mut r_min, &mut r_max);
                }
            }
        }
    }
    if !r_max.is_finite() {
        return None;
    }
    Some(WorkspaceFan {
        z,
        r_min,
        r_max,
        angle_min: lim[0].position_min,
        angle_max: lim[0].position_max,
    })
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI
}

fn consider(x: f64, y: f64, zp: f64, z: f64, r_min: &mut f64, r_max: &mut f64) {
    if (zp - z).abs() > 1e-9 {
        return;
    }
    let r = x.hypot(y);
    *r_min = r_min.min(r);
    *r_max = r_max.max(r);
}

/// Body frames 1..=5 and the TCP (index 5) on plain arrays.
fn tf_frames(tfs: &[Tf], chain: &Chain, q: &[f64; 5], out: &mut [Tf; 6]) {
    let mut t = tfs[0];
    for (i, e) in chain.elements.iter().enumerate().take(5) {
        t = t.mul(&tfs[i + 1]).mul(&motion_tf(e, q[i]));
        out[i] = t;
    }
    out[5] = t.mul(&tfs[6]);
}

/// The workspace cue of any chain, sampled: TCP positions of `SAMPLES`
/// configurations spread over the joint ranges (deterministic), computed
/// once per robot; [`SampledWorkspace::fan`] reads a fan off the samples in
/// a height band. Radii are inner bounds of the true region (r_max a few
/// centimetres short, r_min a few long, for a 6-axis arm); the base-angle
/// range is the first joint's when it turns about the vertical through the
/// base, else the sampled azimuths'.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledWorkspace {
    points: Vec<[f64; 3]>,
    /// The vertical axis the radii are measured from (x, y in B).
    axis: [f64; 2],
    /// Half-height of the band a fan collects samples from (m).
    band: f64,
    /// The first joint's range when it is a vertical revolute axis.
    yaw_range: Option<(f64, f64)>,
}

/// Configurations sampled by [`SampledWorkspace::new`].
pub const SAMPLES: usize = 20_000;

impl SampledWorkspace {
    /// Samples `chain` (`SAMPLES` configurations, a low-discrepancy sequence).
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        let lim = chain.limits.joints();
        let mut points = Vec::with_capacity(SAMPLES);
        let mut q = vec![0.0; n];
        // Additive recurrence with the generalised golden ratio (Roberts' R_n sequence).
        let phi = (0..30).fold(2.0f64, |x, _| (1.0 + x).powf(1.0 / (n as f64 + 1.0)));
        let alpha: Vec<f64> = (0..n).map(|j| (1.0 / phi).powi(j as i32 + 1)).collect();
        for k in 0..SAMPLES {
            for j in 0..n {
                let u = (0.5 + alpha[j] * k as f64).fract();
                q[j] = lim[j].position_min + u * (lim[j].position_max - lim[j].position_min);
            }
            points.push(crate::kinematics::end_effector_tf(chain, &q).p);
        }
        let first = chain.base * chain.elements[0].origin;
        let axis_b = first.rotation * chain.elements[0].axis.into_inner();
        let vertical = axis_b.z.abs() > 1.0 - 1e-9 && chain.elements[0].kind == crate::chain::JointKind::Revolute;
        let (zmin, zmax) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[2]), b.max(p[2])));
        Self {
            axis: [first.translation.vector.x, first.translation.vector.y],
            band: ((zmax - zmin) / 40.0).max(0.01),
            yaw_range: vertical.then(|| (lim[0].position_min, lim[0].position_max)),
            points,
        }
    }

    /// The fan at height `z` (m, in B); `None` when no sample lies near it.
    pub fn fan(&self, z: f64) -> Option<WorkspaceFan> {
        if !z.is_finite() {
            return None;
        }
        let (mut r_min, mut r_max) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut a_min, mut a_max) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut count = 0;
        for p in self.points.iter().filter(|p| (p[2] - z).abs() <= self.band) {
            let (dx, dy) = (p[0] - self.axis[0], p[1] - self.axis[1]);
            let r = dx.hypot(dy);
            r_min = r_min.min(r);
            r_max = r_max.max(r);
            let a = dy.atan2(dx);
            a_min = a_min.min(a);
            a_max = a_max.max(a);
            count += 1;
        }
        if count < 3 {
            return None;
        }
        let (angle_min, angle_max) = self.yaw_range.unwrap_or((a_min, a_max));
        Some(WorkspaceFan { z, r_min, r_max, angle_min, angle_max })
    }
}
