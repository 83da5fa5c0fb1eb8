//! Rigid fitting of the cube pose: Kabsch/Umeyama on triangulated corners
//! with outlier rejection, per-camera planar PnP (IPPE) for markers seen by
//! one camera only, and a joint Levenberg–Marquardt refinement of `T_C_T` on
//! SE(3) over the reprojection error of every corner in both views.

use nalgebra::{Isometry3, Matrix3, Matrix6, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3, Vector6};
use opencv::calib3d;
use opencv::core::{Mat, Point2d, Point3d, Vector};

use crate::error::{MarkerCubeError, Result};
use crate::stereo_rig::{Side, StereoRig};

/// One observed corner: a model point (in the object frame) seen in one camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Which camera saw it.
    pub side: Side,
    /// Marker id (for per-marker bookkeeping).
    pub marker: i32,
    /// The model point in the object frame (T for the cube).
    pub model: Point3<f64>,
    /// The undistorted normalised image point.
    pub normalized: Vector2<f64>,
}

/// Weighted rigid fit `measured ≈ T · model` (Kabsch; no scale).
pub fn kabsch(model: &[Point3<f64>], measured: &[Point3<f64>], weights: &[f64]) -> Option<Isometry3<f64>> {
    if model.len() < 3 || model.len() != measured.len() || weights.len() != model.len() {
        return None;
    }
    let wsum: f64 = weights.iter().sum();
    if !(wsum > 0.0) {
        return None;
    }
    let cm = model.iter().zip(weights).fold(Vector3::zeros(), |a, (p, w)| a + p.coords * *w) / wsum;
    let cs = measured.iter().zip(weights).fold(Vector3::zeros(), |a, (p, w)| a + p.coords * *w) / wsum;
    let mut h = Matrix3::zeros();
    for ((m, s), w) in model.iter().zip(measured).zip(weights) {
        h += (m.coords - cm) * (s.coords - cs).transpose() * *w;
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let rot = UnitQuaternion::from_matrix(&r);
    let t = cs - rot * cm;
    let iso = Isometry3::from_parts(Translation3::from(t), rot);
    iso.translation.vector.iter().all(|v| v.is_finite()).then_some(iso)
}

/// Kabsch with iterative outlier rejection: points farther than
/// `max(3·median, min_m)` from the fit are dropped and the fit repeated.
/// Returns the pose and the inlier mask.
pub fn robust_kabsch(model: &[Point3<f64>], measured: &[Point3<f64>], min_m: f64) -> Option<(Isometry3<f64>, Vec<bool>)> {
    let mut inl = vec![true; model.len()];
    let mut pose = None;
    for _ in 0..4 {
        let (m, s): (Vec<_>, Vec<_>) = model.iter().zip(measured).zip(&inl).filter(|(_, k)| **k).map(|(p, _)| (*p.0, *p.1)).unzip();
        let w = vec![1.0; m.len()];
        let p = kabsch(&m, &s, &w)?;
        let res: Vec<f64> = model.iter().zip(measured).map(|(a, b)| (p.transform_point(a) - b).norm()).collect();
        let mut sorted: Vec<f64> = res.iter().zip(&inl).filter(|(_, k)| **k).map(|(r, _)| *r).collect();
        sorted.sort_by(f64::total_cmp);
        let med = sorted[sorted.len() / 2];
        let thr = (3.0 * med).max(min_m);
        let next: Vec<bool> = res.iter().map(|r| *r <= thr).collect();
        pose = Some(p);
        if next == inl || next.iter().filter(|k| **k).count() < 3 {
            break;
        }
        inl = next;
    }
    pose.map(|p| (p, inl))
}

/// The two IPPE solutions `T_cam_obj` of a planar point set (object z = 0)
/// seen in one camera, best first, with their RMS errors (normalised units).
pub fn ippe(object: &[Point3<f64>], normalized: &[Vector2<f64>]) -> Result<Vec<(Isometry3<f64>, f64)>> {
    if object.len() < 4 || object.len() != normalized.len() {
        return Err(MarkerCubeError::Invalid { what: "ippe", reason: format!("needs ≥ 4 planar points, got {}", object.len()) });
    }
    let obj: Vector<Point3d> = object.iter().map(|p| Point3d::new(p.x, p.y, p.z)).collect();
    let img: Vector<Point2d> = normalized.iter().map(|p| Point2d::new(p.x, p.y)).collect();
    let k = Mat::from_slice_2d(&[[1.0f64, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).map_err(MarkerCubeError::cv("Mat::from_slice_2d"))?;
    let dist = Mat::default();
    let mut rvecs: Vector<Mat> = Vector::new();
    let mut tvecs: Vector<Mat> = Vector::new();
    let mut errs = Mat::default();
    calib3d::solve_pnp_generic(
        &obj,
        &img,
        &k,
        &dist,
        &mut rvecs,
        &mut tvecs,
        false,
        calib3d::SolvePnPMethod::SOLVEPNP_IPPE,
        &Mat::default(),
        &Mat::default(),
        &mut errs,
    )
    .map_err(MarkerCubeError::cv("calib3d::solvePnPGeneric"))?;
    let mut out = Vec::new();
    for (rv, tv) in rvecs.iter().zip(tvecs.iter()) {
        let (_, _, r) = crate::stereo_rig::mat_values(&rv)?;
        let (_, _, t) = crate::stereo_rig::mat_values(&tv)?;
        if r.len() != 3 || t.len() != 3 {
            continue;
        }
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(r[0], r[1], r[2]));
        let iso = Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rot);
        let mut sq = 0.0;
        for (o, n) in object.iter().zip(normalized) {
            let x = iso.transform_point(o);
            sq += (Vector2::new(x.x / x.z, x.y / x.z) - n).norm_squared();
        }
        out.push((iso, (sq / object.len() as f64).sqrt()));
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok(out)
}

/// Result of [`refine_pose`].
#[derive(Clone, Debug, PartialEq)]
pub struct Refined {
    /// `T_C_obj` after refinement.
    pub pose: Isometry3<f64>,
    /// RMS reprojection error (px, normalised error × focal length).
    pub rms_px: f64,
    /// Per-observation reprojection error (px).
    pub residuals_px: Vec<f64>,
    /// Gauss–Newton normal matrix at the solution (in px² units), for confidence.
    pub information: Matrix6<f64>,
}

/// Projection of `x_c` into camera `side` (normalised) and its Jacobian with
/// respect to a left perturbation `δ = (ω, v)` of `T_C_obj`.
fn project_with_jacobian(rig: &StereoRig, side: Side, x_c: &Vector3<f64>) -> Option<(Vector2<f64>, nalgebra::Matrix2x6<f64>)> {
    let (x, rot) = match side {
        Side::Left => (*x_c, Matrix3::identity()),
        Side::Right => (rig.r * x_c + rig.t, rig.r),
    };
    if !(x.z > 1e-6) {
        return None;
    }
    let iz = 1.0 / x.z;
    let jp = nalgebra::Matrix2x3::new(iz, 0.0, -x.x * iz * iz, 0.0, iz, -x.y * iz * iz);
    // d x_c / d δ = [ -[x_c]×  I ]
    let mut dx = nalgebra::Matrix3x6::zeros();
    dx.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-x_c.cross_matrix()));
    dx.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
    Some((Vector2::new(x.x * iz, x.y * iz), jp * rot * dx))
}

/// The left-perturbation exponential `exp(δ)` (rotation vector ω, translation v).
pub fn se3_exp_left(delta: &Vector6<f64>) -> Isometry3<f64> {
    let w = Vector3::new(delta[0], delta[1], delta[2]);
    let v = Vector3::new(delta[3], delta[4], delta[5]);
    Isometry3::from_parts(Translation3::from(v), UnitQuaternion::from_scaled_axis(w))
}

/// Reprojection errors (px) of `obs` under `T_C_obj = pose`; `None` for a point behind a camera.
pub fn residuals_px(rig: &StereoRig, obs: &[Observation], pose: &Isometry3<f64>) -> Vec<f64> {
    obs.iter()
        .map(|o| {
            let x = pose.transform_point(&o.model).coords;
            match project_with_jacobian(rig, o.side, &x) {
                Some((p, _)) => (p - o.normalized).norm() * rig.camera(o.side).focal(),
                None => f64::INFINITY,
            }
        })
        .collect()
}

/// Levenberg–Marquardt on SE(3) minimising the Huber-weighted reprojection
/// error of all observations in both views, starting at `init` (`T_C_obj`).
pub fn refine_pose(rig: &StereoRig, obs: &[Observation], init: &Isometry3<f64>, iterations: usize, huber_px: f64) -> Option<Refined> {
    if obs.len() < 3 {
        return None;
    }
    let mut pose = *init;
    let cost = |pose: &Isometry3<f64>| -> f64 {
        residuals_px(rig, obs, pose)
            .iter()
            .map(|r| if *r <= huber_px { 0.5 * r * r } else { huber_px * (r - 0.5 * huber_px) })
            .sum()
    };
    let mut current = cost(&pose);
    if !current.is_finite() {
        return None;
    }
    let mut lambda = 1e-3;
    let mut info = Matrix6::zeros();
    for _ in 0..iterations {
        let mut h = Matrix6::zeros();
        let mut g = Vector6::zeros();
        for o in obs {
            let f = rig.camera(o.side).focal();
            let x = pose.transform_point(&o.model).coords;
            let (p, j) = project_with_jacobian(rig, o.side, &x)?;
            let e = (p - o.normalized) * f;
            let j = j * f;
            let n = e.norm();
            let w = if n <= huber_px { 1.0 } else { huber_px / n };
            h += j.transpose() * j * w;
            g += j.transpose() * e * w;
        }
        info = h;
        let mut improved = false;
        for _ in 0..8 {
            let mut damped = h;
            for i in 0..6 {
                damped[(i, i)] *= 1.0 + lambda;
                damped[(i, i)] += 1e-12;
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-g))) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = se3_exp_left(&step) * pose;
            let c = cost(&candidate);
            if c.is_finite() && c <= current {
                let small = step.norm() < 1e-10;
                pose = candidate;
                current = c;
                lambda = (lambda * 0.3).max(1e-9);
                improved = !small;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let residuals = residuals_px(rig, obs, &pose);
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
    Some(Refined { pose, rms_px: rms, residuals_px: residuals, information: info })
}

/// The Gauss–Newton information matrix of `obs` at `pose` with each
/// observation weighted by its own corner noise, `H = Σ Jᵢᵀ Jᵢ / σᵢ²`
/// (`sigmas_px[i]` px for observation `i`, J in px per unit perturbation).
pub fn information(rig: &StereoRig, obs: &[Observation], pose: &Isometry3<f64>, sigmas_px: &[f64]) -> Matrix6<f64> {
    let mut h = Matrix6::zeros();
    for (o, s) in obs.iter().zip(sigmas_px) {
        let x = pose.transform_point(&o.model).coords;
        if let Some((_, j)) = project_with_jacobian(rig, o.side, &x) {
            let j = j * (rig.camera(o.side).focal() / s);
            h += j.transpose() * j;
        }
    }
    h
}

/// Standard deviation (m, root of the covariance's trace) of the object
/// point `x_obj` in C under `pose` with information matrix `h`
/// ([`information`]): first-order propagation of `Σ_δ = H⁻¹` through
/// `∂x_c/∂δ = [−[x_c]× I]`. Infinite when the pose is not determined.
pub fn point_sigma(h: &Matrix6<f64>, pose: &Isometry3<f64>, x_obj: &Point3<f64>) -> f64 {
    let Some(cov) = h.cholesky().map(|c| c.inverse()) else {
        return f64::INFINITY;
    };
    let x_c = pose.transform_point(x_obj).coords;
    let mut j = nalgebra::Matrix3x6::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-x_c.cross_matrix()));
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
    let var = (j * cov * j.transpose()).trace();
    if var.is_finite() && var >= 0.0 { var.sqrt() } else { f64::INFINITY }
}

/// Angle (rad) between two rotations.
pub fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}

/// A rotation from a 3×3 matrix that may be slightly off orthonormal.
pub fn nearest_rotation(m: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(m))
}
