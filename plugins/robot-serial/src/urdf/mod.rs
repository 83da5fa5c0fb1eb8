//! URDF import (via `urdf-rs`) and export.
//!
//! Import rules:
//! - The planned chain runs from the root link to the tip link:
//!   [`UrdfOptions::tip`], else the end of the one branch of the tree that
//!   holds movable joints (a serial arm), else an error listing the leaves.
//!   Movable joints are `revolute`, `continuous` (range ±[`tree::CONTINUOUS_RANGE`])
//!   and `prismatic`; `fixed` joints are merged into their movable ancestor
//!   (inertia by the parallel-axis theorem, shapes re-based). Every movable
//!   joint off the chain (the Panda's fingers) is held at its locked value
//!   ([`UrdfOptions::locks`], default 0 clamped into its range; a `<mimic>`
//!   joint follows its master) and its body's mass counts as part of the
//!   body it hangs from. A lock on a chain joint takes it out of the chain.
//!   `floating` and `planar` joints are errors naming the joint.
//! - `<limit lower upper effort velocity>` are the joint limits (effort
//!   symmetric); `<dynamics damping friction>` are viscous and Coulomb friction:
//!   τ gains `damping·q̇ + friction·sgn(q̇)`.
//! - Each reported link frame is the child link of its movable joint. With
//!   a tip, the flange is the tip link and the tool the identity; without
//!   one, the flange is a link named `flange` or `tool0` in the last body's
//!   fixed subtree (else the last body frame), the tool a link named `tcp`
//!   below it (else identity).
//! - Shapes: collision checks use a link's `<collision>` elements (its
//!   `<visual>` ones if it has none), the editor draws its `<visual>` ones
//!   (else the collision ones). Boxes, cylinders, spheres, capsules and
//!   meshes (`scale` applied). A visual mesh that is missing or unreadable is
//!   a warning ([`Chain::warnings`]) and a placeholder sphere; a collision
//!   mesh must load, and no mesh ever enters kinematics or dynamics.
//! - Mesh paths: `package://NAME/…` is resolved as ROS does (explicit map,
//!   the URDF's own package, `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH`, then
//!   the robot folder: see [`crate::packages`]); relative, `file://` and
//!   absolute paths must lie inside the robot folder (the URDF's folder).
//!   Paths whose normalised or canonical form leaves their root (`..`,
//!   symlinks) are rejected with [`ModelError::PathEscapes`]. STL, COLLADA
//!   and OBJ meshes are read (see [`crate::mesh`]).

mod export;
pub mod tree;

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rpar_sdk::robot::{LinkGeometry, LinkShape};
use rpar_sdk::{Friction, JointLimit, Limits};

pub use export::to_urdf;

use crate::chain::{BodyInertia, Chain, Element, JointKind};
use crate::error::ModelError;
use crate::mesh::read_mesh;
use crate::packages::PackageResolver;
use tree::{Tree, is_movable, joint_range};

/// What a URDF alone does not say about the chain to plan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UrdfOptions {
    /// Explicit ROS packages `(NAME, folder)`, looked up before the environment.
    pub packages: Vec<(String, PathBuf)>,
    /// The link the planned chain ends at (the end-effector frame).
    pub tip: Option<String>,
    /// Joints held at a value instead of planned `(joint, rad or m)`.
    pub locks: Vec<(String, f64)>,
}

impl UrdfOptions {
    /// Reads the provider options `packages` (`NAME=DIR;…`), `tip` (a link)
    /// and `lock` (`JOINT=VALUE;…`); `get` looks an option up.
    pub fn from_options<'a>(get: impl Fn(&str) -> Option<&'a str>) -> Result<Self, String> {
        let packages = crate::packages::parse_package_map(get("packages").unwrap_or(""))?;
        let tip = get("tip").map(str::trim).filter(|t| !t.is_empty()).map(str::to_owned);
        let locks = parse_locks(get("lock").unwrap_or(""))?;
        Ok(Self { packages, tip, locks })
    }
}

/// Parses `JOINT=VALUE[;JOINT=VALUE…]` (also `,`-separated), as `--lock` and the `lock` option take it.
pub fn parse_locks(text: &str) -> Result<Vec<(String, f64)>, String> {
    text.split([';', ','])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|item| {
            let parsed = item.split_once('=').and_then(|(j, v)| Some((j.trim(), v.trim().parse::<f64>().ok()?)));
            match parsed {
                Some((j, v)) if !j.is_empty() && v.is_finite() => Ok((j.to_owned(), v)),
                _ => Err(format!("lock {item:?}: expected JOINT=VALUE with a finite number (rad or m)")),
            }
        })
        .collect()
}

/// Loads a URDF file; meshes are resolved from its folder and the ROS
/// package environment (see [`crate::packages`]).
pub fn load_urdf_file(path: &Path) -> Result<Chain, ModelError> {
    load_urdf_file_with(path, &UrdfOptions::default())
}

/// [`load_urdf_file`] with packages, tip and locks.
pub fn load_urdf_file_with(path: &Path, options: &UrdfOptions) -> Result<Chain, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
    let root = path.parent().map(Path::to_owned).unwrap_or_else(|| PathBuf::from("."));
    let resolver = PackageResolver::new(&root, options.packages.clone());
    parse_urdf_with(&text, &path.display().to_string(), Some(&resolver), options)
}

/// Parses URDF text. `root` is the robot folder for meshes (no package
/// environment); `None` rejects every mesh (for strings without a folder).
pub fn parse_urdf(text: &str, file: &str, root: Option<&Path>) -> Result<Chain, ModelError> {
    let resolver = root.map(PackageResolver::folder_only);
    parse_urdf_with(text, file, resolver.as_ref(), &UrdfOptions::default())
}

/// Parses URDF text, resolving meshes with `resolver` (`None`: every mesh is
/// an error); `options.packages` is not read here (it belongs to the resolver).
pub fn parse_urdf_with(text: &str, file: &str, resolver: Option<&PackageResolver>, options: &UrdfOptions) -> Result<Chain, ModelError> {
    // urdf-rs and its XML readers are third-party: never let a panic escape.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    let robot = match parsed {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(ModelError::UrdfSyntax { file: file.to_owned(), message: e.to_string() }),
        Err(_) => return Err(ModelError::UrdfSyntax { file: file.to_owned(), message: "the XML reader panicked on this input".into() }),
    };
    Builder { file, resolver, robot: &robot, options }.build()
}

struct Builder<'a> {
    file: &'a str,
    resolver: Option<&'a PackageResolver>,
    robot: &'a urdf_rs::Robot,
    options: &'a UrdfOptions,
}

fn pose_iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, w] = p.rpy.0;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, w))
}

/// The motion of a movable URDF joint held at `value`.
fn held_motion(j: &urdf_rs::Joint, value: f64) -> Result<Isometry3<f64>, String> {
    let a = Vector3::from(j.axis.xyz.0);
    if !(a.iter().all(|v| v.is_finite()) && a.norm() > 1e-12) {
        return Err("<axis xyz> must be a non-zero finite vector".into());
    }
    let axis = Unit::new_normalize(a);
    Ok(if j.joint_type == urdf_rs::JointType::Prismatic {
        Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
    } else {
        Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, value))
    })
}

impl Builder<'_> {
    fn err(&self, element: impl Into<String>, message: impl Into<String>) -> ModelError {
        ModelError::Urdf { file: self.file.to_owned(), element: element.into(), message: message.into() }
    }

    /// The movable joints of the planned chain, root first.
    fn planned_path<'t>(&self, tree: &Tree<'t>) -> Result<Vec<&'t urdf_rs::Joint>, ModelError> {
        let tree_err = |(e, m): (String, String)| self.err(e, m);
        let tip = match &self.options.tip {
            Some(tip) => tip.clone(),
            None => match tree.movable_ends().as_slice() {
                [] => return Err(self.err("robot", "robot has no movable joint")),
                [end] => (*end).to_owned(),
                ends => {
                    return Err(self.err(
                        "robot",
                        format!(
                            "the tree has {} branches with movable joints (ending at {}); choose the planned chain's tip link (`tip` option, --tip LINK); leaves: {}",
                            ends.len(),
                            ends.join(", "),
                            tree.leaves().join(", ")
                        ),
                    ));
                }
            },
        };
        let path = tree.path_to(&tip).map_err(tree_err)?;
        let locked: HashSet<&str> = self.options.locks.iter().map(|(j, _)| j.as_str()).collect();
        Ok(path.into_iter().filter(|j| is_movable(j) && !locked.contains(j.name.as_str())).collect())
    }

    fn build(&self) -> Result<Chain, ModelError> {
        let r = self.robot;
        let tree = Tree::new(r).map_err(|(e, m)| self.err(e, m))?;
        let planned = self.planned_path(&tree)?;
        let planned_names: HashSet<&str> = planned.iter().map(|j| j.name.as_str()).collect();
        let held = tree.held_values(&planned_names, &self.options.locks).map_err(|(e, m)| self.err(e, m))?;
        let tip = self.options.tip.as_deref();

        let mut elements: Vec<Element> = Vec::new();
        let mut limits = Vec::new();
        let mut geometry = Shapes::default();
        let mut base = Isometry3::identity();
        let mut body_root: &str = tree.root;
        let mut body = 0usize;
        let mut flange = Isometry3::identity();
        let mut tool = Isometry3::identity();
        loop {
            // One body: every link reached from `body_root` through fixed and
            // held joints, with T_body_link; stops at the next planned joint.
            let mut inertia = BodyInertia::zero();
            let mut next: Option<(&urdf_rs::Joint, Isometry3<f64>)> = None;
            let mut stack = vec![(body_root, Isometry3::identity())];
            let mut flange_here = None;
            let mut tcp_here = None;
            while let Some((name, t)) = stack.pop() {
                let link = tree.links[name];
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
                match (tip, name) {
                    (Some(tip), n) if n == tip => flange_here = Some(t),
                    (None, "flange" | "tool0") => flange_here = Some(t),
                    (None, "tcp") => tcp_here = Some(t),
                    _ => {}
                }
                for j in tree.children.get(name).map(Vec::as_slice).unwrap_or(&[]) {
                    let jt = t * pose_iso(&j.origin);
                    let loc = || format!("joint {:?}", j.name);
                    if planned_names.contains(j.name.as_str()) {
                        next = Some((j, jt));
                    } else if j.joint_type == urdf_rs::JointType::Fixed {
                        stack.push((j.child.link.as_str(), jt));
                    } else if is_movable(j) {
                        let motion = held_motion(j, held[j.name.as_str()]).map_err(|m| self.err(loc(), m))?;
                        stack.push((j.child.link.as_str(), jt * motion));
                    } else {
                        return Err(self.err(loc(), format!("joint type {:?} is not supported (revolute, continuous, prismatic, fixed)", j.joint_type)));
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
            limits.push(JointLimit::symmetric(joint_range(j), j.limit.velocity, j.limit.effort));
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
            geometry: geometry.collision,
            visuals: geometry.visual,
            warnings: geometry.warnings,
        };
        chain.validate().map_err(|e| self.err("robot", e.to_string()))?;
        Ok(chain)
    }

    /// The collision shapes (`<collision>`, else `<visual>`) and the display
    /// shapes (`<visual>`, else `<collision>`) of `link`, on body `body` at
    /// `T_body_link = t`. A visual mesh that is missing or unreadable is a
    /// warning and a placeholder sphere; a collision mesh is never guessed.
    fn shapes(&self, link: &urdf_rs::Link, body: usize, t: &Isometry3<f64>, out: &mut Shapes) -> Result<(), ModelError> {
        let collisions: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = link.collision.iter().map(|c| (&c.origin, &c.geometry)).collect();
        let visuals: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = link.visual.iter().map(|v| (&v.origin, &v.geometry)).collect();
        let first_collision = out.collision.len();
        for (origin, g) in if collisions.is_empty() { &visuals } else { &collisions } {
            let shape = self.shape(&link.name, g)?;
            out.collision.push(LinkGeometry { link: body, offset: t * pose_iso(origin), shape });
        }
        if visuals.is_empty() {
            let copies: Vec<LinkGeometry> = out.collision[first_collision..].to_vec();
            out.visual.extend(copies);
            return Ok(());
        }
        for (origin, g) in visuals {
            let shape = match self.shape(&link.name, g) {
                Ok(shape) => shape,
                Err(e @ (ModelError::Io { .. } | ModelError::Mesh { .. } | ModelError::Stl { .. } | ModelError::UnresolvedPackage { .. })) => {
                    out.warnings.push(format!("link {:?}: visual mesh not drawn ({e}); a placeholder sphere stands in", link.name));
                    LinkShape::Sphere { radius: PLACEHOLDER_RADIUS }
                }
                Err(e) => return Err(e),
            };
            out.visual.push(LinkGeometry { link: body, offset: t * pose_iso(origin), shape });
        }
        Ok(())
    }

    fn shape(&self, link: &str, g: &urdf_rs::Geometry) -> Result<LinkShape, ModelError> {
        let loc = || format!("link {link:?}");
        let positive = |v: f64| v.is_finite() && v > 0.0;
        Ok(match g {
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
                let s = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                if !s.iter().all(|v| v.is_finite()) {
                    return Err(self.err(loc(), "mesh scale is not finite"));
                }
                let resolver = self.resolver.ok_or_else(|| self.err(loc(), format!("mesh {filename:?} cannot be resolved without a robot folder")))?;
                let path = resolver.resolve(filename)?;
                let mesh = read_mesh(&path)?;
                LinkShape::Mesh {
                    vertices: mesh.vertices.iter().map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]).collect(),
                    triangles: mesh.triangles,
                }
            }
        })
    }
}

/// Radius of the sphere drawn for a visual mesh that could not be read (m).
pub const PLACEHOLDER_RADIUS: f64 = 0.03;

/// The shapes a URDF import collects.
#[derive(Default)]
struct Shapes {
    collision: Vec<LinkGeometry>,
    visual: Vec<LinkGeometry>,
    warnings: Vec<String>,
}

/// Resolves a URDF mesh `filename` inside the robot folder `root`, without
/// the ROS package environment (see [`PackageResolver::folder_only`]).
pub fn resolve_mesh_path(filename: &str, root: &Path) -> Result<PathBuf, ModelError> {
    PackageResolver::folder_only(root).resolve(filename)
}

