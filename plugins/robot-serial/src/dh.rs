//! The `robot.ron` format: a standard D-H table with per-link dynamics,
//! limits, gravity, tool and shapes (the thesis' parametric model, §3.3.2,
//! §6.2, Table 6-1/6-2). Lengths are in mm and angles in degrees *in the file*
//! (named in each field); everything is SI once loaded.
//!
//! Convention: **standard (distal) D-H** as in Craig's first edition and the
//! thesis' Table 6-1: `A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`, frame `i`
//! at the distal end of link `i`. For a revolute joint `θ_i = q_i + theta_deg`;
//! for a prismatic joint `d_i = q_i + d_mm` and `θ_i = theta_deg`.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::robot::{LinkGeometry, LinkShape};
use rpar_sdk::{Friction, JointLimit, Limits};
use serde::{Deserialize, Serialize};

use crate::chain::{BodyInertia, Chain, Element, JointKind};
use crate::error::ModelError;

/// A pose in file units: translation in mm, rotation as roll-pitch-yaw in
/// degrees (`R = Rz(yaw) Ry(pitch) Rx(roll)`, as URDF's `rpy`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PoseMmDeg {
    /// Translation (mm).
    #[serde(default)]
    pub xyz_mm: [f64; 3],
    /// Roll, pitch, yaw (deg).
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl PoseMmDeg {
    /// To an SI isometry.
    pub fn to_iso(&self) -> Isometry3<f64> {
        let [x, y, z] = self.xyz_mm;
        let [r, p, w] = self.rpy_deg.map(f64::to_radians);
        Isometry3::from_parts(
            Translation3::new(x * 1e-3, y * 1e-3, z * 1e-3),
            UnitQuaternion::from_euler_angles(r, p, w),
        )
    }

    /// From an SI isometry.
    pub fn from_iso(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector * 1e3;
        let (r, p, w) = iso.rotation.euler_angles();
        Self {
            xyz_mm: [t.x, t.y, t.z],
            rpy_deg: [r.to_degrees(), p.to_degrees(), w.to_degrees()],
        }
    }
}

/// A shape in file units, attached to a D-H link frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeMm {
    /// Box with full side lengths (mm).
    Box {
        /// Side lengths (mm).
        size_mm: [f64; 3],
    },
    /// Cylinder along local z.
    Cylinder {
        /// Radius (mm).
        radius_mm: f64,
        /// Full length (mm).
        length_mm: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (mm).
        radius_mm: f64,
    },
    /// Capsule along local z (`length_mm` between the sphere centres).
    Capsule {
        /// Radius (mm).
        radius_mm: f64,
        /// Distance between the sphere centres (mm).
        length_mm: f64,
    },
}

impl ShapeMm {
    fn to_shape(&self) -> LinkShape {
        match *self {
            ShapeMm::Box { size_mm } => LinkShape::Cuboid {
                half_extents: Vector3::from(size_mm) * 0.5e-3,
            },
            ShapeMm::Cylinder { radius_mm, length_mm } => LinkShape::Cylinder {
                radius: radius_mm * 1e-3,
                half_height: length_mm * 0.5e-3,
            },
            ShapeMm::Sphere { radius_mm } => LinkShape::Sphere { radius: radius_mm * 1e-3 },
            ShapeMm::Capsule { radius_mm, length_mm } => LinkShape::Capsule {
                radius: radius_mm * 1e-3,
                half_height: length_mm * 0.5e-3,
            },
        }
    }

    fn from_shape(shape: &LinkShape) -> Option<Self> {
        Some(match *shape {
            LinkShape::Cuboid { half_extents } => ShapeMm::Box {
                size_mm: (half_extents * 2e3).into(),
            },
            LinkShape::Cylinder { radius, half_height } => ShapeMm::Cylinder {
                radius_mm: radius * 1e3,
                length_mm: half_height * 2e3,
            },
            LinkShape::Sphere { radius } => ShapeMm::Sphere { radius_mm: radius * 1e3 },
            LinkShape::Capsule { radius, half_height } => ShapeMm::Capsule {
                radius_mm: radius * 1e3,
                length_mm: half_height * 2e3,
            },
            LinkShape::Mesh { .. } => return None,
        })
    }
}

/// A shape placed in a link frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedShape {
    /// Pose of the shape in the link frame.
    #[serde(default)]
    pub origin: PoseMmDeg,
    /// The shape.
    pub shape: ShapeMm,
}

/// Limits of one joint in file units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhLimits {
    /// Position range: degrees for a revolute joint, mm for a prismatic one.
    pub range_deg_or_mm: (f64, f64),
    /// |q̇| bound in SI (rad/s or m/s).
    pub velocity_max_si: f64,
    /// |τ| bound in SI (N·m or N); `effort_min_si` defaults to its negative.
    pub effort_max_si: f64,
    /// Optional lower (negative) effort bound for asymmetric limits (eq. 4.20).
    #[serde(default)]
    pub effort_min_si: Option<f64>,
}

/// Dynamics of one link, expressed in its D-H frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct DhDynamics {
    /// Link mass (kg).
    #[serde(default)]
    pub mass_kg: f64,
    /// Centre of mass in the link's D-H frame (mm).
    #[serde(default)]
    pub com_mm: [f64; 3],
    /// Inertia about the centre of mass, link-frame axes (kg·m²):
    /// `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`.
    #[serde(default)]
    pub inertia_kgm2: [f64; 6],
    /// Motor rotor inertia, motor side (kg·m²).
    #[serde(default)]
    pub motor_inertia_kgm2: f64,
    /// Gear ratio r (motor turns per joint turn); the joint sees `I_m · r²`.
    #[serde(default = "one")]
    pub gear_ratio: f64,
    /// Viscous friction, joint side (N·m·s/rad or N·s/m).
    #[serde(default)]
    pub viscous_si: f64,
    /// Coulomb friction, joint side (N·m or N).
    #[serde(default)]
    pub coulomb_si: f64,
}

fn one() -> f64 {
    1.0
}

/// One row of the D-H table with its link data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhJoint {
    /// Joint name.
    pub name: String,
    /// Revolute (default) or prismatic.
    #[serde(default = "revolute")]
    pub kind: JointKind,
    /// θ offset (revolute) or fixed θ (prismatic), degrees.
    #[serde(default)]
    pub theta_deg: f64,
    /// d (mm); the offset of the joint variable for a prismatic joint.
    #[serde(default)]
    pub d_mm: f64,
    /// a (mm).
    #[serde(default)]
    pub a_mm: f64,
    /// α (deg).
    #[serde(default)]
    pub alpha_deg: f64,
    /// Limits.
    pub limits: DhLimits,
    /// Dynamics of the link moved by this joint.
    #[serde(default)]
    pub dynamics: DhDynamics,
    /// Shapes in this link's D-H frame.
    #[serde(default)]
    pub shapes: Vec<PlacedShape>,
}

fn revolute() -> JointKind {
    JointKind::Revolute
}

/// A `robot.ron` file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhRobotFile {
    /// Model name.
    pub name: String,
    /// Must be `"standard"` (distal D-H, Table 6-1).
    #[serde(default = "standard")]
    pub convention: String,
    /// Gravity in B (m/s²).
    #[serde(default = "default_gravity")]
    pub gravity_si: [f64; 3],
    /// `T_B_0`: the D-H frame 0 in the base frame B.
    #[serde(default)]
    pub base: PoseMmDeg,
    /// `T_F_E`: the tool transform from the flange (D-H frame n).
    #[serde(default)]
    pub tool: PoseMmDeg,
    /// Shapes of the base, in B.
    #[serde(default)]
    pub base_shapes: Vec<PlacedShape>,
    /// The D-H table.
    pub joints: Vec<DhJoint>,
    /// Optional ACL (Scorbot controller A) encoder calibration, one axis per
    /// joint, for the `acl` exporter; the values must be read from the
    /// controller (see [`AclParams`](crate::export::AclParams)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acl: Option<Box<crate::export::AclParams>>,
    /// Controller gains suggested for simulating this robot
    /// ([`RobotModel::default_gains`](rpar_sdk::RobotModel::default_gains)),
    /// one entry per joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<rpar_sdk::ControllerGains>,
}

fn standard() -> String {
    "standard".to_owned()
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// One SI D-H row, as used by the analytic IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRow {
    /// Joint kind.
    pub kind: JointKind,
    /// θ offset (rad) or fixed θ.
    pub theta: f64,
    /// d (m).
    pub d: f64,
    /// a (m).
    pub a: f64,
    /// α (rad).
    pub alpha: f64,
}

impl DhRow {
    /// `Tz(d) Tx(a) Rx(α)`, the part of `A_i` after the joint rotation.
    pub fn post(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.a, 0.0, self.d),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha),
        )
    }
}

impl DhRobotFile {
    /// Parses RON text; `file` names the source in errors.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, ModelError> {
        ron::from_str::<Self>(text).map_err(|e| ModelError::Ron {
            file: file.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Pretty RON text.
    pub fn to_ron(&self) -> Result<String, ModelError> {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(6).struct_names(true);
        ron::ser::to_string_pretty(self, cfg).map_err(|e| ModelError::Unsupported(e.to_string()))
    }

    /// The SI D-H rows.
    pub fn rows(&self) -> Vec<DhRow> {
        self.joints
            .iter()
            .map(|j| DhRow {
                kind: j.kind,
                theta: j.theta_deg.to_radians(),
                d: j.d_mm * 1e-3,
                a: j.a_mm * 1e-3,
                alpha: j.alpha_deg.to_radians(),
            })
            .collect()
    }

    /// Converts to the internal chain (see [`crate::chain`]) and validates it.
    pub fn to_chain(&self) -> Result<Chain, ModelError> {
        if self.convention != "standard" {
            return Err(ModelError::invalid(
                "convention",
                format!("{:?} is not supported; use \"standard\" (distal D-H, Rz·Tz·Tx·Rx)", self.convention),
            ));
        }
        let mut elements = Vec::with_capacity(self.joints.len());
        let mut limits = Vec::with_capacity(self.joints.len());
        let mut geometry = Vec::new();
        let mut prev_post = Isometry3::identity();
        for s in &self.base_shapes {
            geometry.push(LinkGeometry { link: 0, offset: s.origin.to_iso(), shape: s.shape.to_shape() });
        }
        for (i, (j, row)) in self.joints.iter().zip(self.rows()).enumerate() {
            let loc = format!("joint {} ({})", i + 1, j.name);
            let rz = |t: f64| Isometry3::rotation(Vector3::z() * t);
            let (origin, offset, post) = match j.kind {
                JointKind::Revolute => (prev_post, row.theta, row.post()),
                JointKind::Prismatic => (prev_post * rz(row.theta), 0.0, row.post()),
            };
            let dy = &j.dynamics;
            let [ixx, iyy, izz, ixy, ixz, iyz] = dy.inertia_kgm2;
            let in_link = BodyInertia {
                mass: dy.mass_kg,
                com: Vector3::from(dy.com_mm) * 1e-3,
                inertia: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
            };
            if !(dy.gear_ratio.is_finite() && dy.motor_inertia_kgm2.is_finite()) {
                return Err(ModelError::invalid(loc, "gear ratio and motor inertia must be finite"));
            }
            elements.push(Element {
                name: j.name.clone(),
                kind: j.kind,
                origin,
                axis: Vector3::z_axis(),
                offset,
                link_offset: post,
                // Inertia given in D-H frame i = J_i · post_i.
                inertia: in_link.transformed(&post),
                rotor_inertia: dy.motor_inertia_kgm2 * dy.gear_ratio * dy.gear_ratio,
                friction: Friction { coulomb: dy.coulomb_si, viscous: dy.viscous_si },
            });
            let scale = match j.kind {
                JointKind::Revolute => std::f64::consts::PI / 180.0,
                JointKind::Prismatic => 1e-3,
            };
            let l = &j.limits;
            limits.push(JointLimit {
                position_min: l.range_deg_or_mm.0 * scale,
                position_max: l.range_deg_or_mm.1 * scale,
                velocity_max: l.velocity_max_si,
                torque_min: l.effort_min_si.unwrap_or(-l.effort_max_si),
                torque_max: l.effort_max_si,
            });
            for s in &j.shapes {
                geometry.push(LinkGeometry { link: i + 1, offset: s.origin.to_iso(), shape: s.shape.to_shape() });
            }
            prev_post = post;
        }
        let limits = Limits::new(limits).map_err(|e| {
            let name = self.joints.get(e.joint).map(|j| j.name.as_str()).unwrap_or("?");
            ModelError::invalid(format!("joint {} ({name})", e.joint + 1), e.to_string())
        })?;
        let g = self.gravity_si;
        let chain = Chain {
            name: self.name.clone(),
            base: self.base.to_iso(),
            elements,
            flange: prev_post,
            tool: self.tool.to_iso(),
            gravity: Vector3::new(g[0], g[1], g[2]),
            limits,
            geometry,
            visuals: Vec::new(),
            warnings: Vec::new(),
        };
        chain.validate()?;
        Ok(chain)
    }
}

/// Shapes of a chain as file shapes for `link` (meshes are skipped).
pub fn shapes_of(geometry: &[LinkGeometry], link: usize) -> Vec<PlacedShape> {
    geometry
        .iter()
        .filter(|g| g.link == link)
        .filter_map(|g| {
            Some(PlacedShape {
                origin: PoseMmDeg::from_iso(&g.offset),
                shape: ShapeMm::from_shape(&g.shape)?,
            })
        })
        .collect()
}
