//! [`SerialRobot`]: the [`RobotModel`] implementation on a [`Chain`].

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, Isometry3, Vector3};
use rpar_sdk::joint::check_joint_slice;
use rpar_sdk::robot::LinkGeometry;
use rpar_sdk::{DynamicsTerms, Friction, IkError, JointVector, Limits, LinkPoses, PathDynamics, Pose, RobotError, RobotModel};

use crate::chain::{Chain, MAX_DOF};
use crate::dh::DhRobotFile;
use crate::error::ModelError;
use crate::ik::{FiveDofArm, check_target, solve_dls, solve_five_dof, solve_five_dof_nearest};
use crate::rnea::FastChain;
use crate::workspace::WorkspaceFan;
use crate::wrist::WristMapError;
use crate::{aba, crba, kinematics, rnea, urdf, wrist};

/// Where a model came from.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelSource {
    /// A D-H `robot.ron` (kept for saving).
    Dh(Box<DhRobotFile>),
    /// A URDF file.
    Urdf(PathBuf),
    /// Built in code.
    Code,
}

/// The closed-form IK of a Scorbot-type arm: its structure and the FK table
/// of the chain it runs on (the candidates' residual checks).
#[derive(Clone, Debug)]
struct ClosedForm {
    arm: FiveDofArm,
    fk: crate::kinematics::FkTable,
}

/// A serial-chain robot: kinematics, IK, dynamics, limits and geometry.
#[derive(Clone, Debug)]
pub struct SerialRobot {
    chain: Chain,
    fast: FastChain,
    friction: Vec<Friction>,
    closed_form: Option<ClosedForm>,
    /// The D-H layout of a non-D-H chain the arm's closed form runs on
    /// (same joint variables and FK; see [`crate::dh_layout`]).
    arm_chain: Option<Chain>,
    source: ModelSource,
    /// The file the model was read from, if any.
    file: Option<PathBuf>,
    /// Controller gains a `UrdfRobot` file suggests (a D-H file keeps its own).
    gains: Option<rpar_sdk::ControllerGains>,
    /// The sampled workspace cue of a chain without the closed-form fan, made on first use.
    sampled_workspace: std::sync::OnceLock<crate::workspace::SampledWorkspace>,
}

impl SerialRobot {
    /// Builds a robot from a validated chain (validation is repeated here).
    pub fn from_chain(chain: Chain, source: ModelSource) -> Result<Self, ModelError> {
        chain.validate()?;
        let (arm, arm_chain) = match &source {
            ModelSource::Dh(f) => (FiveDofArm::detect(&f.rows()), None),
            _ => match crate::dh_layout::dh_layout(&chain) {
                Some((layout, rows)) => match FiveDofArm::detect(&rows) {
                    Some(arm) => (Some(arm), Some(layout)),
                    None => (None, None),
                },
                None => (None, None),
            },
        };
        let file = match &source {
            ModelSource::Urdf(p) => Some(p.clone()),
            _ => None,
        };
        let closed_form = arm.map(|arm| ClosedForm { arm, fk: crate::kinematics::FkTable::new(arm_chain.as_ref().unwrap_or(&chain)) });
        Ok(Self {
            fast: FastChain::new(&chain),
            friction: chain.elements.iter().map(|e| e.friction).collect(),
            chain,
            closed_form,
            arm_chain,
            source,
            file,
            gains: None,
            sampled_workspace: std::sync::OnceLock::new(),
        })
    }

    /// Loads a `UrdfRobot(…)` `robot.ron` ([`crate::urdf_robot_file`]):
    /// its URDF with the file's tip, locks and packages (`overrides` first),
    /// then its rotor inertias and controller gains.
    pub fn load_urdf_robot_file(path: &Path, overrides: &urdf::UrdfOptions) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
        let file = crate::urdf_robot_file::UrdfRobotFile::from_ron(&text, &path.display().to_string())?;
        let folder = path.parent().map(Path::to_owned).unwrap_or_else(|| PathBuf::from("."));
        let (urdf_path, options) = file.options(&folder, overrides);
        let mut chain = urdf::load_urdf_file_with(&urdf_path, &options)?;
        let n = chain.dof();
        let loc = path.display().to_string();
        if !file.rotor_inertia_kgm2.is_empty() {
            if file.rotor_inertia_kgm2.len() != n {
                return Err(ModelError::invalid(loc, format!("rotor_inertia_kgm2 has {} entries for {n} planned joints", file.rotor_inertia_kgm2.len())));
            }
            for (e, v) in chain.elements.iter_mut().zip(&file.rotor_inertia_kgm2) {
                e.rotor_inertia = *v;
            }
        }
        if let Some(g) = &file.controller
            && !g.fits(n)
        {
            return Err(ModelError::invalid(loc, format!("controller gains must be {n} finite, non-negative kp and kd")));
        }
        let mut robot = Self::from_chain(chain, ModelSource::Urdf(urdf_path))?;
        robot.gains = file.controller;
        robot.file = Some(path.to_owned());
        Ok(robot)
    }

    /// From a D-H description.
    pub fn from_dh(file: DhRobotFile) -> Result<Self, ModelError> {
        let chain = file.to_chain()?;
        Self::from_chain(chain, ModelSource::Dh(Box::new(file)))
    }

    /// From `robot.ron` text (`file` names it in errors).
    pub fn from_ron_str(text: &str, file: &str) -> Result<Self, ModelError> {
        Self::from_dh(DhRobotFile::from_ron(text, file)?)
    }

    /// Loads a `robot.ron`; an `acl-calibration.ron` beside it
    /// ([`crate::export::acl::CALIBRATION_FILE`]) replaces its `acl` section.
    pub fn load_ron(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
        let mut dh = DhRobotFile::from_ron(&text, &path.display().to_string())?;
        let cal_path = path.with_file_name(crate::export::acl::CALIBRATION_FILE);
        if cal_path.is_file() {
            let cal_text = std::fs::read_to_string(&cal_path).map_err(|source| ModelError::Io { path: cal_path.clone(), source })?;
            let name = cal_path.display().to_string();
            let cal = crate::export::AclCalibrationFile::from_ron(&cal_text, &name)?;
            dh.acl = Some(Box::new(cal.params(&name)));
        }
        let mut robot = Self::from_dh(dh)?;
        robot.file = Some(path.to_owned());
        Ok(robot)
    }

    /// The file the model was read from, if any.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }

    /// Loads a URDF; meshes are resolved inside the URDF's folder (see [`crate::urdf`]).
    pub fn load_urdf(path: &Path) -> Result<Self, ModelError> {
        Self::load_urdf_with(path, &urdf::UrdfOptions::default())
    }

    /// [`load_urdf`](Self::load_urdf) with explicit ROS packages, a tip link and locked joints.
    pub fn load_urdf_with(path: &Path, options: &urdf::UrdfOptions) -> Result<Self, ModelError> {
        let chain = urdf::load_urdf_file_with(path, options)?;
        Self::from_chain(chain, ModelSource::Urdf(path.to_owned()))
    }

    /// The internal chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Where the model came from.
    pub fn source(&self) -> &ModelSource {
        &self.source
    }

    /// The ACL encoder calibration of a D-H model's `acl` section, if any.
    pub fn acl_params(&self) -> Option<&crate::export::AclParams> {
        match &self.source {
            ModelSource::Dh(f) => f.acl.as_deref(),
            _ => None,
        }
    }

    /// The chain the closed-form arm solver runs on: the model's own (D-H),
    /// or the D-H layout of a URDF chain.
    fn arm_chain(&self) -> &Chain {
        self.arm_chain.as_ref().unwrap_or(&self.chain)
    }

    /// The closed-form arm structure, when the model has one (the Scorbot
    /// does, from its robot.ron or from a URDF with the same layout).
    pub fn five_dof_arm(&self) -> Option<&FiveDofArm> {
        self.closed_form.as_ref().map(|c| &c.arm)
    }

    /// The D-H description as `robot.ron` text (D-H models only).
    pub fn to_ron(&self) -> Result<String, ModelError> {
        match &self.source {
            ModelSource::Dh(f) => f.to_ron(),
            _ => Err(ModelError::Unsupported("only D-H models can be saved as robot.ron; export to URDF instead".into())),
        }
    }

    /// Saves the D-H description to `path`.
    pub fn save_ron(&self, path: &Path) -> Result<(), ModelError> {
        let text = self.to_ron()?;
        std::fs::write(path, text).map_err(|source| ModelError::Io { path: path.to_owned(), source })
    }

    /// The model as URDF text (see [`urdf::to_urdf`]).
    pub fn to_urdf(&self) -> String {
        urdf::to_urdf(&self.chain)
    }

    /// Whether the tool transform is a rotation about / translation along
    /// the flange z-axis (an axis-symmetric tool, as §5.3.1 assumes).
    fn tool_is_axial(&self) -> bool {
        let tool = self.chain.tool;
        let tz = tool.rotation * Vector3::z();
        let t = tool.translation.vector;
        (tz - Vector3::z()).norm() <= 1e-12 && t.x.abs() <= 1e-12 && t.y.abs() <= 1e-12
    }

    /// The arm plane Π₀ of a Scorbot-type arm (§5.3.1): `T_B_0` and the
    /// signed lateral offset k·δ.
    pub fn arm_plane(&self) -> Option<rpar_sdk::ArmPlane> {
        let arm = self.five_dof_arm()?;
        let k1 = -arm.rows()[0].alpha.sin();
        Some(rpar_sdk::ArmPlane { base: self.arm_chain().base, lateral_offset: arm.delta * k1 })
    }

    /// The §5.3.1 reduced-wrist mapping of `target` (`T_B_E`).
    pub fn reduce_pose(&self, target: &Isometry3<f64>) -> Result<Isometry3<f64>, WristMapError> {
        let arm = self.five_dof_arm().ok_or(WristMapError::NotReducedWrist)?;
        if !self.tool_is_axial() {
            return Err(WristMapError::ToolNotAxial);
        }
        let k1 = -arm.rows()[0].alpha.sin();
        wrist::reduce_pose(target, &self.arm_chain().base, arm.delta * k1)
    }

    /// The §3.3.5 workspace fan at height `z` (m, in B): in closed form for a
    /// Scorbot-type arm (181 samples per joint, 1° steps for the Scorbot:
    /// radii within ~1 mm), sampled for any other chain
    /// ([`crate::workspace::SampledWorkspace`], made once per robot).
    pub fn workspace_fan(&self, z: f64) -> Option<WorkspaceFan> {
        if self.closed_form.is_some() {
            return crate::workspace::workspace_fan(&self.chain, z, 181);
        }
        self.sampled_workspace.get_or_init(|| crate::workspace::SampledWorkspace::new(&self.chain)).fan(z)
    }

    fn check3(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), RobotError> {
        let n = self.dof();
        check_joint_slice("q", q, n)?;
        check_joint_slice("qd", qd, n)?;
        check_joint_slice("qdd", qdd, n)
    }

    /// M(q) into a stack buffer (CRBA).
    pub fn mass_matrix_array(&self, q: &[f64]) -> Result<[[f64; MAX_DOF]; MAX_DOF], RobotError> {
        check_joint_slice("q", q, self.dof())?;
        let mut m = [[0.0; MAX_DOF]; MAX_DOF];
        crba::mass_matrix(&self.fast, q, &mut m);
        Ok(m)
    }

    /// The path coefficients into caller buffers (allocation-free form of
    /// [`RobotModel::path_dynamics`]).
    #[allow(clippy::too_many_arguments)]
    pub fn path_dynamics_into(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        m: &mut [f64],
        c: &mut [f64],
        g: &mut [f64],
        v: &mut [f64],
    ) -> Result<(), RobotError> {
        self.check3(q, dq, ddq)?;
        let n = self.dof();
        for (what, b) in [("m", &*m), ("c", &*c), ("g", &*g), ("v", &*v)] {
            if b.len() != n {
                return Err(RobotError::DofMismatch { what, expected: n, got: b.len() });
            }
        }
        rnea::path_coefficients(&self.fast, q, dq, ddq, m, c, g, v);
        Ok(())
    }

    /// Kinetic energy `Σ ½ m v_c² + ½ ωᵀ I_c ω + ½ I_m r² q̇²`, computed from
    /// the link velocities (independent of RNE and CRBA; used by the tests).
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> Result<f64, RobotError> {
        check_joint_slice("q", q, self.dof())?;
        check_joint_slice("qd", qd, self.dof())?;
        let mut frames = Vec::new();
        kinematics::body_frames(&self.chain, q, &mut frames);
        let jac_point = |i: usize, p: &Vector3<f64>| -> (Vector3<f64>, Vector3<f64>) {
            let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
            for k in 0..=i {
                let e = &self.chain.elements[k];
                let z = frames[k].rotation * e.axis.into_inner();
                match e.kind {
                    crate::chain::JointKind::Revolute => {
                        w += z * qd[k];
                        v += z.cross(&(p - frames[k].translation.vector)) * qd[k];
                    }
                    crate::chain::JointKind::Prismatic => v += z * qd[k],
                }
            }
            (v, w)
        };
        let mut t = 0.0;
        for (i, e) in self.chain.elements.iter().enumerate() {
            let pc = frames[i].transform_point(&e.inertia.com.into()).coords;
            let (v, w) = jac_point(i, &pc);
            let r = frames[i].rotation.to_rotation_matrix().into_inner();
            let ib = r * e.inertia.inertia * r.transpose();
            t += 0.5 * e.inertia.mass * v.norm_squared() + 0.5 * w.dot(&(ib * w)) + 0.5 * e.rotor_inertia * qd[i] * qd[i];
        }
        Ok(t)
    }

    /// Potential energy `−Σ m gᵀ p_c` (zero at the base origin).
    pub fn potential_energy(&self, q: &[f64]) -> Result<f64, RobotError> {
        check_joint_slice("q", q, self.dof())?;
        let mut frames = Vec::new();
        kinematics::body_frames(&self.chain, q, &mut frames);
        Ok(self
            .chain
            .elements
            .iter()
            .zip(&frames)
            .map(|(e, f)| -e.inertia.mass * self.chain.gravity.dot(&f.transform_point(&e.inertia.com.into()).coords))
            .sum())
    }
}

impl RobotModel for SerialRobot {
    fn name(&self) -> &str {
        &self.chain.name
    }

    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn limits(&self) -> &Limits {
        &self.chain.limits
    }

    fn friction(&self) -> &[Friction] {
        &self.friction
    }

    fn gravity(&self) -> Vector3<f64> {
        self.chain.gravity
    }

    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        check_joint_slice("q", q, self.dof())?;
        Ok(kinematics::link_poses(&self.chain, q))
    }

    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        let t = check_target(target, seed, self.dof())?;
        match &self.closed_form {
            Some(c) => solve_five_dof(&c.arm, self.arm_chain(), &c.fk, &t, seed),
            None => solve_dls(&self.chain, &t, seed),
        }
    }

    fn ik_nearest(&self, target: &Pose, seed: &[f64]) -> Result<Option<JointVector>, IkError> {
        let t = check_target(target, seed, self.dof())?;
        match &self.closed_form {
            Some(c) => solve_five_dof_nearest(&c.arm, self.arm_chain(), &c.fk, &t, seed),
            None => Ok(solve_dls(&self.chain, &t, seed)?.into_iter().next()),
        }
    }

    fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        check_joint_slice("q", q, self.dof())?;
        Ok(kinematics::jacobian(&self.chain, q))
    }

    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        self.check3(q, qd, qdd)?;
        if tau.len() != self.dof() {
            return Err(RobotError::DofMismatch { what: "tau", expected: self.dof(), got: tau.len() });
        }
        rnea::rnea(&self.fast, q, qd, qdd, terms.gravity, terms.friction, tau);
        Ok(())
    }

    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        self.chain.geometry.clone()
    }

    /// A URDF's `<visual>` shapes; the collision shapes for a D-H model.
    fn visual_geometry(&self) -> Vec<LinkGeometry> {
        if self.chain.visuals.is_empty() { self.chain.geometry.clone() } else { self.chain.visuals.clone() }
    }

    fn workspace_fan(&self, z: f64) -> Option<rpar_sdk::robot::WorkspaceFan> {
        SerialRobot::workspace_fan(self, z)
    }

    /// The arm plane of a Scorbot-type 5-DOF arm with an axial tool; any
    /// other chain reaches every orientation as far as this model knows.
    fn tool_reach(&self) -> rpar_sdk::ToolReach {
        match self.arm_plane() {
            Some(plane) if self.tool_is_axial() => rpar_sdk::ToolReach::ArmPlane(plane),
            _ => rpar_sdk::ToolReach::Full,
        }
    }

    /// §5.3.1 for a reduced wrist ([`SerialRobot::reduce_pose`]); the
    /// identity otherwise.
    fn reachable_tool_pose(&self, target: &Isometry3<f64>) -> Result<Isometry3<f64>, IkError> {
        match self.reduce_pose(target) {
            Ok(p) => Ok(p),
            Err(WristMapError::NotReducedWrist | WristMapError::ToolNotAxial) => Ok(*target),
            Err(WristMapError::InsideOffset(r)) => {
                Err(IkError::Unreachable { distance_m: self.arm_plane().map_or(0.0, |p| p.lateral_offset.abs() - r) })
            }
        }
    }

    fn describe(&self) -> rpar_sdk::RobotDescription {
        crate::info::describe(self)
    }

    /// The D-H table of a `robot.ron` model; `None` for URDF and code models.
    fn parameters(&self) -> Option<rpar_sdk::RobotParameters> {
        match &self.source {
            ModelSource::Dh(f) => Some(crate::edit::parameters(f, self.file.clone())),
            _ => None,
        }
    }

    fn with_parameters(&self, p: &rpar_sdk::RobotParameters) -> Result<Box<dyn RobotModel>, RobotError> {
        let ModelSource::Dh(base) = &self.source else {
            return Err(RobotError::Unsupported("editing a URDF or code model (edit a robot.ron)"));
        };
        let file = crate::edit::apply(base, p)?;
        let robot = SerialRobot::from_dh(file).map_err(|e| RobotError::InvalidParameter { link: None, field: "model".into(), reason: e.to_string() })?;
        Ok(Box::new(robot))
    }

    fn description_formats(&self) -> Vec<&'static str> {
        match &self.source {
            ModelSource::Dh(_) => vec!["ron", "urdf"],
            _ => vec!["urdf"],
        }
    }

    /// `.ron`: the D-H `robot.ron` (D-H models); `.urdf`: the chain as URDF.
    fn save_description(&self, path: &Path) -> Result<(), RobotError> {
        let io = |e: &dyn std::fmt::Display| RobotError::Io { path: path.display().to_string(), message: e.to_string() };
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("ron") => self.save_ron(path).map_err(|e| io(&e)),
            Some("urdf") => std::fs::write(path, self.to_urdf()).map_err(|e| io(&e)),
            _ => Err(io(&"the file name must end in .ron (robot.ron) or .urdf")),
        }
    }

    /// The `controller` gains of a D-H or `UrdfRobot` `robot.ron`, when they fit the chain.
    fn default_gains(&self) -> Option<rpar_sdk::ControllerGains> {
        match &self.source {
            ModelSource::Dh(f) => f.controller.clone().filter(|g| g.fits(self.chain.dof())),
            _ => self.gains.clone().filter(|g| g.fits(self.chain.dof())),
        }
    }

    fn exporters(&self) -> Vec<Box<dyn rpar_sdk::Exporter>> {
        let kinds: Vec<_> = self.chain.elements.iter().map(|e| e.kind).collect();
        crate::export::exporters_for(&kinds, self.acl_params())
    }

    fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        let n = self.dof();
        let m = self.mass_matrix_array(q)?;
        Ok(DMatrix::from_fn(n, n, |i, j| m[i][j]))
    }

    /// Forward dynamics by the articulated-body algorithm ([`crate::aba`]).
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<JointVector, RobotError> {
        let mut qdd = [0.0; MAX_DOF];
        self.forward_dynamics_into(q, qd, tau, &mut qdd[..self.dof()])?;
        Ok(JointVector::from_column_slice(&qdd[..self.dof()]))
    }

    /// ABA in place, allocation-free. A chain whose articulated inertia
    /// vanishes (a massless tip without rotor) is a `SingularMassMatrix`
    /// naming the joints whose M(q) diagonal is zero.
    fn forward_dynamics_into(&self, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> Result<(), RobotError> {
        let n = self.dof();
        check_joint_slice("tau", tau, n)?;
        rpar_sdk::joint::check_joint_len("qdd", qdd, n)?;
        check_joint_slice("q", q, n)?;
        check_joint_slice("qd", qd, n)?;
        if aba::forward_dynamics(&self.fast, q, qd, tau, qdd) {
            return Ok(());
        }
        let mut m = [[0.0; MAX_DOF]; MAX_DOF];
        crba::mass_matrix(&self.fast, q, &mut m);
        Err(RobotError::SingularMassMatrix { joints: rpar_sdk::error::massless_joints(n, |i, j| m[i][j]) })
    }

    fn path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Result<PathDynamics, RobotError> {
        let n = self.dof();
        let mut out = PathDynamics {
            m: JointVector::zeros(n),
            c: JointVector::zeros(n),
            g: JointVector::zeros(n),
            v: JointVector::zeros(n),
        };
        self.path_dynamics_into(q, dq, ddq, out.m.as_mut_slice(), out.c.as_mut_slice(), out.g.as_mut_slice(), out.v.as_mut_slice())?;
        Ok(out)
    }

    fn fill_path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64], out: &mut PathDynamics) -> Result<(), RobotError> {
        let n = self.dof();
        for v in [&mut out.m, &mut out.c, &mut out.g, &mut out.v] {
            if v.len() != n {
                *v = JointVector::zeros(n);
            }
        }
        self.path_dynamics_into(q, dq, ddq, out.m.as_mut_slice(), out.c.as_mut_slice(), out.g.as_mut_slice(), out.v.as_mut_slice())
    }
}
