//! Calibrations: of the cube itself (§3.2.1: a dominant marker defines T, the
//! transforms of the others are estimated from frames showing two or more
//! markers and refined jointly with the frame poses over the reprojection
//! error in both views) and pivot calibration of the probe tip. The ChArUco
//! stereo calibration of the rig lives in [`crate::charuco`] (re-exported here).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, UnitQuaternion, Vector2, Vector3, Vector6};

pub use crate::charuco::{CharucoBoardSpec, StereoCalibration, calibrate_stereo_charuco};
use crate::cube::{CubeModel, MarkerModel, local_square};
use crate::detect::Detection;
use crate::error::{MarkerCubeError, Result};
use crate::fit::{Observation, ippe, refine_pose, robust_kabsch, se3_exp_left};
use crate::stereo_rig::{Side, StereoRig};
use crate::triangulate::triangulate;

/// One corner seen in a frame: (frame, marker index, camera, corner in the
/// marker frame, undistorted normalised image point).
type CornerObs = (usize, usize, Side, Point3<f64>, Vector2<f64>);

/// Result of [`calibrate_cube`].
#[derive(Clone, Debug)]
pub struct CubeCalibration {
    /// The calibrated model (sides and tip kept from the initial model).
    pub model: CubeModel,
    /// Final RMS reprojection error (px) over all corners of all used frames.
    pub rms_px: f64,
    /// Frames that showed two or more markers and were used.
    pub frames_used: usize,
    /// Per marker id: in how many used frames it was seen.
    pub observations: BTreeMap<i32, usize>,
    /// Per marker id: RMS reprojection error (px) of its corners in the
    /// views kept by the outlier rejection.
    pub marker_rms_px: BTreeMap<i32, f64>,
}

/// `T_C_M` of a single marker from its detections (stereo when both views saw it).
pub fn marker_pose(rig: &StereoRig, side_m: f64, left: Option<&Detection>, right: Option<&Detection>) -> Option<Isometry3<f64>> {
    let local = local_square(side_m);
    let mut obs = Vec::new();
    for (side, d) in [(Side::Left, left), (Side::Right, right)] {
        if let Some(d) = d {
            for (model, normalized) in local.iter().zip(&d.normalized) {
                obs.push(Observation { side, marker: d.id, model: *model, normalized: *normalized });
            }
        }
    }
    let init = match (left, right) {
        (Some(l), Some(r)) => {
            let pts: Vec<Point3<f64>> = (0..4).filter_map(|k| triangulate(rig, l.normalized[k], r.normalized[k]).map(|t| t.point)).collect();
            if pts.len() == 4 { robust_kabsch(&local, &pts, 0.003).map(|p| p.0) } else { None }
        }
        _ => None,
    };
    let init = match init {
        Some(p) => p,
        None => {
            let (side, d) = match (left, right) {
                (Some(l), _) => (Side::Left, l),
                (None, Some(r)) => (Side::Right, r),
                (None, None) => return None,
            };
            let (best, _) = *ippe(&local, &d.normalized).ok()?.first()?;
            match side {
                Side::Left => best,
                Side::Right => rig.right_from_left().inverse() * best,
            }
        }
    };
    refine_pose(rig, &obs, &init, 20, 1.0).map(|r| r.pose)
}

/// Averages rigid transforms (chordal mean of the rotations, mean translation).
pub(crate) fn mean_pose(poses: &[Isometry3<f64>]) -> Option<Isometry3<f64>> {
    let first = poses.first()?;
    let mut q = nalgebra::Vector4::zeros();
    let mut t = Vector3::zeros();
    for p in poses {
        let mut c = p.rotation.coords;
        if c.dot(&first.rotation.coords) < 0.0 {
            c = -c;
        }
        q += c;
        t += p.translation.vector;
    }
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(q));
    Some(Isometry3::from_parts((t / poses.len() as f64).into(), rot))
}

/// Calibrates the marker transforms of `initial` from stereo detections of
/// many frames. The marker `dominant` keeps its pose and defines T; every
/// other marker must be linked to it through frames showing several markers.
pub fn calibrate_cube(rig: &StereoRig, initial: &CubeModel, frames: &[[Vec<Detection>; 2]], dominant: i32) -> Result<CubeCalibration> {
    let invalid = |reason: String| MarkerCubeError::Invalid { what: "cube calibration", reason };
    let dom = initial.index_of(dominant).ok_or_else(|| invalid(format!("dominant marker {dominant} is not in the model")))?;
    let nm = initial.markers.len();
    // Per frame: the markers seen, with their single-marker poses.
    struct FrameData {
        dets: [Vec<Detection>; 2],
        poses: BTreeMap<usize, Isometry3<f64>>,
    }
    let mut data = Vec::new();
    for f in frames {
        let mut poses = BTreeMap::new();
        for (i, m) in initial.markers.iter().enumerate() {
            let l = f[0].iter().find(|d| d.id == m.id);
            let r = f[1].iter().find(|d| d.id == m.id);
            if l.is_none() && r.is_none() {
                continue;
            }
            if let Some(p) = marker_pose(rig, m.side, l, r) {
                poses.insert(i, p);
            }
        }
        if poses.len() >= 2 {
            data.push(FrameData { dets: f.clone(), poses });
        }
    }
    if data.is_empty() {
        return Err(MarkerCubeError::TooFewViews {
            step: "cube calibration",
            needed: 1,
            got: 0,
            hint: "no frame shows two or more of the cube's markers; turn the cube so that edges and corners face the cameras".into(),
        });
    }
    // Initial marker transforms by breadth-first linking from the dominant marker.
    let mut t_t_m: Vec<Option<Isometry3<f64>>> = vec![None; nm];
    t_t_m[dom] = Some(initial.markers[dom].pose);
    for _ in 0..nm {
        for i in 0..nm {
            if t_t_m[i].is_some() {
                continue;
            }
            let mut est = Vec::new();
            for f in &data {
                let Some(p_i) = f.poses.get(&i) else { continue };
                for (j, p_j) in &f.poses {
                    if let Some(t_j) = t_t_m[*j] {
                        est.push(t_j * p_j.inverse() * p_i);
                    }
                }
            }
            t_t_m[i] = mean_pose(&est);
        }
    }
    let mut markers: Vec<usize> = Vec::new();
    for (i, t) in t_t_m.iter().enumerate() {
        match t {
            Some(_) => markers.push(i),
            None => {
                return Err(MarkerCubeError::TooFewViews {
                    step: "cube calibration",
                    needed: 1,
                    got: 0,
                    hint: format!("marker {} is never seen together with a marker linked to the dominant one {dominant}", initial.markers[i].id),
                });
            }
        }
    }
    let mut t_m: Vec<Isometry3<f64>> = t_t_m.iter().map(|t| t.unwrap_or_else(Isometry3::identity)).collect();
    // Initial frame poses from the first marker seen.
    let mut t_f: Vec<Isometry3<f64>> = data
        .iter()
        .map(|f| {
            let (i, p) = f.poses.iter().next().map(|(i, p)| (*i, *p)).unwrap_or((dom, Isometry3::identity()));
            p * t_m[i].inverse()
        })
        .collect();
    // Observations: (frame, marker index, side, local corner, normalised point).
    let mut obs = Vec::new();
    let mut counts: BTreeMap<i32, usize> = BTreeMap::new();
    for (fi, f) in data.iter().enumerate() {
        for side in Side::BOTH {
            for d in &f.dets[side.index()] {
                let Some(mi) = initial.index_of(d.id) else { continue };
                if !f.poses.contains_key(&mi) {
                    continue;
                }
                let local = local_square(initial.markers[mi].side);
                for (p, z) in local.iter().zip(&d.normalized) {
                    obs.push((fi, mi, side, *p, *z));
                }
            }
        }
        for mi in f.poses.keys() {
            *counts.entry(initial.markers[*mi].id).or_default() += 1;
        }
    }
    // Unknown blocks: frames 0..F, then markers except the dominant.
    let nf = data.len();
    let mblock: Vec<Option<usize>> = (0..nm).map(|i| if i == dom { None } else { Some(nf + i - usize::from(i > dom)) }).collect();
    let n = 6 * (nf + nm - 1);
    let residual = |obs: &[CornerObs], t_f: &[Isometry3<f64>], t_m: &[Isometry3<f64>]| -> f64 {
        obs.iter()
            .map(|&(fi, mi, side, p, z)| {
                let x = rig.to_camera(side, &(t_f[fi] * t_m[mi]).transform_point(&p));
                let e = (nalgebra::Vector2::new(x.x / x.z, x.y / x.z) - z) * rig.camera(side).focal();
                e.norm_squared()
            })
            .sum()
    };
    let mut cost = f64::INFINITY;
    for round in 0..3 {
    if round > 0 {
        // Drop views (frame, marker, camera) whose RMS error is an outlier.
        let mut per: BTreeMap<(usize, usize, usize), (f64, usize)> = BTreeMap::new();
        for &(fi, mi, side, p, z) in &obs {
            let x = rig.to_camera(side, &(t_f[fi] * t_m[mi]).transform_point(&p));
            let e = (nalgebra::Vector2::new(x.x / x.z, x.y / x.z) - z) * rig.camera(side).focal();
            let v = per.entry((fi, mi, side.index())).or_default();
            v.0 += e.norm_squared();
            v.1 += 1;
        }
        let mut rms: Vec<f64> = per.values().map(|(s, c)| (s / *c as f64).sqrt()).collect();
        rms.sort_by(f64::total_cmp);
        let thr = (3.0 * rms[rms.len() / 2]).max(0.3);
        obs.retain(|&(fi, mi, side, _, _)| per.get(&(fi, mi, side.index())).is_some_and(|(s, c)| (s / *c as f64).sqrt() <= thr));
    }
    cost = residual(&obs, &t_f, &t_m);
    let mut lambda = 1e-4;
    for _ in 0..30 {
        let mut h = DMatrix::<f64>::zeros(n, n);
        let mut g = DVector::<f64>::zeros(n);
        for &(fi, mi, side, p, z) in &obs {
            let f = rig.camera(side).focal();
            let x_t = t_m[mi].transform_point(&p).coords;
            let x_c = t_f[fi].transform_point(&Point3::from(x_t)).coords;
            let (x, rot) = match side {
                Side::Left => (x_c, Matrix3::identity()),
                Side::Right => (rig.r * x_c + rig.t, rig.r),
            };
            let iz = 1.0 / x.z;
            let jp = nalgebra::Matrix2x3::new(iz, 0.0, -x.x * iz * iz, 0.0, iz, -x.y * iz * iz) * rot * f;
            let e = (nalgebra::Vector2::new(x.x * iz, x.y * iz) - z) * f;
            let mut jf = nalgebra::Matrix3x6::zeros();
            jf.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-x_c.cross_matrix()));
            jf.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
            let jf = jp * jf;
            let mut jm = nalgebra::Matrix3x6::zeros();
            jm.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-x_t.cross_matrix()));
            jm.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
            let jm = jp * t_f[fi].rotation.to_rotation_matrix().matrix() * jm;
            let bf = 6 * fi;
            let add = |h: &mut DMatrix<f64>, a: usize, ja: &nalgebra::Matrix2x6<f64>, b: usize, jb: &nalgebra::Matrix2x6<f64>| {
                let blk = ja.transpose() * jb;
                let mut v = h.view_mut((a, b), (6, 6));
                v += blk;
            };
            add(&mut h, bf, &jf, bf, &jf);
            {
                let mut v = g.rows_mut(bf, 6);
                v += jf.transpose() * e;
            }
            if let Some(bm) = mblock[mi] {
                let bm = 6 * bm;
                add(&mut h, bm, &jm, bm, &jm);
                add(&mut h, bf, &jf, bm, &jm);
                add(&mut h, bm, &jm, bf, &jf);
                let mut v = g.rows_mut(bm, 6);
                v += jm.transpose() * e;
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut d = h.clone();
            for i in 0..n {
                d[(i, i)] = d[(i, i)] * (1.0 + lambda) + 1e-9;
            }
            let Some(chol) = d.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol.solve(&(-&g));
            let nf_new: Vec<Isometry3<f64>> = (0..nf).map(|i| se3_exp_left(&Vector6::from_column_slice(&step.as_slice()[6 * i..6 * i + 6])) * t_f[i]).collect();
            let nm_new: Vec<Isometry3<f64>> = (0..nm)
                .map(|i| match mblock[i] {
                    Some(b) => se3_exp_left(&Vector6::from_column_slice(&step.as_slice()[6 * b..6 * b + 6])) * t_m[i],
                    None => t_m[i],
                })
                .collect();
            let c = residual(&obs, &nf_new, &nm_new);
            if c.is_finite() && c < cost {
                let rel = (cost - c) / cost.max(1e-300);
                t_f = nf_new;
                t_m = nm_new;
                cost = c;
                lambda = (lambda * 0.3).max(1e-10);
                improved = rel > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    }
    let model = CubeModel {
        dictionary: initial.dictionary.clone(),
        markers: initial.markers.iter().zip(&t_m).map(|(m, t)| MarkerModel::from_pose(m.id, *t, m.side)).collect(),
        tip: initial.tip,
    };
    let _ = markers;
    let mut per_marker: BTreeMap<i32, (f64, usize)> = BTreeMap::new();
    for &(fi, mi, side, p, z) in &obs {
        let x = rig.to_camera(side, &(t_f[fi] * t_m[mi]).transform_point(&p));
        let e = (nalgebra::Vector2::new(x.x / x.z, x.y / x.z) - z) * rig.camera(side).focal();
        let v = per_marker.entry(initial.markers[mi].id).or_default();
        v.0 += e.norm_squared();
        v.1 += 1;
    }
    let marker_rms_px = per_marker.into_iter().map(|(id, (s, c))| (id, (s / c as f64).sqrt())).collect();
    Ok(CubeCalibration { model, rms_px: (cost / obs.len().max(1) as f64).sqrt(), frames_used: nf, observations: counts, marker_rms_px })
}

/// Result of [`pivot_calibration`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pivot {
    /// The tip in the cube frame T (m).
    pub tip_t: Vector3<f64>,
    /// The fixed pivot point in the camera frame C (m).
    pub pivot_c: Point3<f64>,
    /// RMS residual (m) of `R_i·tip + t_i − pivot`.
    pub rms_m: f64,
}

/// Pivot calibration: the probe is turned about its fixed tip while `T_C_T`
/// is tracked; solves `R_i·x + t_i = p` for the tip `x` (in T) and the pivot
/// `p` (in C) by linear least squares.
pub fn pivot_calibration(poses: &[Isometry3<f64>]) -> Result<Pivot> {
    if poses.len() < 3 {
        return Err(MarkerCubeError::TooFewViews { step: "pivot calibration", needed: 3, got: poses.len(), hint: "track the probe while it is turned about its tip".into() });
    }
    let mut a = DMatrix::<f64>::zeros(3 * poses.len(), 6);
    let mut b = DVector::<f64>::zeros(3 * poses.len());
    for (i, p) in poses.iter().enumerate() {
        let r = p.rotation.to_rotation_matrix().into_inner();
        a.view_mut((3 * i, 0), (3, 3)).copy_from(&r);
        a.view_mut((3 * i, 3), (3, 3)).copy_from(&(-Matrix3::identity()));
        b.rows_mut(3 * i, 3).copy_from(&(-p.translation.vector));
    }
    let svd = a.clone().svd(true, true);
    let smin = svd.singular_values.min();
    let smax = svd.singular_values.max();
    if !(smin > 1e-3 * smax) {
        return Err(MarkerCubeError::Degenerate {
            step: "pivot calibration",
            reason: format!("the poses do not rotate enough about two axes to fix the tip (condition {:.1e}); tilt the probe about its resting tip in two directions", smax / smin.max(1e-300)),
        });
    }
    let x = svd.solve(&b, 1e-12).map_err(|e| MarkerCubeError::Invalid { what: "pivot calibration", reason: e.to_string() })?;
    let res = &a * &x - &b;
    Ok(Pivot {
        tip_t: Vector3::new(x[0], x[1], x[2]),
        pivot_c: Point3::new(x[3], x[4], x[5]),
        rms_m: (res.norm_squared() / poses.len() as f64).sqrt(),
    })
}
