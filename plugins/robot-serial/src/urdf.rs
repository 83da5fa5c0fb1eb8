//! URDF import (via `urdf-rs`) and export for serial chains.
//!
//! Import rules:
//! - The tree must be a chain of movable joints: `revolute`, `continuous`
//!   (range ±π) or `prismatic`; `fixed` joints are merged into their movable
//!   ancestor (inertia by the parallel-axis theorem, shapes re-based).
//!   `floating`, `planar`, `spherical`, or two movable joints below one body
//!   are errors naming the joint or link.
//! - `<limit lower upper effort velocity>` are the joint limits (effort
//!   symmetric); `<dynamics damping friction>` are viscous and Coulomb friction:
//!   τ gains `damping·q̇ + friction·sgn(q̇)`.
//! - Each reported link frame is the child link of its movable joint; the
//!   flange is a link named `flange` or `tool0` in the last body's fixed
//!   subtree (else the last body frame), the tool is a link named `tcp`
//!   below it (else identity).
//! - Shapes: `<collision>` elements of a link, or its `<visual>` ones if it
//!   has none. Boxes, cylinders, spheres, capsules and STL meshes (binary or
//!   ASCII, `scale` applied).
//! - Mesh paths: `package://NAME/…` is resolved as ROS does (explicit map,
//!   the URDF's own package, `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH`, then
//!   the robot folder: see [`crate::packages`]); relative, `file://` and
//!   absolute paths must lie inside the robot folder (the URDF's folder).
//!   Paths whose normalised or canonical form leaves their root (`..`,
//!   symlinks) are rejected with [`ModelError::PathEscapes`]. STL, COLLADA
//!   and OBJ meshes are read (see [`crate::mesh`]).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rpar_sdk::robot::{LinkGeometry, LinkShape};
use rpar_sdk::{Friction, JointLimit, Limits};

use crate::chain::{BodyInertia, Chain, Element, JointKind};
use crate::error::ModelError;
use crate::mesh::read_mesh;
use crate::packages::PackageResolver;

/// Loads a URDF file; meshes are resolved from its folder and the ROS
/// package environment (see [`crate::packages`]).
pub fn load_urdf_file(path: &Path) -> Result<Chain, ModelError> {
    load_urdf_file_with(path, Vec::new())
}

/// [`load_urdf_file`] with explicit packages (`NAME`, folder) looked up first.
pub fn load_urdf_file_with(path: &Path, packages: Vec<(String, PathBuf)>) -> Result<Chain, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
    let root = path.parent().map(Path::to_owned).unwrap_or_else(|| PathBuf::from("."));
    let resolver = PackageResolver::new(&root, packages);
    parse_urdf_with(&text, &path.display().to_string(), Some(&resolver))
}

/// Parses URDF text. `root` is the robot folder for meshes (no package
/// environment); `None` rejects every mesh (for strings without a folder).
pub fn parse_urdf(text: &str, file: &str, root: Option<&Path>) -> Result<Chain, ModelError> {
    let resolver = root.map(PackageResolver::folder_only);
    parse_urdf_with(text, file, resolver.as_ref())
}

/// Parses URDF text, resolving meshes with `resolver` (`None`: every mesh is an error).
pub fn parse_urdf_with(text: &str, file: &str, resolver: Option<&PackageResolver>) -> Result<Chain, ModelError> {
    // urdf-rs and its XML readers are third-party: never let a panic escape.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    let robot = match parsed {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(ModelError::UrdfSyntax { file: file.to_owned(), message: e.to_string() }),
        Err(_) => return Err(ModelError::UrdfSyntax { file: file.to_owned(), message: "the XML reader panicked on this input".into() }),
    };
    Builder { file, resolver, robot: &robot }.build()
}

struct Builder<'a> {
    file: &'a str,
    resolver: Option<&'a PackageResolver>,
    robot: &'a urdf_rs::Robot,
}

fn pose_iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, w] = p.rpy.0;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, w))
}

impl Builder<'_> {
    fn err(&self, element: impl Into<String>, message: impl Into<String>) -> ModelError {
        ModelError::Urdf { file: self.file.to_owned(), element: element.into(), message: message.into() }
    }

    fn build(&self) -> Result<Chain, ModelError> {
        let r = self.robot;
        let links: HashMap<&str, &urdf_rs::Link> = r.links.iter().map(|l| (l.name.as_str(), l)).collect();
        if links.len() != r.links.len() {
            return Err(self.err("robot", "two links have the same name"));
        }
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        let mut is_child: HashMap<&str, &str> = HashMap::new();
        for j in &r.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(self.err(format!("joint {:?}", j.name), format!("names unknown link {l:?}")));
                }
            }
            if let Some(prev) = is_child.insert(j.child.link.as_str(), j.name.as_str()) {
                return Err(self.err(format!("link {:?}", j.child.link), format!("is the child of both {prev:?} and {:?}", j.name)));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> = r.links.iter().map(|l| l.name.as_str()).filter(|n| !is_child.contains_key(n)).collect();
        let [root] = roots.as_slice() else {
            return Err(self.err("robot", format!("expected one root link, found {}: {roots:?}", roots.len())));
        };

        let mut elements: Vec<Element> = Vec::new();
        let mut limits = Vec::new();
        let mut geometry = Vec::new();
        let mut base = Isometry3::identity();
        // Walk body by body: (body index, link name, T_body_link).
        let mut body_root: &str = root;
        let mut body = 0usize;
        let mut flange = Isometry3::identity();
        let mut tool = Isometry3::identity();
        loop {
            let mut inertia = BodyInertia::zero();
            let mut next: Option<(&urdf_rs::Joint, Isometry3<f64>)> = None;
            let mut stack = vec![(body_root, Isometry3::identity())];
            let mut flange_here = None;
            let mut tcp_here = None;
            let mut guard = 0usize;
            while let Some((name, t)) = stack.pop() {
                guard += 1;
                if guard > r.links.len() + 1 {
                    return Err(self.err("robot", "the kinematic tree has a cycle"));
                }
                let link = links[name];
                let i = &link.inertial;
                let [ixx, ixy, ixz, iyy, iyz, izz] = [i.inertia.ixx, i.inertia.ixy, i.inertia.ixz, i.inertia.iyy, i.inertia.iyz, i.inertia.izz];
                let local = BodyInertia {
                    mass: i.mass.value,
                    com: Vector3::zeros(),
                    inertia: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
                };
                let local = local.transformed(&(t * pose_iso(&i.origin)));
                local.validate(&format!("link {name:?} <inertial>")).map_err(|e| self.err(format!("link {name:?}"), e.to_string()))?;
                inertia = inertia.merged(&local);
                self.shapes(link, body, &t, &mut geometry)?;
                match name {
                    "flange" | "tool0" => flange_here = Some(t),
                    "tcp" => tcp_here = Some(t),
                    _ => {}
                }
                for j in children.get(name).map(Vec::as_slice).unwrap_or(&[]) {
                    let jt = t * pose_iso(&j.origin);
                    match j.joint_type {
                        urdf_rs::JointType::Fixed => stack.push((j.child.link.as_str(), jt)),
                        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => {
                            if let Some((other, _)) = next {
                                return Err(self.err(
                                    format!("joint {:?}", j.name),
                                    format!("the chain branches: joint {:?} also moves a child of the same body (only serial chains are supported)", other.name),
                                ));
                            }
                            next = Some((j, jt));
                        }
                        ref other => {
                            return Err(self.err(format!("joint {:?}", j.name), format!("joint type {other:?} is not supported (revolute, continuous, prismatic, fixed)")));
                        }
                    }
                }
            }
            if body > 0
                && let Some(e) = elements.last_mut()
            {
                e.inertia = inertia;
            }
            let Some((j, jt)) = next else {
                if let Some(f) = flange_here {
                    flange = f;
                    if let Some(t) = tcp_here {
                        tool = f.inverse() * t;
                    }
                } else if let Some(t) = tcp_here {
                    tool = t;
                }
                break;
            };
            let loc = format!("joint {:?}", j.name);
            let a = Vector3::from(j.axis.xyz.0);
            if !(a.iter().all(|v| v.is_finite()) && a.norm() > 1e-12) {
                return Err(self.err(loc, "<axis xyz> must be a non-zero finite vector"));
            }
            let kind = if j.joint_type == urdf_rs::JointType::Prismatic { JointKind::Prismatic } else { JointKind::Revolute };
            let (lo, hi) = if j.joint_type == urdf_rs::JointType::Continuous {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            limits.push(JointLimit::symmetric((lo, hi), j.limit.velocity, j.limit.effort));
            let friction = j.dynamics.as_ref().map(|d| Friction { coulomb: d.friction, viscous: d.damping }).unwrap_or_default();
            let origin = if body == 0 {
                base = jt;
                Isometry3::identity()
            } else {
                jt
            };
            elements.push(Element {
                name: j.name.clone(),
                kind,
                origin,
                axis: Unit::new_normalize(a),
                offset: 0.0,
                link_offset: Isometry3::identity(),
                inertia: BodyInertia::zero(),
                rotor_inertia: 0.0,
                friction,
            });
            body += 1;
            body_root = j.child.link.as_str();
        }
        let limits = Limits::new(limits).map_err(|e| {
            let name = elements.get(e.joint).map(|x| x.name.clone()).unwrap_or_default();
            self.err(format!("joint {name:?} <limit>"), e.to_string())
        })?;
        let chain = Chain {
            name: self.robot.name.clone(),
            base,
            elements,
            flange,
            tool,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            limits,
            geometry,
        };
        chain.validate().map_err(|e| self.err("robot", e.to_string()))?;
        Ok(chain)
    }

    fn shapes(&self, link: &urdf_rs::Link, body: usize, t: &Isometry3<f64>, out: &mut Vec<LinkGeometry>) -> Result<(), ModelError> {
        let items: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = if link.collision.is_empty() {
            link.visual.iter().map(|v| (&v.origin, &v.geometry)).collect()
        } else {
            link.collision.iter().map(|c| (&c.origin, &c.geometry)).collect()
        };
        let loc = || format!("link {:?}", link.name);
        for (origin, g) in items {
            let positive = |v: f64| v.is_finite() && v > 0.0;
            let shape = match g {
                urdf_rs::Geometry::Box { size } => {
                    if !size.0.iter().all(|v| positive(*v)) {
                        return Err(self.err(loc(), "<box size> must be positive"));
                    }
                    LinkShape::Cuboid { half_extents: Vector3::from(size.0) * 0.5 }
                }
                urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
                    if !(positive(*radius) && positive(*length)) {
                        return Err(self.err(loc(), "cylinder/capsule radius and length must be positive"));
                    }
                    if matches!(g, urdf_rs::Geometry::Cylinder { .. }) {
                        LinkShape::Cylinder { radius: *radius, half_height: length * 0.5 }
                    } else {
                        LinkShape::Capsule { radius: *radius, half_height: length * 0.5 }
                    }
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    if !positive(*radius) {
                        return Err(self.err(loc(), "sphere radius must be positive"));
                    }
                    LinkShape::Sphere { radius: *radius }
                }
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let resolver = self.resolver.ok_or_else(|| self.err(loc(), format!("mesh {filename:?} cannot be resolved without a robot folder")))?;
                    let path = resolver.resolve(filename)?;
                    let mesh = read_mesh(&path)?;
                    let s = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                    if !s.iter().all(|v| v.is_finite()) {
                        return Err(self.err(loc(), "mesh scale is not finite"));
                    }
                    LinkShape::Mesh {
                        vertices: mesh.vertices.iter().map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]).collect(),
                        triangles: mesh.triangles,
                    }
                }
            };
            out.push(LinkGeometry { link: body, offset: t * pose_iso(origin), shape });
        }
        Ok(())
    }
}

/// Resolves a URDF mesh `filename` inside the robot folder `root`, without
/// the ROS package environment (see [`PackageResolver::folder_only`]).
pub fn resolve_mesh_path(filename: &str, root: &Path) -> Result<PathBuf, ModelError> {
    PackageResolver::folder_only(root).resolve(filename)
}

/// Shortest round-trip text of an f64, with an exponent for tiny/huge values.
struct F(f64);

impl std::fmt::Display for F {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn origin_xml(iso: &Isometry3<f64>) -> String {
    let t = iso.translation.vector;
    let (r, p, y) = iso.rotation.euler_angles();
    format!("<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>", F(t.x), F(t.y), F(t.z), F(r), F(p), F(y))
}

fn shape_xml(s: &LinkShape) -> Option<String> {
    Some(match s {
        LinkShape::Cuboid { half_extents: h } => format!("<box size=\"{} {} {}\"/>", F(2.0 * h.x), F(2.0 * h.y), F(2.0 * h.z)),
        LinkShape::Cylinder { radius, half_height } => format!("<cylinder radius=\"{}\" length=\"{}\"/>", F(*radius), F(2.0 * half_height)),
        LinkShape::Capsule { radius, half_height } => format!("<capsule radius=\"{}\" length=\"{}\"/>", F(*radius), F(2.0 * half_height)),
        LinkShape::Sphere { radius } => format!("<sphere radius=\"{}\"/>", F(*radius)),
        LinkShape::Mesh { .. } => return None,
    })
}

/// Writes `chain` as URDF: `base_link`, one `link{i}` per body (frame = the
/// joint frame `J_i`, so a D-H link frame is `link{i}` · `Tz(d)Tx(a)Rx(α)`),
/// then fixed `flange` and `tcp` links. Joint offsets are folded into the
/// joint origins. Not representable in URDF, and noted in XML comments:
/// rotor inertia, asymmetric torque limits (the larger magnitude is written),
/// triangle-mesh shapes without a file.
pub fn to_urdf(chain: &Chain) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<!-- generated by rpar-robot-serial {} -->", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(&chain.name));
    let link_shapes = |s: &mut String, link: usize, to_body: &Isometry3<f64>| {
        for g in chain.geometry.iter().filter(|g| g.link == link) {
            match shape_xml(&g.shape) {
                Some(x) => {
                    let o = origin_xml(&(to_body * g.offset));
                    let _ = writeln!(s, "    <visual>{o}<geometry>{x}</geometry></visual>");
                    let _ = writeln!(s, "    <collision>{o}<geometry>{x}</geometry></collision>");
                }
                None => {
                    let _ = writeln!(s, "    <!-- a triangle-mesh shape is not exported (no file) -->");
                }
            }
        }
    };
    let _ = writeln!(s, "  <link name=\"base_link\">");
    link_shapes(&mut s, 0, &Isometry3::identity());
    let _ = writeln!(s, "  </link>");
    let n = chain.dof();
    for (i, e) in chain.elements.iter().enumerate() {
        let parent = if i == 0 { "base_link".to_owned() } else { format!("link{i}") };
        let pre = if i == 0 { chain.base * e.origin } else { e.origin };
        let folded = pre * crate::kinematics::motion(e, 0.0);
        let kind = match e.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let l = chain.limits.joints()[i];
        let a = e.axis;
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"{kind}\">", xml_escape(&e.name));
        let _ = writeln!(s, "    <parent link=\"{parent}\"/>\n    <child link=\"link{}\"/>", i + 1);
        let _ = writeln!(s, "    {}", origin_xml(&folded));
        let _ = writeln!(s, "    <axis xyz=\"{} {} {}\"/>", F(a.x), F(a.y), F(a.z));
        let effort = l.torque_max.max(-l.torque_min);
        if l.torque_max != -l.torque_min {
            let _ = writeln!(s, "    <!-- asymmetric effort limits [{}, {}] written as ±{effort} -->", l.torque_min, l.torque_max);
        }
        let _ = writeln!(s, "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>", F(l.position_min), F(l.position_max), F(effort), F(l.velocity_max));
        let _ = writeln!(s, "    <dynamics damping=\"{}\" friction=\"{}\"/>", F(e.friction.viscous), F(e.friction.coulomb));
        if e.rotor_inertia != 0.0 {
            let _ = writeln!(s, "    <!-- rotor inertia I_m r^2 = {} kg m^2 is not representable in URDF -->", e.rotor_inertia);
        }
        let _ = writeln!(s, "  </joint>");
        let b = &e.inertia;
        let ii = &b.inertia;
        let _ = writeln!(s, "  <link name=\"link{}\">", i + 1);
        let _ = writeln!(
            s,
            "    <inertial><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><mass value=\"{}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial>",
            F(b.com.x), F(b.com.y), F(b.com.z), F(b.mass), F(ii[(0, 0)]), F(ii[(0, 1)]), F(ii[(0, 2)]), F(ii[(1, 1)]), F(ii[(1, 2)]), F(ii[(2, 2)])
        );
        link_shapes(&mut s, i + 1, &e.link_offset);
        let _ = writeln!(s, "  </link>");
    }
    let _ = writeln!(s, "  <joint name=\"flange_joint\" type=\"fixed\">\n    <parent link=\"link{n}\"/>\n    <child link=\"flange\"/>\n    {}\n  </joint>", origin_xml(&chain.flange));
    let _ = writeln!(s, "  <link name=\"flange\"/>");
    let _ = writeln!(s, "  <joint name=\"tcp_joint\" type=\"fixed\">\n    <parent link=\"flange\"/>\n    <child link=\"tcp\"/>\n    {}\n  </joint>", origin_xml(&chain.tool));
    let _ = writeln!(s, "  <link name=\"tcp\"/>");
    let _ = writeln!(s, "</robot>");
    s
}
