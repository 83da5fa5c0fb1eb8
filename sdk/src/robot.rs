//! The [`RobotModel`] plugin kind: kinematics, dynamics and geometry of a robot.

use nalgebra::{DMatrix, Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::ControllerGains;
use crate::error::{IkError, RobotError};
use crate::reach::ToolReach;
use crate::robot_edit::RobotParameters;
use crate::export::Exporter;
use crate::frame::Pose;
use crate::joint::{JointVector, check_joint_len, check_joint_slice};
use crate::limits::Limits;

/// The fan-shaped region a TCP reaches at one height (§3.3.5, Fig. 3.7):
/// radii from the base axis and the base joint's angular range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkspaceFan {
    /// Height in B (m).
    pub z: f64,
    /// Smallest horizontal distance from the base axis (m).
    pub r_min: f64,
    /// Largest (m).
    pub r_max: f64,
    /// Lower end of the angular range (rad, about z of B).
    pub angle_min: f64,
    /// Upper end (rad).
    pub angle_max: f64,
}

/// Which terms an inverse-dynamics evaluation includes, so that the mass
/// matrix, the bias terms and the path coefficients of the optimiser can all
/// be read off the same recursive Newton–Euler pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DynamicsTerms {
    /// Include gravity.
    pub gravity: bool,
    /// Include joint friction (Coulomb with sgn(0) = 0, and viscous).
    pub friction: bool,
}

impl DynamicsTerms {
    /// Every term: the torque a real actuator must produce.
    pub const ALL: Self = Self {
        gravity: true,
        friction: true,
    };
    /// Inertial terms only (M q̈ + C q̇).
    pub const INERTIAL: Self = Self {
        gravity: false,
        friction: false,
    };
}

/// Friction of one joint: τ_f = coulomb·sgn(q̇) + viscous·q̇ (sgn(0) = 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Friction {
    /// Coulomb friction (N·m).
    pub coulomb: f64,
    /// Viscous coefficient (N·m·s/rad).
    pub viscous: f64,
}

impl Friction {
    /// The friction torque at joint velocity `qd`.
    pub fn torque(&self, qd: f64) -> f64 {
        self.coulomb * sgn(qd) + self.viscous * qd
    }
}

/// sgn with sgn(0) = 0, as the thesis' friction model requires.
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Poses of every frame of the robot for one configuration, in the base frame B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkPoses {
    /// `T_B_Li` for links 1..=dof (index 0 is link 1).
    pub links: Vec<Isometry3<f64>>,
    /// `T_B_F`, the flange.
    pub flange: Isometry3<f64>,
    /// `T_B_E`, the end-effector (flange · tool transform).
    pub end_effector: Isometry3<f64>,
}

/// The geometry of one link, in its own frame, for collision checks and drawing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LinkShape {
    /// A box with the given half-extents (m).
    Cuboid {
        /// Half-extents.
        half_extents: Vector3<f64>,
    },
    /// A cylinder along the local z-axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half of the height (m).
        half_height: f64,
    },
    /// A capsule along the local z-axis.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half of the distance between the sphere centres (m).
        half_height: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A triangle mesh.
    Mesh {
        /// Vertices (m).
        vertices: Vec<[f64; 3]>,
        /// Triangles as vertex indices.
        triangles: Vec<[u32; 3]>,
    },
}

/// One shape attached to a link (index 0 is the base, i the i-th link).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkGeometry {
    /// 0 for the base, i for link i.
    pub link: usize,
    /// Pose of the shape in the link frame.
    pub offset: Isometry3<f64>,
    /// The shape.
    pub shape: LinkShape,
}

/// The coefficients of the robot's dynamics along a path q(s) at one sample
/// (eq. 4.15–4.18): with b = ṡ² and a = s̈,
/// `τ = m·a + c·b + g + v·√b` where
/// `m = M(q) q'`, `c = M(q) q'' + C(q, q') q'`, `g = F_c sgn(q') + G(q)`, and
/// `v = F_v q'` (viscous friction; zero when the model has none).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct PathDynamics {
    /// m(s).
    pub m: JointVector,
    /// c(s).
    pub c: JointVector,
    /// g(s).
    pub g: JointVector,
    /// v(s).
    pub v: JointVector,
}

/// One joint of a [`RobotDescription`] (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDescription {
    /// Joint name.
    pub name: String,
    /// `revolute`, `prismatic`, or `unknown` when the model does not say.
    pub kind: String,
    /// Position range (rad or m).
    pub range: [f64; 2],
    /// Velocity bound.
    pub velocity_max: f64,
    /// Torque (force) bounds `[min, max]`.
    pub torque: [f64; 2],
    /// Coulomb friction.
    pub coulomb: f64,
    /// Viscous friction.
    pub viscous: f64,
    /// Reflected rotor inertia `I_m r²` (0 when unknown).
    pub rotor_inertia: f64,
    /// Mass of the link this joint moves (kg), when known.
    pub link_mass: Option<f64>,
}

/// What a robot model says about itself: `rpar robot info` prints it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotDescription {
    /// Model name.
    pub name: String,
    /// Where the model comes from (`dh` for a robot.ron, `urdf`, `code`, …).
    pub source: String,
    /// The file, if any.
    pub file: Option<std::path::PathBuf>,
    /// Number of joints.
    pub dof: usize,
    /// Joints.
    pub joints: Vec<JointDescription>,
    /// Gravity in B (m/s²).
    pub gravity: [f64; 3],
    /// Closed-form IK available (else an iterative solver).
    pub analytic_ik: bool,
    /// `T_B_E` at the home configuration: translation (m), quaternion `[w, x, y, z]`.
    pub home_end_effector: ([f64; 3], [f64; 4]),
    /// Number of collision shapes.
    pub shapes: usize,
    /// Number of display shapes ([`RobotModel::visual_geometry`]).
    #[serde(default)]
    pub visual_shapes: usize,
    /// What loading the model noticed but got past (a missing visual mesh
    /// drawn as a placeholder, …), each naming the element concerned.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// A robot's kinematics, dynamics, limits and geometry.
///
/// Implementors provide [`rnea`](Self::rnea); mass matrix, forward dynamics
/// and the path coefficients have default implementations on top of it, which
/// a model overrides with faster ones (CRBA, ABA).
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::{Friction, IkError, JointVector, LinkPoses, RobotError};
/// use rpar_sdk::robot::LinkGeometry;
/// use nalgebra::{DMatrix, Isometry3, Vector3};
///
/// /// A point mass `m` on a vertical prismatic joint: τ = m (q̈ + g).
/// struct Lift { limits: Limits, friction: [Friction; 1] }
/// impl RobotModel for Lift {
///     fn name(&self) -> &str { "lift" }
///     fn dof(&self) -> usize { 1 }
///     fn limits(&self) -> &Limits { &self.limits }
///     fn friction(&self) -> &[Friction] { &self.friction }
///     fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
///         let p = Isometry3::translation(0.0, 0.0, q[0]);
///         Ok(LinkPoses { links: vec![p], flange: p, end_effector: p })
///     }
///     fn ik(&self, target: &Pose, _seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
///         Ok(vec![JointVector::from_vec(vec![target.translation().z])])
///     }
///     fn jacobian(&self, _q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
///         Ok(DMatrix::from_column_slice(6, 1, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
///     }
///     fn rnea(&self, _q: &[f64], _qd: &[f64], qdd: &[f64], terms: DynamicsTerms,
///             tau: &mut [f64]) -> Result<(), RobotError> {
///         tau[0] = 2.0 * (qdd[0] + if terms.gravity { 9.81 } else { 0.0 });
///         Ok(())
///     }
///     fn collision_geometry(&self) -> Vec<LinkGeometry> { Vec::new() }
/// }
///
/// let lift = Lift {
///     limits: Limits::new(vec![JointLimit::symmetric((0.0, 1.0), 1.0, 50.0)]).unwrap(),
///     friction: [Friction::default()],
/// };
/// let m = lift.mass_matrix(&[0.5]).unwrap();
/// assert!((m[(0, 0)] - 2.0).abs() < 1e-12);
/// let qdd = lift.forward_dynamics(&[0.5], &[0.0], &[2.0 * 9.81]).unwrap();
/// assert!(qdd[0].abs() < 1e-12); // holding against gravity
/// ```
pub trait RobotModel: Send + Sync {
    /// Human-readable model name.
    fn name(&self) -> &str;
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Joint limits.
    fn limits(&self) -> &Limits;
    /// Joint friction, one entry per joint.
    fn friction(&self) -> &[Friction];
    /// Gravity in the base frame (m/s²).
    fn gravity(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -9.81)
    }

    /// Forward kinematics: every link frame, the flange and the end-effector, in B.
    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError>;

    /// Inverse kinematics of the end-effector pose `T_B_E` (frame B required).
    /// Returns every solution inside the joint ranges, nearest to `seed` first.
    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError>;

    /// The first solution [`ik`](Self::ik) returns (the one nearest `seed`),
    /// `None` where it returns none: what IK along a path needs, one call per
    /// sample. Override it when the nearest solution is cheaper to find than
    /// all of them; it must return the same solution.
    fn ik_nearest(&self, target: &Pose, seed: &[f64]) -> Result<Option<JointVector>, IkError> {
        Ok(self.ik(target, seed)?.into_iter().next())
    }

    /// Geometric Jacobian of the end-effector in B: 6 × dof, rows (v; ω).
    fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError>;

    /// Recursive Newton–Euler inverse dynamics, writing τ(q, q̇, q̈) into `tau`
    /// with the selected terms.
    fn rnea(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        terms: DynamicsTerms,
        tau: &mut [f64],
    ) -> Result<(), RobotError>;

    /// Per-link collision shapes: what the collision checks use.
    fn collision_geometry(&self) -> Vec<LinkGeometry>;

    /// Per-link display shapes: what the editor draws (a URDF's `<visual>`
    /// elements). Default: the collision shapes.
    fn visual_geometry(&self) -> Vec<LinkGeometry> {
        self.collision_geometry()
    }

    /// Program exporters this robot provides (ACL, URScript, …).
    fn exporters(&self) -> Vec<Box<dyn Exporter>> {
        Vec::new()
    }

    /// The region the tool centre point reaches at height `z` of B
    /// (§3.3.5, Fig. 3.7), for the editor's workspace cue. Default: unknown.
    fn workspace_fan(&self, _z: f64) -> Option<WorkspaceFan> {
        None
    }

    /// Which tool orientations the arm reaches (§5.3.1). Default:
    /// [`ToolReach::Full`] (any orientation).
    fn tool_reach(&self) -> ToolReach {
        ToolReach::Full
    }

    /// The pose nearest to a desired end-effector pose `target` (`T_B_E`)
    /// that the arm's wrist can take: the §5.3.1 reduced-wrist mapping for a
    /// 5-DOF arm (position kept, tool axis projected onto the arm plane).
    /// Positions are not checked for reach here; IK does that. Default: the
    /// identity (a 6-DOF arm reaches every orientation).
    fn reachable_tool_pose(&self, target: &Isometry3<f64>) -> Result<Isometry3<f64>, IkError> {
        Ok(*target)
    }

    /// `T_F_E`: the tool transform from the flange to the tool tip. Default:
    /// read off [`fk`](Self::fk) at the home configuration.
    fn flange_to_tool(&self) -> Result<Isometry3<f64>, RobotError> {
        let fk = self.fk(&self.home())?;
        Ok(fk.flange.inverse() * fk.end_effector)
    }

    /// The length ν of the tool's swept segment for collision checks: from the
    /// tool tip (E) to the wrist centre (the origin of the second-to-last link
    /// frame), at the home configuration. Default: from [`fk`](Self::fk);
    /// `None` for a chain of fewer than two links or a zero length.
    fn tool_length(&self) -> Option<f64> {
        let fk = self.fk(&self.home()).ok()?;
        let n = fk.links.len();
        let wrist = fk.links.get(n.checked_sub(2)?)?;
        let d = (fk.end_effector.translation.vector - wrist.translation.vector).norm();
        (d.is_finite() && d > 1e-6).then_some(d)
    }

    /// The home configuration: zero clamped into every joint range.
    fn home(&self) -> Vec<f64> {
        self.limits().joints().iter().map(|l| 0f64.clamp(l.position_min, l.position_max)).collect()
    }

    /// The model's parameters for `rpar robot info` and the editor. Default:
    /// read off the trait (limits, friction, gravity, FK at home), joints
    /// named `joint 1` … of kind `unknown`.
    fn describe(&self) -> RobotDescription {
        let joints = self
            .limits()
            .joints()
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let f = self.friction().get(j).copied().unwrap_or_default();
                JointDescription {
                    name: format!("joint {}", j + 1),
                    kind: "unknown".into(),
                    range: [l.position_min, l.position_max],
                    velocity_max: l.velocity_max,
                    torque: [l.torque_min, l.torque_max],
                    coulomb: f.coulomb,
                    viscous: f.viscous,
                    rotor_inertia: 0.0,
                    link_mass: None,
                }
            })
            .collect();
        let home = self.fk(&self.home()).map(|f| f.end_effector).unwrap_or_else(|_| Isometry3::identity());
        let (t, q) = (home.translation.vector, home.rotation.quaternion());
        let g = self.gravity();
        RobotDescription {
            name: self.name().to_owned(),
            source: "code".into(),
            file: None,
            dof: self.dof(),
            joints,
            gravity: [g.x, g.y, g.z],
            analytic_ik: false,
            home_end_effector: ([t.x, t.y, t.z], [q.w, q.i, q.j, q.k]),
            shapes: self.collision_geometry().len(),
            visual_shapes: self.visual_geometry().len(),
            warnings: Vec::new(),
        }
    }

    /// The model's editable parameters (D-H table, masses, limits, …), for
    /// the editor's robot panel. Default: `None` (not editable; a host shows
    /// [`describe`](Self::describe)).
    fn parameters(&self) -> Option<RobotParameters> {
        None
    }

    /// A new model from edited [`parameters`](Self::parameters) (the same
    /// fields; more or fewer links when they are resizable). An invalid value
    /// is a [`RobotError::InvalidParameter`] naming the link and field; the
    /// present model is unchanged. Default: unsupported.
    fn with_parameters(&self, _parameters: &RobotParameters) -> Result<Box<dyn RobotModel>, RobotError> {
        Err(RobotError::Unsupported("editing its parameters"))
    }

    /// The description formats [`save_description`](Self::save_description)
    /// writes, as file extensions (`ron`, `urdf`, …). Default: none.
    fn description_formats(&self) -> Vec<&'static str> {
        Vec::new()
    }

    /// Writes the model's description to `path`, in the format its extension
    /// names (one of [`description_formats`](Self::description_formats)).
    /// Default: unsupported.
    fn save_description(&self, _path: &std::path::Path) -> Result<(), RobotError> {
        Err(RobotError::Unsupported("saving its description"))
    }

    /// Controller gains this robot suggests for simulating its execution
    /// (§4.5.2), e.g. tuned to its actuators and inertias. Default: none (a
    /// host then picks its own).
    fn default_gains(&self) -> Option<ControllerGains> {
        None
    }

    /// The full inverse dynamics τ = M q̈ + C q̇ + G + friction.
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<JointVector, RobotError> {
        let mut tau = JointVector::zeros(self.dof());
        self.rnea(q, qd, qdd, DynamicsTerms::ALL, tau.as_mut_slice())?;
        Ok(tau)
    }

    /// The joint-space mass matrix M(q). Default: one RNE pass per column
    /// with a unit acceleration and no velocity, gravity or friction.
    fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        let n = self.dof();
        check_joint_slice("q", q, n)?;
        let zero = vec![0.0; n];
        let mut unit = vec![0.0; n];
        let mut m = DMatrix::zeros(n, n);
        let mut col = vec![0.0; n];
        for j in 0..n {
            unit[j] = 1.0;
            self.rnea(q, &zero, &unit, DynamicsTerms::INERTIAL, &mut col)?;
            m.column_mut(j).copy_from_slice(&col);
            unit[j] = 0.0;
        }
        Ok(m)
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − bias(q, q̇)). Default: Cholesky of the
    /// mass matrix; a model whose M is not positive definite gets an error.
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<JointVector, RobotError> {
        let n = self.dof();
        check_joint_slice("tau", tau, n)?;
        let mut bias = JointVector::zeros(n);
        self.rnea(q, qd, &vec![0.0; n], DynamicsTerms::ALL, bias.as_mut_slice())?;
        let m = self.mass_matrix(q)?;
        let joints = crate::error::massless_joints(n, |i, j| m[(i, j)]);
        let chol = m.cholesky().ok_or(RobotError::SingularMassMatrix { joints })?;
        Ok(chol.solve(&(JointVector::from_column_slice(tau) - bias)))
    }

    /// [`Self::forward_dynamics`] into `qdd` (length dof): the form the
    /// simulator's integrator calls four times per RK4 step. Default: calls
    /// `forward_dynamics` and copies; a model overrides it to compute in
    /// place without allocating.
    fn forward_dynamics_into(&self, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> Result<(), RobotError> {
        check_joint_len("qdd", qdd, self.dof())?;
        qdd.copy_from_slice(self.forward_dynamics(q, qd, tau)?.as_slice());
        Ok(())
    }

    /// The path coefficients (m, c, g, v) at one sample (q, q', q'') of a
    /// joint path. Default: three RNE passes.
    fn path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Result<PathDynamics, RobotError> {
        let n = self.dof();
        check_joint_slice("dq", dq, n)?;
        let zero = vec![0.0; n];
        let mut out = PathDynamics {
            m: JointVector::zeros(n),
            c: JointVector::zeros(n),
            g: JointVector::zeros(n),
            v: JointVector::zeros(n),
        };
        self.rnea(q, &zero, dq, DynamicsTerms::INERTIAL, out.m.as_mut_slice())?;
        self.rnea(q, dq, ddq, DynamicsTerms::INERTIAL, out.c.as_mut_slice())?;
        let gravity_only = DynamicsTerms {
            gravity: true,
            friction: false,
        };
        self.rnea(q, &zero, &zero, gravity_only, out.g.as_mut_slice())?;
        for (j, f) in self.friction().iter().enumerate().take(n) {
            out.g[j] += f.coulomb * sgn(dq[j]);
            out.v[j] = f.viscous * dq[j];
        }
        Ok(out)
    }

    /// [`Self::path_dynamics`] written into a caller-owned `out` (its vectors
    /// are resized to `dof()` when they have another length), so that an
    /// optimiser evaluating many samples can reuse one buffer. Must give the
    /// same values as `path_dynamics`. Default: calls `path_dynamics`; models
    /// with an allocation-free evaluation override it.
    fn fill_path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64], out: &mut PathDynamics) -> Result<(), RobotError> {
        *out = self.path_dynamics(q, dq, ddq)?;
        Ok(())
    }
}
