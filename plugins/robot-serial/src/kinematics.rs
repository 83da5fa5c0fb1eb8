//! Forward kinematics of every frame and the geometric Jacobian (§3.3.2.2).

use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion};
use rpar_sdk::LinkPoses;

use crate::chain::{Chain, Element, JointKind};
use crate::tf::Tf;

/// `motion_i(q + offset)`: the joint's own transform.
pub fn motion(e: &Element, q: f64) -> Isometry3<f64> {
    let v = q + e.offset;
    match e.kind {
        JointKind::Revolute => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&e.axis, v),
        ),
        JointKind::Prismatic => Isometry3::from_parts(
            Translation3::from(e.axis.into_inner() * v),
            UnitQuaternion::identity(),
        ),
    }
}

/// Body (joint) frames `T_B_Ji` for i = 1..=n, written into `out` (length n).
/// `q` must have `chain.dof()` entries (checked by the caller).
pub fn body_frames(chain: &Chain, q: &[f64], out: &mut Vec<Isometry3<f64>>) {
    out.clear();
    let mut t = chain.base;
    for (e, &qi) in chain.elements.iter().zip(q) {
        t = t * e.origin * motion(e, qi);
        out.push(t);
    }
}

/// Every reported frame: links (`T_B_Ji · link_offset_i`), flange and end-effector.
pub fn link_poses(chain: &Chain, q: &[f64]) -> LinkPoses {
    let mut bodies = Vec::with_capacity(chain.dof());
    body_frames(chain, q, &mut bodies);
    let links = bodies
        .iter()
        .zip(&chain.elements)
        .map(|(t, e)| t * e.link_offset)
        .collect();
    let last = bodies.last().copied().unwrap_or(chain.base);
    let flange = last * chain.flange;
    LinkPoses {
        links,
        flange,
        end_effector: flange * chain.tool,
    }
}

/// `T_B_E` only.
pub fn end_effector(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    end_effector_tf(chain, q).to_iso()
}

/// `motion_i` as a [`Tf`].
#[inline]
pub fn motion_tf(e: &Element, q: f64) -> Tf {
    let v = q + e.offset;
    match e.kind {
        JointKind::Revolute => Tf::rotation(&e.axis, v),
        JointKind::Prismatic => Tf::translation((e.axis.into_inner() * v).into()),
    }
}

/// The chain's fixed transforms as [`Tf`]s, for many end-effector poses of
/// one chain (the IK's residual checks of its candidates): each quaternion
/// is converted once, not at every call. The same operations in the same
/// order as [`end_effector_tf`], so the same result to the bit.
#[derive(Clone, Debug)]
pub struct FkTable {
    base: Tf,
    origins: Vec<Tf>,
    end: Tf,
}

impl FkTable {
    /// The table of `chain`.
    pub fn new(chain: &Chain) -> Self {
        Self {
            base: Tf::from_iso(&chain.base),
            origins: chain.elements.iter().map(|e| Tf::from_iso(&e.origin)).collect(),
            end: Tf::from_iso(&(chain.flange * chain.tool)),
        }
    }

    /// `T_B_E` of `chain` (the chain the table was made from) at `q`.
    pub fn end_effector(&self, chain: &Chain, q: &[f64]) -> Tf {
        let mut t = self.base;
        for ((e, origin), &qi) in chain.elements.iter().zip(&self.origins).zip(q) {
            t = t.mul(origin).mul(&motion_tf(e, qi));
        }
        t.mul(&self.end)
    }
}

/// `T_B_E` on plain arrays (the IK's inner loop).
pub fn end_effector_tf(chain: &Chain, q: &[f64]) -> Tf {
    let mut t = Tf::from_iso(&chain.base);
    for (e, &qi) in chain.elements.iter().zip(q) {
        t = t.mul(&Tf::from_iso(&e.origin)).mul(&motion_tf(e, qi));
    }
    t.mul(&Tf::from_iso(&(chain.flange * chain.tool)))
}

/// Geometric Jacobian of the end-effector point in B, 6 × n, rows (v; ω):
/// column i is `(z_i × (p_E − p_i); z_i)` for a revolute joint and `(z_i; 0)`
/// for a prismatic one, with `z_i`, `p_i` the joint axis and a point on it in B.
pub fn jacobian(chain: &Chain, q: &[f64]) -> DMatrix<f64> {
    let n = chain.dof();
    let mut bodies = Vec::with_capacity(n);
    body_frames(chain, q, &mut bodies);
    let last = bodies.last().copied().unwrap_or(chain.base);
    let p_e = (last * chain.flange * chain.tool).translation.vector;
    let mut j = DMatrix::zeros(6, n);
    for (i, (t, e)) in bodies.iter().zip(&chain.elements).enumerate() {
        let z = t.rotation * e.axis.into_inner();
        let p = t.translation.vector;
        let (v, w) = match e.kind {
            JointKind::Revolute => (z.cross(&(p_e - p)), z),
            JointKind::Prismatic => (z, nalgebra::Vector3::zeros()),
        };
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
    }
    j
}
