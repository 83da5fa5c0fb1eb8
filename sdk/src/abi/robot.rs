//! [`RobotModel`] (and its [`Exporter`]s) across the boundary.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::{DMatrix, Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::wire::{Answer, Remote, Serve, own};
use crate::control::ControllerGains;
use crate::error::{ExportError, IkError, PluginFault, RobotError, intern};
use crate::export::{ExportRequest, Exporter};
use crate::frame::Pose;
use crate::joint::{JointTable, JointVector};
use crate::limits::Limits;
use crate::reach::ToolReach;
use crate::robot::{DynamicsTerms, Friction, LinkGeometry, LinkPoses, PathDynamics, RobotDescription, RobotModel, WorkspaceFan};
use crate::robot_edit::RobotParameters;

/// Requests to a robot model.
#[derive(Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum RobotCall {
    /// Name, dof, limits, friction, gravity: read once per proxy.
    Statics,
    Fk(Vec<f64>),
    Ik(Pose, Vec<f64>),
    Jacobian(Vec<f64>),
    Rnea(Vec<f64>, Vec<f64>, Vec<f64>, DynamicsTerms),
    CollisionGeometry,
    Exporters,
    Export(u64, ExportCall),
    WorkspaceFan(f64),
    ToolReach,
    ReachableToolPose(Isometry3<f64>),
    FlangeToTool,
    ToolLength,
    Home,
    Describe,
    Parameters,
    WithParameters(RobotParameters),
    DescriptionFormats,
    SaveDescription(PathBuf),
    DefaultGains,
    InverseDynamics(Vec<f64>, Vec<f64>, Vec<f64>),
    MassMatrix(Vec<f64>),
    ForwardDynamics(Vec<f64>, Vec<f64>, Vec<f64>),
    PathDynamics(Vec<f64>, Vec<f64>, Vec<f64>),
    VisualGeometry,
}

/// An [`ExportRequest`] as owned data.
#[derive(Serialize, Deserialize)]
pub struct ExportCall {
    robot: String,
    period: f64,
    q: JointTable,
    qd: JointTable,
    limits: Limits,
    header: Vec<String>,
    allow_placeholder_calibration: bool,
}

/// An [`ExportError`] as data (`io::Error` travels as its message).
#[derive(Serialize, Deserialize)]
enum ExportFailure {
    OutOfRange { sample: usize, joint: usize, value: f64, lo: f64, hi: f64 },
    Unsupported(String),
    PlaceholderCalibration { format: String, what: String, hint: String },
    Io(String),
    Plugin(PluginFault),
}

impl From<ExportError> for ExportFailure {
    fn from(e: ExportError) -> Self {
        match e {
            ExportError::OutOfRange { sample, joint, value, lo, hi } => Self::OutOfRange { sample, joint, value, lo, hi },
            ExportError::Unsupported(m) => Self::Unsupported(m),
            ExportError::PlaceholderCalibration { format, what, hint } => Self::PlaceholderCalibration { format, what, hint },
            ExportError::Io(e) => Self::Io(e.to_string()),
            ExportError::Plugin(f) => Self::Plugin(f),
        }
    }
}

impl From<ExportFailure> for ExportError {
    fn from(e: ExportFailure) -> Self {
        match e {
            ExportFailure::OutOfRange { sample, joint, value, lo, hi } => Self::OutOfRange { sample, joint, value, lo, hi },
            ExportFailure::Unsupported(m) => Self::Unsupported(m),
            ExportFailure::PlaceholderCalibration { format, what, hint } => Self::PlaceholderCalibration { format, what, hint },
            ExportFailure::Io(m) => Self::Io(std::io::Error::other(m)),
            ExportFailure::Plugin(f) => Self::Plugin(f),
        }
    }
}

/// Serves a [`RobotModel`].
pub struct RobotServer;

impl Serve for RobotServer {
    type Target = dyn RobotModel;
    type Request = RobotCall;
    fn answer(robot: &dyn RobotModel, request: RobotCall, _: &[Object]) -> Result<Answer, String> {
        match request {
            RobotCall::Statics => {
                let g = robot.gravity();
                Answer::value(&(robot.name(), robot.dof() as u64, robot.limits(), robot.friction(), [g.x, g.y, g.z]))
            }
            RobotCall::Fk(q) => Answer::value(&robot.fk(&q)),
            RobotCall::Ik(target, seed) => Answer::value(&robot.ik(&target, &seed)),
            RobotCall::Jacobian(q) => Answer::value(&robot.jacobian(&q)),
            RobotCall::Rnea(q, qd, qdd, terms) => {
                let mut tau = vec![0.0; robot.dof()];
                Answer::value(&robot.rnea(&q, &qd, &qdd, terms, &mut tau).map(|()| tau))
            }
            RobotCall::CollisionGeometry => Answer::value(&robot.collision_geometry()),
            RobotCall::VisualGeometry => Answer::value(&robot.visual_geometry()),
            RobotCall::Exporters => {
                let list: Vec<(String, String)> = robot.exporters().iter().map(|e| (e.format().to_owned(), e.file_extension().to_owned())).collect();
                Answer::value(&list)
            }
            RobotCall::Export(index, call) => {
                let exporters = robot.exporters();
                let result: Result<Vec<u8>, ExportFailure> = match exporters.get(index as usize) {
                    None => Err(ExportFailure::Unsupported(format!("no exporter {index}"))),
                    Some(exporter) => {
                        let request = ExportRequest {
                            robot: &call.robot,
                            period: call.period,
                            q: &call.q,
                            qd: &call.qd,
                            limits: &call.limits,
                            header: &call.header,
                            allow_placeholder_calibration: call.allow_placeholder_calibration,
                        };
                        let mut out = Vec::new();
                        exporter.export(&request, &mut out).map(|()| out).map_err(ExportFailure::from)
                    }
                };
                Answer::value(&result)
            }
            RobotCall::WorkspaceFan(z) => Answer::value(&robot.workspace_fan(z)),
            RobotCall::ToolReach => Answer::value(&robot.tool_reach()),
            RobotCall::ReachableToolPose(target) => Answer::value(&robot.reachable_tool_pose(&target)),
            RobotCall::FlangeToTool => Answer::value(&robot.flange_to_tool()),
            RobotCall::ToolLength => Answer::value(&robot.tool_length()),
            RobotCall::Home => Answer::value(&robot.home()),
            RobotCall::Describe => Answer::value(&robot.describe()),
            RobotCall::Parameters => Answer::value(&robot.parameters()),
            RobotCall::WithParameters(p) => match robot.with_parameters(&p) {
                Ok(model) => Answer::with_object(&Ok::<(), RobotError>(()), own::<RobotServer>(model)),
                Err(e) => Answer::value(&Err::<(), RobotError>(e)),
            },
            RobotCall::DescriptionFormats => Answer::value(&robot.description_formats()),
            RobotCall::SaveDescription(path) => Answer::value(&robot.save_description(&path)),
            RobotCall::DefaultGains => Answer::value(&robot.default_gains()),
            RobotCall::InverseDynamics(q, qd, qdd) => Answer::value(&robot.inverse_dynamics(&q, &qd, &qdd)),
            RobotCall::MassMatrix(q) => Answer::value(&robot.mass_matrix(&q)),
            RobotCall::ForwardDynamics(q, qd, tau) => Answer::value(&robot.forward_dynamics(&q, &qd, &tau)),
            RobotCall::PathDynamics(q, dq, ddq) => Answer::value(&robot.path_dynamics(&q, &dq, &ddq)),
        }
    }
}

/// A robot model on the other side. What never changes (name, limits,
/// friction, gravity) is read once; every value coming back is checked
/// (lengths, finiteness, IK solutions inside the limits) before a host sees it.
pub struct RemoteRobot {
    remote: Arc<Remote>,
    /// Lent for one call: nothing that could outlive the call is handed out.
    lent: bool,
    name: String,
    dof: usize,
    limits: Limits,
    friction: Vec<Friction>,
    gravity: Vector3<f64>,
}

type Statics = (String, u64, Limits, Vec<Friction>, [f64; 3]);

impl RemoteRobot {
    /// Connects to a robot object, reading its fixed data once.
    pub fn connect(remote: Remote) -> Result<Self, PluginFault> {
        Self::connect_as(remote, false)
    }

    /// Connects to a robot lent for the current call only: its
    /// [`exporters`](RobotModel::exporters) are empty, since they would
    /// outlive the call.
    pub fn connect_lent(remote: Remote) -> Result<Self, PluginFault> {
        Self::connect_as(remote, true)
    }

    fn connect_as(remote: Remote, lent: bool) -> Result<Self, PluginFault> {
        let (name, dof, limits, friction, g): Statics = remote.call("statics", &RobotCall::Statics)?;
        let dof = dof as usize;
        if limits.dof() != dof || friction.len() != dof {
            return Err(remote.fault("statics", format!("{dof} joints but {} limits and {} friction entries", limits.dof(), friction.len())));
        }
        if let Err(e) = Limits::new(limits.joints().to_vec()) {
            return Err(remote.fault("statics", format!("invalid limits: {e}")));
        }
        if !g.iter().all(|v| v.is_finite()) {
            return Err(remote.fault("statics", "gravity is not finite"));
        }
        if let Some(j) = friction.iter().position(|f| !(f.coulomb.is_finite() && f.viscous.is_finite())) {
            return Err(remote.fault("statics", format!("friction of joint {j} is not finite")));
        }
        Ok(Self { remote: Arc::new(remote), lent, name, dof, limits, friction, gravity: Vector3::from(g) })
    }

    fn ask<R: serde::de::DeserializeOwned>(&self, call: &str, request: RobotCall) -> Result<R, PluginFault> {
        self.remote.call(call, &request)
    }

    fn vector(&self, call: &str, v: &[f64], what: &str) -> Result<(), RobotError> {
        check_finite(v, self.dof).map_err(|m| RobotError::Plugin(self.remote.fault(call, format!("{what}: {m}"))))
    }
}

/// `v` has `n` finite entries.
fn check_finite(v: &[f64], n: usize) -> Result<(), String> {
    if v.len() != n {
        return Err(format!("{} entries, expected {n}", v.len()));
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("entry {i} is {}", v[i])),
        None => Ok(()),
    }
}

fn iso_finite(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().chain(iso.rotation.coords.iter()).all(|v| v.is_finite())
}

/// Tolerance on joint positions coming back from a plugin (rad or m).
const RANGE_SLACK: f64 = 1e-9;

impl RobotModel for RemoteRobot {
    fn name(&self) -> &str {
        &self.name
    }
    fn dof(&self) -> usize {
        self.dof
    }
    fn limits(&self) -> &Limits {
        &self.limits
    }
    fn friction(&self) -> &[Friction] {
        &self.friction
    }
    fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        let poses: LinkPoses = self.ask::<Result<LinkPoses, RobotError>>("fk", RobotCall::Fk(q.to_vec()))??;
        let finite = poses.links.iter().chain([&poses.flange, &poses.end_effector]).all(iso_finite);
        if poses.links.len() != self.dof || !finite {
            return Err(RobotError::Plugin(self.remote.fault("fk", format!("{} link poses (expected {}) or a non-finite pose", poses.links.len(), self.dof))));
        }
        Ok(poses)
    }

    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        let solutions: Vec<JointVector> = self
            .ask::<Result<Vec<JointVector>, IkError>>("ik", RobotCall::Ik(target.clone(), seed.to_vec()))
            .map_err(RobotError::from)??;
        for (k, q) in solutions.iter().enumerate() {
            let bad = |m: String| IkError::Robot(RobotError::Plugin(self.remote.fault("ik", format!("solution {k}: {m}"))));
            check_finite(q.as_slice(), self.dof).map_err(bad)?;
            for (j, (v, l)) in q.iter().zip(self.limits.joints()).enumerate() {
                if *v < l.position_min - RANGE_SLACK || *v > l.position_max + RANGE_SLACK {
                    return Err(bad(format!("joint {j} = {v} is outside [{}, {}]", l.position_min, l.position_max)));
                }
            }
        }
        Ok(solutions)
    }

    fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        let j: DMatrix<f64> = self.ask::<Result<DMatrix<f64>, RobotError>>("jacobian", RobotCall::Jacobian(q.to_vec()))??;
        if j.shape() != (6, self.dof) || !j.iter().all(|v| v.is_finite()) {
            return Err(RobotError::Plugin(self.remote.fault("jacobian", format!("a {:?} matrix or non-finite entries, expected 6 × {}", j.shape(), self.dof))));
        }
        Ok(j)
    }

    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        let out: Vec<f64> = self.ask::<Result<Vec<f64>, RobotError>>("rnea", RobotCall::Rnea(q.to_vec(), qd.to_vec(), qdd.to_vec(), terms))??;
        self.vector("rnea", &out, "tau")?;
        if tau.len() != out.len() {
            return Err(RobotError::DofMismatch { what: "tau", expected: self.dof, got: tau.len() });
        }
        tau.copy_from_slice(&out);
        Ok(())
    }

    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        self.ask("collision_geometry", RobotCall::CollisionGeometry).unwrap_or_default()
    }

    fn visual_geometry(&self) -> Vec<LinkGeometry> {
        self.ask("visual_geometry", RobotCall::VisualGeometry).unwrap_or_default()
    }

    fn exporters(&self) -> Vec<Box<dyn Exporter>> {
        if self.lent {
            return Vec::new();
        }
        let list: Vec<(String, String)> = self.ask("exporters", RobotCall::Exporters).unwrap_or_default();
        list.into_iter()
            .enumerate()
            .map(|(index, (format, extension))| Box::new(RemoteExporter { robot: self.remote.clone(), index: index as u64, format, extension }) as Box<dyn Exporter>)
            .collect()
    }

    fn workspace_fan(&self, z: f64) -> Option<WorkspaceFan> {
        self.ask("workspace_fan", RobotCall::WorkspaceFan(z)).ok().flatten()
    }

    fn tool_reach(&self) -> ToolReach {
        self.ask("tool_reach", RobotCall::ToolReach).unwrap_or(ToolReach::Full)
    }

    fn reachable_tool_pose(&self, target: &Isometry3<f64>) -> Result<Isometry3<f64>, IkError> {
        let pose = self.ask::<Result<Isometry3<f64>, IkError>>("reachable_tool_pose", RobotCall::ReachableToolPose(*target)).map_err(RobotError::from)??;
        if !iso_finite(&pose) {
            return Err(IkError::Robot(RobotError::Plugin(self.remote.fault("reachable_tool_pose", "non-finite pose"))));
        }
        Ok(pose)
    }

    fn flange_to_tool(&self) -> Result<Isometry3<f64>, RobotError> {
        let pose: Isometry3<f64> = self.ask::<Result<Isometry3<f64>, RobotError>>("flange_to_tool", RobotCall::FlangeToTool)??;
        if !iso_finite(&pose) {
            return Err(RobotError::Plugin(self.remote.fault("flange_to_tool", "non-finite pose")));
        }
        Ok(pose)
    }

    fn tool_length(&self) -> Option<f64> {
        self.ask::<Option<f64>>("tool_length", RobotCall::ToolLength).ok().flatten().filter(|d| d.is_finite() && *d > 0.0)
    }

    fn home(&self) -> Vec<f64> {
        let fallback = || self.limits.joints().iter().map(|l| 0f64.clamp(l.position_min, l.position_max)).collect();
        match self.ask::<Vec<f64>>("home", RobotCall::Home) {
            Ok(q) if check_finite(&q, self.dof).is_ok() && self.limits.first_position_violation(&q).is_none() => q,
            _ => fallback(),
        }
    }

    fn describe(&self) -> RobotDescription {
        self.ask("describe", RobotCall::Describe).unwrap_or_else(|_| RobotDescription {
            name: self.name.clone(),
            source: "plugin (describe failed)".into(),
            file: None,
            dof: self.dof,
            joints: Vec::new(),
            gravity: [self.gravity.x, self.gravity.y, self.gravity.z],
            analytic_ik: false,
            home_end_effector: ([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
            shapes: 0,
            visual_shapes: 0,
            warnings: vec!["the plugin's describe call failed".into()],
        })
    }

    fn parameters(&self) -> Option<RobotParameters> {
        self.ask("parameters", RobotCall::Parameters).ok().flatten()
    }

    fn with_parameters(&self, parameters: &RobotParameters) -> Result<Box<dyn RobotModel>, RobotError> {
        let (result, object) = self.remote.call_with::<Result<(), RobotError>>("with_parameters", &RobotCall::WithParameters(parameters.clone()), &[])?;
        result?;
        let object = object.ok_or_else(|| self.remote.fault("with_parameters", "no model came back"))?;
        Ok(Box::new(RemoteRobot::connect(object)?))
    }

    fn description_formats(&self) -> Vec<&'static str> {
        let formats: Vec<String> = self.ask("description_formats", RobotCall::DescriptionFormats).unwrap_or_default();
        formats.iter().map(|f| intern(f)).collect()
    }

    fn save_description(&self, path: &std::path::Path) -> Result<(), RobotError> {
        self.ask::<Result<(), RobotError>>("save_description", RobotCall::SaveDescription(path.to_owned()))?
    }

    fn default_gains(&self) -> Option<ControllerGains> {
        self.ask("default_gains", RobotCall::DefaultGains).ok().flatten()
    }

    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<JointVector, RobotError> {
        let tau: JointVector = self.ask::<Result<JointVector, RobotError>>("inverse_dynamics", RobotCall::InverseDynamics(q.to_vec(), qd.to_vec(), qdd.to_vec()))??;
        self.vector("inverse_dynamics", tau.as_slice(), "tau")?;
        Ok(tau)
    }

    fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        let m: DMatrix<f64> = self.ask::<Result<DMatrix<f64>, RobotError>>("mass_matrix", RobotCall::MassMatrix(q.to_vec()))??;
        if m.shape() != (self.dof, self.dof) || !m.iter().all(|v| v.is_finite()) {
            return Err(RobotError::Plugin(self.remote.fault("mass_matrix", format!("a {:?} matrix or non-finite entries", m.shape()))));
        }
        Ok(m)
    }

    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<JointVector, RobotError> {
        let qdd: JointVector = self.ask::<Result<JointVector, RobotError>>("forward_dynamics", RobotCall::ForwardDynamics(q.to_vec(), qd.to_vec(), tau.to_vec()))??;
        self.vector("forward_dynamics", qdd.as_slice(), "qdd")?;
        Ok(qdd)
    }

    fn path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Result<PathDynamics, RobotError> {
        let pd: PathDynamics = self.ask::<Result<PathDynamics, RobotError>>("path_dynamics", RobotCall::PathDynamics(q.to_vec(), dq.to_vec(), ddq.to_vec()))??;
        for (what, v) in [("m", &pd.m), ("c", &pd.c), ("g", &pd.g), ("v", &pd.v)] {
            self.vector("path_dynamics", v.as_slice(), what)?;
        }
        Ok(pd)
    }
}

/// One exporter of a [`RemoteRobot`].
struct RemoteExporter {
    robot: Arc<Remote>,
    index: u64,
    format: String,
    extension: String,
}

impl Exporter for RemoteExporter {
    fn format(&self) -> &str {
        &self.format
    }
    fn file_extension(&self) -> &str {
        &self.extension
    }
    fn export(&self, request: &ExportRequest<'_>, out: &mut dyn std::io::Write) -> Result<(), ExportError> {
        let call = ExportCall {
            robot: request.robot.to_owned(),
            period: request.period,
            q: request.q.clone(),
            qd: request.qd.clone(),
            limits: request.limits.clone(),
            header: request.header.to_vec(),
            allow_placeholder_calibration: request.allow_placeholder_calibration,
        };
        let bytes = self.robot.call::<Result<Vec<u8>, ExportFailure>>("export", &RobotCall::Export(self.index, call))?.map_err(ExportError::from)?;
        out.write_all(&bytes)?;
        Ok(())
    }
}
