//! Recursive Newton–Euler inverse dynamics (§3.3.2.3; Luh–Walker–Paul in
//! body coordinates, as in Featherstone 2000 / Craig ch. 6), allocation-free:
//! all scratch lives in fixed-size stack arrays of [`MAX_DOF`] entries.
//!
//! τ_i = z_i · n_i (revolute) or z_i · f_i (prismatic)
//!     + I_m,i r_i² q̈_i                      (rotor inertia, always on)
//!     + F_v,i q̇_i + F_c,i sgn(q̇_i)          (friction, when selected)
//!
//! Rotor model: each rotor is a spinning disc whose joint-side inertia
//! `I_m r²` is driven by q̈_i only (the gyroscopic coupling of the rotor with
//! the carrying link's rotation is neglected — the usual "armature" model).

use nalgebra::{Matrix3, Vector3};
use rpar_sdk::Friction;
use rpar_sdk::robot::sgn;

use crate::chain::{Chain, JointKind, MAX_DOF};
use crate::joint_frame::{DhFrame, GeneralFrame, JointFrame};
use crate::joint_rotation::{DhRotation, JointRotation, Twist};

/// Per-joint constants pre-extracted from the [`Chain`] for the hot loops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastJoint {
    /// Rotation of the fixed origin (parent body → joint frame at q = 0).
    pub rot_o: Matrix3<f64>,
    /// Translation of the fixed origin, in the parent body frame.
    pub pos_o: Vector3<f64>,
    /// Unit joint axis in the body frame.
    pub axis: Vector3<f64>,
    /// Axis is exactly +z (D-H): cheap rotation.
    pub axis_is_z: bool,
    /// The fixed origin's rotation when it is a twist about x (D-H).
    pub twist: Option<Twist>,
    /// Prismatic joint.
    pub prismatic: bool,
    /// Joint offset.
    pub offset: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the COM, body axes (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Inertia about the body origin, `I_c − m[c]×[c]×` (the spatial
    /// inertia's upper-left block, for the mass matrix and forward dynamics).
    pub inertia_origin: Matrix3<f64>,
    /// Reflected rotor inertia (kg·m²).
    pub rotor: f64,
    /// Friction.
    pub friction: Friction,
}

/// The fast form of a whole chain.
#[derive(Clone, Debug, PartialEq)]
pub struct FastChain {
    /// Joints.
    pub joints: Vec<FastJoint>,
    /// Gravity expressed in the frame J0 (base transform applied).
    pub gravity_j0: Vector3<f64>,
    /// Every joint is in D-H form (a twisted origin, axis = body z): the
    /// kernels run in [`crate::joint_frame::DhFrame`].
    pub dh_form: bool,
}

impl FastChain {
    /// Extracts the constants of `chain`.
    pub fn new(chain: &Chain) -> Self {
        let joints: Vec<FastJoint> = chain
            .elements
            .iter()
            .map(|e| FastJoint {
                rot_o: e.origin.rotation.to_rotation_matrix().into_inner(),
                pos_o: e.origin.translation.vector,
                axis: e.axis.into_inner(),
                axis_is_z: e.axis.into_inner() == Vector3::z(),
                twist: Twist::of(&e.origin.rotation.to_rotation_matrix().into_inner()),
                prismatic: e.kind == JointKind::Prismatic,
                offset: e.offset,
                mass: e.inertia.mass,
                com: e.inertia.com,
                inertia: e.inertia.inertia,
                inertia_origin: e.inertia.inertia - e.inertia.com.cross_matrix() * e.inertia.com.cross_matrix() * e.inertia.mass,
                rotor: e.rotor_inertia,
                friction: e.friction,
            })
            .collect();
        let dh_form = joints.iter().all(|j| j.twist.is_some() && j.axis_is_z);
        Self {
            joints,
            gravity_j0: chain.base.rotation.inverse() * chain.gravity,
            dh_form,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
}

/// Joint transforms of one configuration: `R_i` (body i → parent axes) and
/// `p_i` (body origin in the parent frame).
#[derive(Clone, Copy, Debug)]
pub struct Kin {
    /// Rotations.
    pub rot: [Matrix3<f64>; MAX_DOF],
    /// Translations.
    pub pos: [Vector3<f64>; MAX_DOF],
}

/// Rodrigues: rotation by angle `t` about unit `k`.
#[inline]
fn axis_rotation(k: &Vector3<f64>, t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    let kx = k.cross_matrix();
    Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// `(R_i, p_i)` of joint `j` at the joint value `qi`.
#[inline(always)]
pub(crate) fn joint_transform(j: &FastJoint, qi: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let v = qi + j.offset;
    if j.prismatic {
        (j.rot_o, j.pos_o + j.rot_o * (j.axis * v))
    } else if j.axis_is_z {
        let (s, c) = v.sin_cos();
        let c0 = j.rot_o.column(0);
        let c1 = j.rot_o.column(1);
        let mut r = j.rot_o;
        r.set_column(0, &(c0 * c + c1 * s));
        r.set_column(1, &(c1 * c - c0 * s));
        (r, j.pos_o)
    } else {
        (j.rot_o * axis_rotation(&j.axis, v), j.pos_o)
    }
}

/// [`joint_transform`] of a joint in D-H form (`twist` set, axis = body z):
/// the same transform, with the rotation as a [`DhRotation`].
#[inline(always)]
pub(crate) fn dh_transform(j: &FastJoint, twist: Twist, qi: f64) -> (DhRotation, Vector3<f64>) {
    let v = qi + j.offset;
    if j.prismatic {
        (DhRotation { twist, c: 1.0, s: 0.0 }, j.pos_o + j.rot_o * (j.axis * v))
    } else {
        let (s, c) = crate::trig::sin_cos(v);
        (DhRotation { twist, c, s }, j.pos_o)
    }
}

impl Kin {
    /// Computes the joint transforms at `q` (length = dof ≤ MAX_DOF).
    #[inline]
    pub fn new(fc: &FastChain, q: &[f64]) -> Self {
        let mut k = Kin {
            rot: [Matrix3::zeros(); MAX_DOF],
            pos: [Vector3::zeros(); MAX_DOF],
        };
        for (i, (j, &qi)) in fc.joints.iter().zip(q).enumerate() {
            (k.rot[i], k.pos[i]) = joint_transform(j, qi);
        }
        k
    }
}

/// One RNE pass on precomputed transforms. `gravity` adds the base
/// acceleration −g; `friction` adds F_v q̇ + F_c sgn(q̇). Lengths are the caller's duty.
#[inline]
pub fn rnea_kin(fc: &FastChain, kin: &Kin, qd: &[f64], qdd: &[f64], gravity: bool, friction: bool, tau: &mut [f64]) {
    let n = fc.dof();
    let mut f = [Vector3::zeros(); MAX_DOF];
    let mut nn = [Vector3::zeros(); MAX_DOF];
    // Base: ω = 0, ω̇ = 0, a = −g (gravity as an upward base acceleration).
    let mut wp = Vector3::zeros();
    let mut dwp = Vector3::zeros();
    let mut ap = if gravity { -fc.gravity_j0 } else { Vector3::zeros() };
    for i in 0..n {
        let j = &fc.joints[i];
        let rt = kin.rot[i].transpose();
        let p = kin.pos[i];
        let z = j.axis;
        // Linear acceleration of body origin, from the parent's motion.
        let a_par = ap + dwp.cross(&p) + wp.cross(&wp.cross(&p));
        let w_in = rt * wp;
        let (wi, dwi, ai);
        if j.prismatic {
            wi = w_in;
            dwi = rt * dwp;
            ai = rt * a_par + wi.cross(&z) * (2.0 * qd[i]) + z * qdd[i];
        } else {
            wi = w_in + z * qd[i];
            dwi = rt * dwp + z * qdd[i] + w_in.cross(&z) * qd[i];
            ai = rt * a_par;
        }
        // Newton–Euler of body i about its COM.
        let ac = ai + dwi.cross(&j.com) + wi.cross(&wi.cross(&j.com));
        let fi = ac * j.mass;
        let iw = j.inertia * wi;
        let ni = j.inertia * dwi + wi.cross(&iw);
        f[i] = fi;
        nn[i] = ni + j.com.cross(&fi);
        wp = wi;
        dwp = dwi;
        ap = ai;
    }
    // Backward: accumulate forces (about body origins) from the tip.
    let mut f_child = Vector3::zeros();
    let mut n_child = Vector3::zeros();
    for i in (0..n).rev() {
        if i + 1 < n {
            let r = kin.rot[i + 1];
            let p = kin.pos[i + 1];
            let fc_ = r * f_child;
            f[i] += fc_;
            nn[i] += r * n_child + p.cross(&fc_);
        }
        f_child = f[i];
        n_child = nn[i];
        let j = &fc.joints[i];
        let mut t = if j.prismatic { j.axis.dot(&f[i]) } else { j.axis.dot(&nn[i]) };
        t += j.rotor * qdd[i];
        if friction {
            t += j.friction.viscous * qd[i] + j.friction.coulomb * sgn(qd[i]);
        }
        tau[i] = t;
    }
}

/// τ(q, q̇, q̈) with gravity and friction switches.
pub fn rnea(fc: &FastChain, q: &[f64], qd: &[f64], qdd: &[f64], gravity: bool, friction: bool, tau: &mut [f64]) {
    let kin = Kin::new(fc, q);
    rnea_kin(fc, &kin, qd, qdd, gravity, friction, tau);
}

/// The path coefficients of eq. 4.15–4.18 at one sample:
/// `m = M q'`, `c = M q'' + C(q, q') q'`, `g = G + F_c sgn(q')`, `v = F_v q'`.
///
/// One fused pass: the joint transforms are computed once and the three RNE
/// recursions (m: q̇ = 0, q̈ = q'; c: q̇ = q', q̈ = q''; g: gravity only) run
/// side by side in the same forward and backward sweeps, with the terms that
/// vanish for a zero velocity (m, g) or a zero acceleration (g) left out —
/// the same arithmetic as three [`rnea_kin`] calls minus additions of exact
/// zeros. Lengths are the caller's duty (`dof()` each).
#[allow(clippy::too_many_arguments)]
pub fn path_coefficients(
    fc: &FastChain,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    m: &mut [f64],
    c: &mut [f64],
    g: &mut [f64],
    v: &mut [f64],
) {
    if fc.dh_form {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { path_coefficients_dh_avx2(fc, q, dq, ddq, m, c, g, v) };
        }
        path_coefficients_in::<DhFrame>(fc, q, dq, ddq, m, c, g, v)
    } else {
        path_coefficients_in::<GeneralFrame>(fc, q, dq, ddq, m, c, g, v)
    }
}

/// [`path_coefficients`] of a D-H chain compiled for AVX2 (the same IEEE
/// operations, wider registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn path_coefficients_dh_avx2(fc: &FastChain, q: &[f64], dq: &[f64], ddq: &[f64], m: &mut [f64], c: &mut [f64], g: &mut [f64], v: &mut [f64]) {
    path_coefficients_in::<DhFrame>(fc, q, dq, ddq, m, c, g, v)
}

/// [`path_coefficients`] in the joint-frame convention `F`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn path_coefficients_in<F: JointFrame>(fc: &FastChain, q: &[f64], dq: &[f64], ddq: &[f64], m: &mut [f64], c: &mut [f64], g: &mut [f64], v: &mut [f64]) {
    // Fixed-size scratch sized to the chain (most arms have ≤ 8 joints).
    match fc.dof() {
        0..=4 => path_coefficients_kernel::<4, F>(fc, q, dq, ddq, m, c, g, v),
        5..=6 => path_coefficients_kernel::<6, F>(fc, q, dq, ddq, m, c, g, v),
        7..=8 => path_coefficients_kernel::<8, F>(fc, q, dq, ddq, m, c, g, v),
        _ => path_coefficients_kernel::<MAX_DOF, F>(fc, q, dq, ddq, m, c, g, v),
    }
}

/// Forces and moments of one RNE recursion at every body.
#[derive(Clone, Copy)]
struct Wrench {
    f: Vector3<f64>,
    n: Vector3<f64>,
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn path_coefficients_kernel<const D: usize, F: JointFrame>(
    fc: &FastChain,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    m: &mut [f64],
    c: &mut [f64],
    g: &mut [f64],
    v: &mut [f64],
) {
    let n = fc.dof();
    debug_assert!(n <= D);
    let zero = Vector3::zeros();
    let mut rot = [F::Rotation::IDENTITY; D];
    let mut pos = [zero; D];
    let w0 = Wrench { f: zero, n: zero };
    let (mut wc, mut wm, mut wg) = ([w0; D], [w0; D], [w0; D]);
    // c: full recursion with q̇ = q', q̈ = q'', no gravity.
    let (mut wp, mut dwp, mut ap) = (zero, zero, zero);
    // m: q̇ = 0 (ω = 0 everywhere), q̈ = q'.
    let (mut dwm, mut am) = (zero, zero);
    // g: q̇ = q̈ = 0 (ω = ω̇ = 0), base acceleration −g.
    let mut ag = -fc.gravity_j0;
    for (i, j) in fc.joints.iter().enumerate().take(n) {
        let (r, p) = F::transform(j, q[i]);
        rot[i] = r;
        pos[i] = p;
        let (qd, qdd) = (dq[i], ddq[i]);
        // c channel (as in rnea_kin).
        let a_par = ap + dwp.cross(&p) + wp.cross(&wp.cross(&p));
        let w_in = r.rotate_back(&wp);
        let (wi, dwi, ai);
        if j.prismatic {
            wi = w_in;
            dwi = r.rotate_back(&dwp);
            ai = r.rotate_back(&a_par) + F::cross_axis(j, &wi, 2.0 * qd) + F::scaled_axis(j, qdd);
        } else {
            wi = w_in + F::scaled_axis(j, qd);
            dwi = r.rotate_back(&dwp) + F::scaled_axis(j, qdd) + F::cross_axis(j, &w_in, qd);
            ai = r.rotate_back(&a_par);
        }
        let ac = ai + dwi.cross(&j.com) + wi.cross(&wi.cross(&j.com));
        let fi = ac * j.mass;
        let ni = j.inertia * dwi + wi.cross(&(j.inertia * wi));
        wc[i] = Wrench { f: fi, n: ni + j.com.cross(&fi) };
        wp = wi;
        dwp = dwi;
        ap = ai;
        // m channel: ω = 0.
        let am_par = am + dwm.cross(&p);
        let (sw, sl) = F::along_axis(j, qd);
        let dwmi = r.rotate_back(&dwm) + sw;
        let ami = r.rotate_back(&am_par) + sl;
        let fmi = (ami + dwmi.cross(&j.com)) * j.mass;
        wm[i] = Wrench { f: fmi, n: j.inertia * dwmi + j.com.cross(&fmi) };
        dwm = dwmi;
        am = ami;
        // g channel: only the (gravity) acceleration propagates.
        ag = r.rotate_back(&ag);
        let fgi = ag * j.mass;
        wg[i] = Wrench { f: fgi, n: j.com.cross(&fgi) };
    }
    // Backward: accumulate the three recursions from the tip.
    let (mut cc, mut cm, mut cg) = (w0, w0, w0);
    for i in (0..n).rev() {
        if i + 1 < n {
            let (r, p) = (&rot[i + 1], &pos[i + 1]);
            for (w, child) in [(&mut wc[i], &cc), (&mut wm[i], &cm), (&mut wg[i], &cg)] {
                let fr = r.rotate(&child.f);
                w.f += fr;
                w.n += r.rotate(&child.n) + p.cross(&fr);
            }
        }
        cc = wc[i];
        cm = wm[i];
        cg = wg[i];
        let j = &fc.joints[i];
        let along = |w: &Wrench| F::project(j, &w.n, &w.f);
        m[i] = along(&cm) + j.rotor * dq[i];
        c[i] = along(&cc) + j.rotor * ddq[i];
        g[i] = along(&cg) + j.friction.coulomb * sgn(dq[i]);
        v[i] = j.friction.viscous * dq[i];
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A chain with a prismatic joint, skewed revolute axes, offset COMs,
    /// friction and rotors: every branch of the fused kernel.
    pub(crate) const MIXED: &str = r#"<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/><dynamics damping="0.3" friction="0.7"/></joint>
  <link name="l1"><inertial><origin xyz="0.02 0.01 0.1" rpy="0 0 0"/><mass value="2.0"/>
    <inertia ixx="0.03" ixy="0.001" ixz="0.0" iyy="0.02" iyz="0.002" izz="0.01"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0 0.2" rpy="0.3 -0.2 0.1"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.5" upper="0.5" effort="50" velocity="0.5"/><dynamics damping="1.5" friction="0.2"/></joint>
  <link name="l2"><inertial><origin xyz="0.1 -0.02 0.03" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0.0" ixz="0.001" iyy="0.015" iyz="0.0" izz="0.012"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0.01 0" rpy="-1.2 0.4 0.0"/><axis xyz="0.0 0.6 -0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0.08 0.0 -0.01" rpy="0 0 0"/><mass value="0.9"/>
    <inertia ixx="0.004" ixy="0.0" ixz="0.0" iyy="0.006" iyz="0.0" izz="0.005"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.15 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="l4"><inertial><origin xyz="0.0 0.03 0.02" rpy="0 0 0"/><mass value="0.4"/>
    <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.002"/></inertial></link>
</robot>"#;

    /// The three-pass reference: m, c, g from separate RNE passes on shared transforms.
    fn three_passes(fc: &FastChain, q: &[f64], dq: &[f64], ddq: &[f64]) -> [Vec<f64>; 4] {
        let n = fc.dof();
        let kin = Kin::new(fc, q);
        let zero = vec![0.0; n];
        let (mut m, mut c, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        rnea_kin(fc, &kin, &zero, dq, false, false, &mut m);
        rnea_kin(fc, &kin, dq, ddq, false, false, &mut c);
        rnea_kin(fc, &kin, &zero, &zero, true, false, &mut g);
        let mut v = vec![0.0; n];
        for (i, j) in fc.joints.iter().enumerate() {
            g[i] += j.friction.coulomb * sgn(dq[i]);
            v[i] = j.friction.viscous * dq[i];
        }
        [m, c, g, v]
    }

    /// `MIXED` in D-H form: every origin twisted about x only, every axis
    /// (the prismatic one too) along body z; the same links.
    pub(crate) fn dh_mixed() -> String {
        let dh = MIXED
            .replace(r#"rpy="0.3 -0.2 0.1"/><axis xyz="0.6 0 0.8"/>"#, r#"rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>"#)
            .replace(r#"rpy="-1.2 0.4 0.0"/><axis xyz="0.0 0.6 -0.8"/>"#, r#"rpy="0.7 0 0"/><axis xyz="0 0 1"/>"#);
        assert_ne!(dh, MIXED);
        dh
    }

    /// `urdf` parsed, with rotor inertias on every joint.
    pub(crate) fn chain_with_rotors(urdf: &str) -> FastChain {
        let mut chain = crate::urdf::parse_urdf(urdf, "test.urdf", None).expect("urdf");
        for (i, e) in chain.elements.iter_mut().enumerate() {
            e.rotor_inertia = 0.01 * (i as f64 + 1.0);
        }
        FastChain::new(&chain)
    }

    fn fused_matches_three_passes(fc: &FastChain) {
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..200 {
            let q: Vec<f64> = (0..4).map(|_| 2.0 * rnd()).collect();
            let dq: Vec<f64> = (0..4).map(|_| rnd()).collect();
            let ddq: Vec<f64> = (0..4).map(|_| 3.0 * rnd()).collect();
            let want = three_passes(fc, &q, &dq, &ddq);
            let mut got = [vec![0.0; 4], vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]];
            let [m, c, g, v] = &mut got;
            path_coefficients(fc, &q, &dq, &ddq, m, c, g, v);
            for (w, o) in want.iter().zip(&got) {
                for (a, b) in w.iter().zip(o) {
                    assert!((a - b).abs() <= 1e-13 * (1.0 + a.abs()), "{w:?} vs {o:?}");
                }
            }
            if fc.dh_form {
                // The plain D-H build (CPUs without AVX2) and the AVX2 one round alike.
                let mut plain = [vec![0.0; 4], vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]];
                let [m, c, g, v] = &mut plain;
                path_coefficients_in::<DhFrame>(fc, &q, &dq, &ddq, m, c, g, v);
                let bits = |t: &[Vec<f64>; 4]| t.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut wide = [vec![0.0; 4], vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]];
                    let [m, c, g, v] = &mut wide;
                    // SAFETY: the CPU has AVX2 (checked just above).
                    unsafe { path_coefficients_dh_avx2(fc, &q, &dq, &ddq, m, c, g, v) };
                    assert_eq!(bits(&wide), bits(&plain), "the AVX2 build rounds as the plain one");
                }
                assert_eq!(bits(&plain), bits(&got));
            }
        }
    }

    #[test]
    fn fused_path_coefficients_match_three_rne_passes() {
        let fc = chain_with_rotors(MIXED);
        assert_eq!(fc.dof(), 4);
        assert!(fc.joints.iter().any(|j| j.prismatic) && fc.joints.iter().any(|j| !j.axis_is_z && !j.prismatic));
        assert!(!fc.dh_form);
        fused_matches_three_passes(&fc);
    }

    #[test]
    fn fused_path_coefficients_in_the_dh_frame_match_three_rne_passes() {
        let fc = chain_with_rotors(&dh_mixed());
        assert!(fc.dh_form && fc.joints.iter().any(|j| j.prismatic));
        fused_matches_three_passes(&fc);
    }
}
