//! Deterministic synthetic demonstrations for the case studies: ground-truth
//! curves on surfaces, noisy traces, CFV sweeps and probe orientations.
//! Used by the task generator (`examples/generate_tasks.rs`) and the tests.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use rpar_sdk::ArmPlane;

/// A ground-truth curve `u ∈ [0, 1]` with the normal of its surface (mm, deg at the file edge).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum GroundTruth {
    /// Case II: `x = x0 + L u`, `y = A sin(2πu)` on the cylinder
    /// `y² + (z − z_axis)² = R²` whose axis is parallel to the base x-axis.
    SCurveOnCylinder {
        /// x at u = 0 (mm).
        x0_mm: f64,
        /// Extent along x (mm).
        length_mm: f64,
        /// S amplitude in y (mm).
        amplitude_mm: f64,
        /// Cylinder radius (mm).
        cylinder_radius_mm: f64,
        /// Height of the cylinder axis (mm).
        axis_height_mm: f64,
    },
    /// Case III: a circle on a horizontal plane, from `start_deg` once around.
    Circle {
        /// Centre (mm).
        centre_mm: [f64; 3],
        /// Radius (mm).
        radius_mm: f64,
        /// Polar angle of the start point (deg, about +z from +x).
        start_deg: f64,
    },
}

impl GroundTruth {
    /// Point at u (m).
    pub fn point(&self, u: f64) -> Point3<f64> {
        match self {
            GroundTruth::SCurveOnCylinder { x0_mm, length_mm, amplitude_mm, cylinder_radius_mm, axis_height_mm } => {
                let y = amplitude_mm * (std::f64::consts::TAU * u).sin();
                let z = axis_height_mm + (cylinder_radius_mm.powi(2) - y * y).max(0.0).sqrt();
                Point3::new(x0_mm + length_mm * u, y, z) * 1e-3
            }
            GroundTruth::Circle { centre_mm, radius_mm, start_deg } => {
                let t = start_deg.to_radians() + std::f64::consts::TAU * u;
                Point3::new(centre_mm[0] + radius_mm * t.cos(), centre_mm[1] + radius_mm * t.sin(), centre_mm[2]) * 1e-3
            }
        }
    }

    /// Unit surface normal at u.
    pub fn normal(&self, u: f64) -> Vector3<f64> {
        match self {
            GroundTruth::SCurveOnCylinder { axis_height_mm, .. } => {
                let p = self.point(u);
                Vector3::new(0.0, p.y, p.z - axis_height_mm * 1e-3).normalize()
            }
            GroundTruth::Circle { .. } => Vector3::z(),
        }
    }

    /// Distance (m) from `x` to the curve: dense search then golden-section refinement.
    pub fn distance(&self, x: &Point3<f64>) -> f64 {
        let n = 2000;
        let d = |u: f64| (self.point(u) - x).norm();
        let (mut best, mut bu) = (f64::INFINITY, 0.0);
        for i in 0..=n {
            let u = i as f64 / n as f64;
            let v = d(u);
            if v < best {
                best = v;
                bu = u;
            }
        }
        let (mut lo, mut hi) = ((bu - 1.0 / n as f64).max(0.0), (bu + 1.0 / n as f64).min(1.0));
        let g = 0.618_033_988_749_895;
        for _ in 0..60 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if d(m1) < d(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        d(0.5 * (lo + hi)).min(best)
    }
}

/// A standard normal sample (Box–Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A traced demonstration: `n + 1` samples with the hand accelerating and
/// decelerating (`u = (1 − cos πi/n)/2`), isotropic Gaussian noise of
/// `sigma` (m) per coordinate, seeded.
pub fn trace(gt: &GroundTruth, n: usize, sigma: f64, seed: u64) -> Vec<Point3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..=n)
        .map(|i| {
            let u = 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / n as f64).cos());
            let e = Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)) * sigma;
            gt.point(u) + e
        })
        .collect()
}

/// A CFV sweep above the curve: at `stations` points along it, probe
/// positions at heights `0, dh, …` up to `height` along the surface normal,
/// spread sideways by `±spread · h` in the two horizontal base directions.
pub fn cfv_sweep(gt: &GroundTruth, stations: usize, height: f64, dh: f64, spread: f64) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    let levels = (height / dh).round() as usize;
    for i in 0..=stations {
        let u = i as f64 / stations as f64;
        let (p, n) = (gt.point(u), gt.normal(u));
        for l in 0..=levels {
            let h = l as f64 * dh;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    if l == 0 && (dx != 0 || dy != 0) {
                        continue;
                    }
                    let off = Vector3::new(f64::from(dx), f64::from(dy), 0.0) * (spread * h);
                    out.push(p + n * h + off);
                }
            }
        }
    }
    out
}

/// The probe rotation whose tool axis (z, pointing to the tip) is `−o`, with
/// `o = cos γ N + sin γ r̂⊥`: the surface normal N tilted by γ (rad) towards
/// the arm plane's outward direction r̂ (negative γ: towards the base axis).
pub fn probe_rotation(plane: &ArmPlane, p: &Point3<f64>, normal: &Vector3<f64>, gamma: f64) -> Option<UnitQuaternion<f64>> {
    let (r, _) = plane.axes(p)?;
    let rp = (r - normal * r.dot(normal)).try_normalize(1e-9)?;
    let o = normal * gamma.cos() + rp * gamma.sin();
    UnitQuaternion::rotation_between(&Vector3::z(), &(-o)).or_else(|| Some(UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)))
}
