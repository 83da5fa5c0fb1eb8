//! Composite-rigid-body algorithm for the joint-space mass matrix M(q)
//! (Featherstone, *Rigid Body Dynamics Algorithms*, §6.2) on the ten-parameter
//! rigid inertias of [`crate::spatial`], plus a Cholesky solve of M.
//!
//! One backward sweep: body i's composite inertia `I^c_i = I_i + Σ Xᵀ I^c X`
//! of its subtree is complete when the sweep reaches it, so column i is
//! formed right there — `F = I^c_i S_i`, `M_ii = S_iᵀ F + rotor`, then F
//! carried to the root (`Xᵀ F`) giving `M_ki = S_kᵀ F` — and only the
//! subtree inertia travels on to the parent. M is symmetric: each
//! off-diagonal entry is computed once.

#![allow(clippy::needless_range_loop)] // index-based dense linear algebra reads clearer

use nalgebra::{Matrix3, Vector3};

use crate::chain::MAX_DOF;
use crate::rnea::{FastChain, joint_transform};
use crate::spatial::{RigidInertia, body_inertia, force_to_parent, project, rigid_times_axis};

/// M(q) into the row-major `n × n` buffer `out` (rotor inertia on the diagonal).
pub fn mass_matrix(fc: &FastChain, q: &[f64], out: &mut [[f64; MAX_DOF]; MAX_DOF]) {
    // Stack arrays sized to the chain: zeroing MAX_DOF of them costs more
    // than a small arm's arithmetic.
    match fc.dof() {
        0 => {}
        1 => kernel::<1>(fc, q, out),
        2 => kernel::<2>(fc, q, out),
        3 => kernel::<3>(fc, q, out),
        4 => kernel::<4>(fc, q, out),
        5 => kernel::<5>(fc, q, out),
        6 => kernel::<6>(fc, q, out),
        7 => kernel::<7>(fc, q, out),
        8 => kernel::<8>(fc, q, out),
        _ => kernel::<MAX_DOF>(fc, q, out),
    }
}

fn kernel<const D: usize>(fc: &FastChain, q: &[f64], out: &mut [[f64; MAX_DOF]; MAX_DOF]) {
    let n = fc.dof();
    let mut rot = [Matrix3::zeros(); D];
    let mut pos = [Vector3::zeros(); D];
    for (i, (j, &qi)) in fc.joints.iter().zip(q).enumerate().take(D) {
        (rot[i], pos[i]) = joint_transform(j, qi);
    }
    let mut from_child = RigidInertia::ZERO;
    for i in (0..n).rev() {
        let j = &fc.joints[i];
        let ic = body_inertia(j).plus(&from_child);
        let (mut fn_, mut ff) = rigid_times_axis(&ic, j);
        out[i][i] = project(j, &fn_, &ff) + j.rotor;
        for k in (1..=i).rev() {
            (fn_, ff) = force_to_parent(&rot[k], &pos[k], &fn_, &ff);
            let v = project(&fc.joints[k - 1], &fn_, &ff);
            out[i][k - 1] = v;
            out[k - 1][i] = v;
        }
        if i > 0 {
            from_child = ic.to_parent(&rot[i], &pos[i]);
        }
    }
}

/// Solves `M x = b` in place by Cholesky (`LLᵀ`) on the stack; `false` if M
/// is not positive definite.
pub fn cholesky_solve(m: &mut [[f64; MAX_DOF]; MAX_DOF], n: usize, b: &mut [f64]) -> bool {
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            d -= m[j][k] * m[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let l = d.sqrt();
        m[j][j] = l;
        for i in j + 1..n {
            let mut s = m[i][j];
            for k in 0..j {
                s -= m[i][k] * m[j][k];
            }
            m[i][j] = s / l;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= m[i][k] * b[k];
        }
        b[i] = s / m[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= m[k][i] * b[k];
        }
        b[i] = s / m[i][i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rnea::{Kin, rnea_kin};

    /// M column by column from RNE with unit accelerations (q̇ = 0, no
    /// gravity, no friction): an independent formulation.
    fn by_rne(fc: &FastChain, q: &[f64]) -> Vec<Vec<f64>> {
        let n = fc.dof();
        let kin = Kin::new(fc, q);
        let zero = vec![0.0; n];
        (0..n)
            .map(|c| {
                let mut e = vec![0.0; n];
                e[c] = 1.0;
                let mut col = vec![0.0; n];
                rnea_kin(fc, &kin, &zero, &e, false, false, &mut col);
                col
            })
            .collect()
    }

    #[test]
    fn crba_equals_unit_acceleration_rne_columns() {
        let mut chain = crate::urdf::parse_urdf(crate::rnea::tests::MIXED, "mixed.urdf", None).expect("urdf");
        for (i, e) in chain.elements.iter_mut().enumerate() {
            e.rotor_inertia = 0.01 * (i as f64 + 1.0);
        }
        let root = crate::plugin::repo_assets_root();
        let mut chains = vec![FastChain::new(&chain)];
        for id in ["scorbot-er7", "ur5"] {
            chains.push(FastChain::new(crate::load_robot(id, &root).expect("robot").chain()));
        }
        let mut seed = 3u64;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for fc in &chains {
            let n = fc.dof();
            for _ in 0..300 {
                let q: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
                let want = by_rne(fc, &q);
                let mut m = [[0.0; MAX_DOF]; MAX_DOF];
                mass_matrix(fc, &q, &mut m);
                let scale = want.iter().flatten().fold(1e-3f64, |a, v| a.max(v.abs()));
                for r in 0..n {
                    for c in 0..n {
                        assert!((m[r][c] - want[c][r]).abs() <= 1e-12 * scale, "M[{r}][{c}] = {} vs RNE {}", m[r][c], want[c][r]);
                    }
                }
            }
        }
    }
}
