//! Forward dynamics by the articulated-body algorithm (Featherstone, *Rigid
//! Body Dynamics Algorithms*, §7.3, Table 7.1), O(n) and allocation-free.
//!
//! Spatial vectors in body coordinates, motion `[ω; v]`, force `[n; f]`, as
//! in [`crate::crba`], with the 3×3-block transforms of [`crate::spatial`]
//! (never a 6×6 matrix; articulated inertias as a rigid composite minus
//! rank-one terms, see pass 2). The joint model is
//! the one of [`crate::rnea`]: `τ_i = Sᵢᵀ f_i + I_m,i q̈_i + F_v q̇ + F_c sgn(q̇)`;
//! the rotor (armature) inertia adds to `D_i`, friction is subtracted from
//! `u_i` (Coulomb only above [`REST_SPEED`]). Gravity enters as the base
//! acceleration `[0; −g]`.

#![allow(clippy::needless_range_loop)] // body index i ties the per-body arrays together

use nalgebra::Vector3;
use rpar_sdk::robot::sgn;

use crate::chain::MAX_DOF;
use crate::joint_frame::{DhFrame, GeneralFrame, JointFrame};
use crate::joint_rotation::JointRotation;
use crate::rnea::FastChain;
use crate::spatial::{RigidInertia, body_inertia, cross_force, force_to_parent};

/// Below this joint speed (rad/s or m/s) a velocity is round-off of zero
/// and Coulomb friction does not act.
///
/// Why: holding still with gravity feed-forward, τ = G(q) cancels in ABA
/// only to round-off (q̈ ≈ 1e-31, where CRBA's `τ − bias` happened to be
/// exactly 0). An integrator then carries q̇ ≈ 1e-34, `sgn` turns it into
/// the full Coulomb torque, and the explicit step makes the joint chatter
/// (0.24 mm of drift in 0.1 s on the Scorbot). 1e-12 is far below any
/// speed a controller distinguishes and far above that round-off.
pub const REST_SPEED: f64 = 1e-12;

/// `sgn` with the band |v| ≤ [`REST_SPEED`] counted as at rest.
#[inline]
fn sgn_at_rest(v: f64) -> f64 {
    if v.abs() <= REST_SPEED { 0.0 } else { sgn(v) }
}

/// q̈ = FD(q, q̇, τ) with gravity, rotor inertia and friction (the terms of
/// [`crate::rnea::rnea`] with `gravity = friction = true`) into `qdd`.
/// Returns `false` (and leaves `qdd` unspecified) if an articulated inertia
/// `D_i` is not positive: the chain has a massless tip.
pub fn forward_dynamics(fc: &FastChain, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> bool {
    // Per-body arrays sized to the chain (the stack buffers are zeroed on
    // every call: MAX_DOF of them cost more than the arithmetic of a 5-axis arm).
    if fc.dh_form {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { dh_avx2(fc, q, qd, tau, qdd) };
        }
        dispatch::<DhFrame>(fc, q, qd, tau, qdd)
    } else {
        dispatch::<GeneralFrame>(fc, q, qd, tau, qdd)
    }
}

/// The D-H kernel compiled for AVX2 (the same IEEE operations, wider registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn dh_avx2(fc: &FastChain, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> bool {
    dispatch::<DhFrame>(fc, q, qd, tau, qdd)
}

/// The kernel with arrays sized to the chain.
#[inline(always)]
fn dispatch<F: JointFrame>(fc: &FastChain, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> bool {
    match fc.dof() {
        0 => true,
        1 => kernel::<1, F>(fc, q, qd, tau, qdd),
        2 => kernel::<2, F>(fc, q, qd, tau, qdd),
        3 => kernel::<3, F>(fc, q, qd, tau, qdd),
        4 => kernel::<4, F>(fc, q, qd, tau, qdd),
        5 => kernel::<5, F>(fc, q, qd, tau, qdd),
        6 => kernel::<6, F>(fc, q, qd, tau, qdd),
        7 => kernel::<7, F>(fc, q, qd, tau, qdd),
        8 => kernel::<8, F>(fc, q, qd, tau, qdd),
        _ => kernel::<MAX_DOF, F>(fc, q, qd, tau, qdd),
    }
}

/// [`forward_dynamics`] with arrays of `D ≥ dof` bodies, in the joint-frame convention `F`.
#[inline(always)]
fn kernel<const D: usize, F: JointFrame>(fc: &FastChain, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> bool {
    // (A constant n = D, unrolling every loop, measured slower.)
    let n = fc.dof();
    let joints = &fc.joints;
    let z = Vector3::zeros();
    let mut rot = [F::Rotation::IDENTITY; D];
    let mut pos = [z; D];
    for (i, (j, &qi)) in joints.iter().zip(q).enumerate() {
        (rot[i], pos[i]) = F::transform(j, qi);
    }
    let mut cw = [z; D];
    let mut cl = [z; D];
    let mut pn = [z; D];
    let mut pf = [z; D];
    // Pass 1 (root to tip): velocities, velocity-product accelerations, bias forces.
    let (mut pw, mut pl) = (z, z);
    for i in 0..n {
        let j = &joints[i];
        let (r, p) = (&rot[i], &pos[i]);
        // X v_parent = [E ω; E (v − p × ω)].
        let mut w = r.rotate_back(&pw);
        let mut v = r.rotate_back(&(pl - p.cross(&pw)));
        let (sw, sl) = F::along_axis(j, qd[i]);
        w += sw;
        v += sl;
        (cw[i], cl[i]) = F::velocity_product(j, &w, &v, qd[i]);
        let (hn, hf) = body_inertia(j).mul(&w, &v);
        (pn[i], pf[i]) = cross_force(&w, &v, &hn, &hf);
        (pw, pl) = (w, v);
    }
    // Pass 2 (tip to root). The articulated inertia of body i is kept as the
    // rigid composite of its subtree minus one rank-one term U Uᵀ/D per
    // joint below it, `I^A_i = I^c_i − Σ_{m>i} Y_m Y_mᵀ/D_m` (Y_m = U_m
    // carried to body i): the same matrix as the 6×6 recursion, but moving
    // it to the parent costs one rigid transform and one force transform per
    // term instead of a 6×6 congruence.
    let mut uw = [z; D];
    let mut ul = [z; D];
    let mut u = [0.0; D];
    let (mut yn, mut yf, mut inv_d) = ([z; D], [z; D], [0.0; D]);
    let mut composite = RigidInertia::ZERO;
    for i in (0..n).rev() {
        let j = &joints[i];
        composite = body_inertia(j).plus(&composite);
        // U = I^A S, D = Sᵀ U + rotor, u = τ − friction − Sᵀ p^A.
        let (mut uwi, mut uli) = F::times_axis(&composite, j);
        for m in i + 1..n {
            let k = F::project(j, &yn[m], &yf[m]) * inv_d[m];
            uwi -= yn[m] * k;
            uli -= yf[m] * k;
        }
        let di = F::project(j, &uwi, &uli) + j.rotor;
        if !(di > 0.0 && di.is_finite()) {
            return false;
        }
        let friction = j.friction.viscous * qd[i] + j.friction.coulomb * sgn_at_rest(qd[i]);
        let ui = tau[i] - friction - F::project(j, &pn[i], &pf[i]);
        // 1/D once: pass 3 multiplies by it (no division on its serial chain).
        (uw[i], ul[i], u[i], inv_d[i]) = (uwi, uli, ui, 1.0 / di);
        if i == 0 {
            continue;
        }
        // I^a = I^A − U Uᵀ/D (the term m = i joins);  p^a = p^A + I^a c + U u/D.
        (yn[i], yf[i]) = (uwi, uli);
        let (mut icn, mut icf) = composite.mul(&cw[i], &cl[i]);
        for m in i..n {
            let k = (yn[m].dot(&cw[i]) + yf[m].dot(&cl[i])) * inv_d[m];
            icn -= yn[m] * k;
            icf -= yf[m] * k;
        }
        let k = ui * inv_d[i];
        let an = pn[i] + icn + uwi * k;
        let af = pf[i] + icf + uli * k;
        // Into the parent.
        let (r, p) = (&rot[i], &pos[i]);
        composite = composite.to_parent(r, p);
        for m in i..n {
            (yn[m], yf[m]) = force_to_parent(r, p, &yn[m], &yf[m]);
        }
        let (tn, tf) = force_to_parent(r, p, &an, &af);
        pn[i - 1] += tn;
        pf[i - 1] += tf;
    }
    // Pass 3 (root to tip): accelerations. The base accelerates at −g.
    let (mut aw, mut al) = (z, -fc.gravity_j0);
    for i in 0..n {
        let j = &joints[i];
        let (r, p) = (&rot[i], &pos[i]);
        let w = r.rotate_back(&aw) + cw[i];
        let v = r.rotate_back(&(al - p.cross(&aw))) + cl[i];
        let qddi = (u[i] - uw[i].dot(&w) - ul[i].dot(&v)) * inv_d[i];
        qdd[i] = qddi;
        let (sw, sl) = F::along_axis(j, qddi);
        (aw, al) = (w + sw, v + sl);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use crate::crba::{cholesky_solve, mass_matrix};
    use crate::rnea::rnea;

    /// CRBA + Cholesky: the reference.
    fn reference(fc: &FastChain, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
        let n = fc.dof();
        let zero = vec![0.0; n];
        let mut b = vec![0.0; n];
        rnea(fc, q, qd, &zero, true, true, &mut b);
        for i in 0..n {
            b[i] = tau[i] - b[i];
        }
        let mut m = [[0.0; MAX_DOF]; MAX_DOF];
        mass_matrix(fc, q, &mut m);
        assert!(cholesky_solve(&mut m, n, &mut b));
        b
    }

    fn rng(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn agree(fc: &FastChain, seed: u64, samples: usize) {
        let n = fc.dof();
        let mut rnd = rng(seed);
        for _ in 0..samples {
            let q: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
            let qd: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            let tau: Vec<f64> = (0..n).map(|_| 20.0 * rnd()).collect();
            let want = reference(fc, &q, &qd, &tau);
            let mut got = vec![0.0; n];
            assert!(forward_dynamics(fc, &q, &qd, &tau, &mut got));
            let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (a, b) in want.iter().zip(&got) {
                assert!((a - b).abs() <= 1e-10 * scale, "CRBA {want:?} vs ABA {got:?}");
            }
        }
    }

    #[test]
    fn aba_equals_crba_and_cholesky_on_a_mixed_chain() {
        // Prismatic joint, skewed axes, offset COMs, friction, rotors.
        let mut chain = crate::urdf::parse_urdf(crate::rnea::tests::MIXED, "mixed.urdf", None).expect("urdf");
        for (i, e) in chain.elements.iter_mut().enumerate() {
            e.rotor_inertia = 0.01 * (i as f64 + 1.0);
        }
        agree(&FastChain::new(&chain), 11, 500);
    }

    #[test]
    fn aba_in_the_dh_frame_equals_crba_and_cholesky_with_a_prismatic_joint() {
        let fc = crate::rnea::tests::chain_with_rotors(&crate::rnea::tests::dh_mixed());
        assert!(fc.dh_form);
        agree(&fc, 13, 500);
    }

    #[test]
    fn aba_equals_crba_and_cholesky_on_the_shipped_robots() {
        let root = crate::plugin::repo_assets_root();
        for id in ["scorbot-er7", "ur5"] {
            let robot = crate::load_robot(id, &root).expect("robot");
            agree(&FastChain::new(robot.chain()), 5, 500);
        }
    }

    #[test]
    fn the_dh_kernel_equals_the_general_one_and_avx2_changes_no_bit() {
        let root = crate::plugin::repo_assets_root();
        let fc = FastChain::new(crate::load_robot("scorbot-er7", &root).expect("robot").chain());
        assert!(fc.dh_form, "the Scorbot's chain is in D-H form");
        assert!(!FastChain::new(crate::load_robot("ur5", &root).expect("robot").chain()).dh_form, "the UR5 turns about y");
        let mut rnd = rng(3);
        for _ in 0..500 {
            let q: Vec<f64> = (0..5).map(|_| 3.0 * rnd()).collect();
            let qd: Vec<f64> = (0..5).map(|_| 2.0 * rnd()).collect();
            let tau: Vec<f64> = (0..5).map(|_| 20.0 * rnd()).collect();
            let (mut dh, mut general) = ([0.0; 5], [0.0; 5]);
            assert!(dispatch::<DhFrame>(&fc, &q, &qd, &tau, &mut dh));
            assert!(dispatch::<GeneralFrame>(&fc, &q, &qd, &tau, &mut general));
            let scale = general.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (a, b) in dh.iter().zip(&general) {
                assert!((a - b).abs() <= 1e-12 * scale, "D-H {dh:?} vs general {general:?}");
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let mut wide = [0.0; 5];
                // SAFETY: the CPU has AVX2 (checked just above).
                assert!(unsafe { dh_avx2(&fc, &q, &qd, &tau, &mut wide) });
                assert_eq!(wide.map(f64::to_bits), dh.map(f64::to_bits), "the AVX2 build rounds as the plain one");
            }
        }
    }

    #[test]
    fn a_massless_tip_is_refused_not_divided_by() {
        let mut chain = crate::urdf::parse_urdf(crate::rnea::tests::MIXED, "mixed.urdf", None).expect("urdf");
        let last = chain.elements.len() - 1;
        chain.elements[last].inertia.mass = 0.0;
        chain.elements[last].inertia.inertia = Matrix3::zeros();
        let fc = FastChain::new(&chain);
        let mut out = [0.0; 4];
        assert!(!forward_dynamics(&fc, &[0.1; 4], &[0.0; 4], &[0.0; 4], &mut out));
    }
}
