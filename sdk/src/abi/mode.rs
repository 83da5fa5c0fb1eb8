//! [`InteractionMode`] across the boundary. The context's robot and
//! interpolator (and a path to check) are the host's, lent for each call.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use super::ffi::Object;
use super::interp::{InterpServer, RemoteInterpolator};
use super::path::{PathServer, RemotePath};
use super::robot::{RemoteRobot, RobotServer};
use super::wire::{Answer, Remote, ServeMut, lend, own, own_mut};
use crate::error::{ModeError, PluginFault};
use crate::interp::Interpolator;
use crate::mode::{InteractionMode, ModeContext, Motion, MotionCheck, ModePath, ModeResponse, ParamValue, Parameter, PathIssue, PathRequest, ProbeEvent, SampledPath, SectionError, StepInfo};
use crate::overlay::Overlay;
use crate::path::GeometricPath;
use crate::robot::RobotModel;

/// Which context objects a call lends, after the path if it has one.
#[derive(Clone, Copy, Serialize, Deserialize)]
pub struct Lent {
    robot: bool,
    interpolator: bool,
}

/// Requests to a mode.
#[derive(Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum ModeCall {
    Steps,
    CurrentStep,
    Handle(ProbeEvent, Lent),
    PathRequest,
    /// The path is lent first.
    CheckPath(Lent),
    Overlay,
    Parameters,
    SetParameter(String, ParamValue),
    LoadTaskSection(String, Lent),
    /// The path is lent first.
    SamplePath(Vec<f64>, Lent),
    OwnPath(Lent),
    ReportMetrics(Lent),
    Snapshot,
    MotionIsInput,
    CheckMotion(Motion, Lent),
}

/// The plugin-side context rebuilt from lent objects.
struct Context {
    robot: Option<RemoteRobot>,
    interpolator: Option<RemoteInterpolator>,
}

impl Context {
    fn from(lent: Lent, args: &[Object]) -> Result<Self, String> {
        let mut next = args.iter();
        let mut take = |wanted: bool| -> Result<Option<Object>, String> {
            if !wanted {
                return Ok(None);
            }
            next.next().copied().map(Some).ok_or_else(|| "a lent context object is missing".to_owned())
        };
        let (robot, interp) = (take(lent.robot)?, take(lent.interpolator)?);
        // SAFETY: the objects are lent for this call; the context is dropped before it returns.
        let robot = match robot {
            Some(o) => Some(RemoteRobot::connect_lent(unsafe { Remote::lent(o, "host robot".into()) }).map_err(|f| f.to_string())?),
            None => None,
        };
        // SAFETY: as above.
        let interpolator = interp.map(|o| RemoteInterpolator::new(unsafe { Remote::lent(o, "host interpolator".into()) }));
        Ok(Self { robot, interpolator })
    }

    fn get(&self) -> ModeContext<'_> {
        ModeContext {
            robot: self.robot.as_ref().map(|r| r as &dyn RobotModel),
            interpolator: self.interpolator.as_ref().map(|i| i as &dyn Interpolator),
        }
    }
}

/// Serves an [`InteractionMode`].
pub struct ModeServer;

impl ServeMut for ModeServer {
    type Target = dyn InteractionMode;
    type Request = ModeCall;
    fn answer(mode: &mut (dyn InteractionMode + 'static), request: ModeCall, args: &[Object]) -> Result<Answer, String> {
        // Calls that check a path get it first, then the context.
        let with_path = |args: &[Object]| -> Result<(RemotePath, Vec<Object>), String> {
            let (path, rest) = args.split_first().ok_or("the path to check is missing")?;
            // SAFETY: lent for this call.
            Ok((RemotePath::new(unsafe { Remote::lent(*path, "host path".into()) }), rest.to_vec()))
        };
        match request {
            ModeCall::Steps => Answer::value(&mode.steps()),
            ModeCall::CurrentStep => Answer::value(&(mode.current_step() as u64)),
            ModeCall::Handle(event, lent) => Answer::value(&mode.handle(&event, &Context::from(lent, args)?.get())),
            ModeCall::PathRequest => Answer::value(&mode.path_request()),
            ModeCall::CheckPath(lent) => {
                let (path, rest) = with_path(args)?;
                Answer::value(&mode.check_path(&path, &Context::from(lent, &rest)?.get()))
            }
            ModeCall::Overlay => Answer::value(&mode.overlay()),
            ModeCall::Parameters => Answer::value(&mode.parameters()),
            ModeCall::SetParameter(name, value) => Answer::value(&mode.set_parameter(&name, value)),
            ModeCall::LoadTaskSection(text, lent) => Answer::value(&mode.load_task_section(&text, &Context::from(lent, args)?.get())),
            ModeCall::SamplePath(s, lent) => {
                let (path, rest) = with_path(args)?;
                Answer::value(&mode.sample_path(&path, &s, &Context::from(lent, &rest)?.get()))
            }
            ModeCall::OwnPath(lent) => match mode.own_path(&Context::from(lent, args)?.get()) {
                Some(own_path) => Answer::with_object(&Some(own_path.stamps), own::<PathServer>(own_path.path)),
                None => Answer::value(&None::<Vec<f64>>),
            },
            ModeCall::ReportMetrics(lent) => Answer::value(&mode.report_metrics(&Context::from(lent, args)?.get())),
            ModeCall::Snapshot => match mode.snapshot() {
                Some(copy) => Answer::with_object(&true, own_mut::<ModeServer>(copy)),
                None => Answer::value(&false),
            },
            ModeCall::MotionIsInput => Answer::value(&mode.motion_is_input()),
            ModeCall::CheckMotion(motion, lent) => Answer::value(&mode.check_motion(&motion, &Context::from(lent, args)?.get())),
        }
    }
}

/// A mode on the other side (`Send`, not `Sync`, like the trait).
pub struct RemoteMode {
    remote: Remote,
    _not_sync: PhantomData<Cell<()>>,
}

impl RemoteMode {
    /// Wraps a mode object.
    pub fn new(remote: Remote) -> Self {
        Self { remote, _not_sync: PhantomData }
    }

    /// Calls with the context (and a path first, if given) lent.
    fn call_in<R: serde::de::DeserializeOwned>(&self, call: &str, make: impl FnOnce(Lent) -> ModeCall, path: Option<&dyn GeometricPath>, ctx: &ModeContext<'_>) -> Result<(R, Option<Remote>), PluginFault> {
        let lent = Lent { robot: ctx.robot.is_some(), interpolator: ctx.interpolator.is_some() };
        let (path_slot, robot_slot, interp_slot) = (path, ctx.robot, ctx.interpolator);
        let mut args = Vec::with_capacity(3);
        // SAFETY (each lend): the slots live until the call below returns.
        if let Some(p) = &path_slot {
            args.push(unsafe { lend::<PathServer>(p as *const &dyn GeometricPath as *const std::ffi::c_void) });
        }
        if let Some(r) = &robot_slot {
            args.push(unsafe { lend::<RobotServer>(r as *const &dyn RobotModel as *const std::ffi::c_void) });
        }
        if let Some(i) = &interp_slot {
            args.push(unsafe { lend::<InterpServer>(i as *const &dyn Interpolator as *const std::ffi::c_void) });
        }
        self.remote.call_with(call, &make(lent), &args)
    }

    fn plain<R: serde::de::DeserializeOwned>(&self, call: &str, request: ModeCall) -> Result<R, PluginFault> {
        self.remote.call(call, &request)
    }
}

impl InteractionMode for RemoteMode {
    fn steps(&self) -> Vec<StepInfo> {
        self.plain("steps", ModeCall::Steps).unwrap_or_default()
    }

    fn current_step(&self) -> usize {
        let steps = self.steps().len();
        self.plain::<u64>("current_step", ModeCall::CurrentStep).map(|s| s as usize).ok().filter(|s| *s < steps.max(1)).unwrap_or(0)
    }

    fn handle(&mut self, event: &ProbeEvent, ctx: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
        self.call_in::<Result<ModeResponse, ModeError>>("handle", |l| ModeCall::Handle(event.clone(), l), None, ctx)?.0
    }

    fn path_request(&self) -> Option<PathRequest> {
        let request: Option<PathRequest> = self.plain("path_request", ModeCall::PathRequest).ok().flatten();
        request.filter(|r| r.points.iter().all(|p| p.coords.iter().all(|v| v.is_finite())))
    }

    fn check_path(&self, path: &dyn GeometricPath, ctx: &ModeContext<'_>) -> Vec<PathIssue> {
        self.call_in("check_path", ModeCall::CheckPath, Some(path), ctx).map(|(v, _)| v).unwrap_or_default()
    }

    fn overlay(&self) -> Overlay {
        self.plain("overlay", ModeCall::Overlay).unwrap_or_default()
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.plain("parameters", ModeCall::Parameters).unwrap_or_default()
    }

    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ModeError> {
        self.plain::<Result<(), ModeError>>("set_parameter", ModeCall::SetParameter(name.to_owned(), value))?
    }

    fn load_task_section(&mut self, ron_text: &str, ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
        let fault = |f: PluginFault| SectionError { position: None, field: None, message: f.to_string() };
        self.call_in::<Result<ModeResponse, SectionError>>("load_task_section", |l| ModeCall::LoadTaskSection(ron_text.to_owned(), l), None, ctx).map_err(fault)?.0
    }

    fn sample_path(&self, path: &dyn GeometricPath, s: &[f64], ctx: &ModeContext<'_>) -> Result<SampledPath, ModeError> {
        let sampled: SampledPath = self.call_in::<Result<SampledPath, ModeError>>("sample_path", |l| ModeCall::SamplePath(s.to_vec(), l), Some(path), ctx)?.0?;
        let bad = |m: String| ModeError::Plugin(self.remote.fault("sample_path", m));
        if sampled.s != s || sampled.poses.len() != s.len() {
            return Err(bad(format!("{} parameters (other than asked) or {} poses for {} samples", sampled.s.len(), sampled.poses.len(), s.len())));
        }
        if let Some(k) = sampled.poses.iter().position(|p| !p.iso.translation.vector.iter().chain(p.iso.rotation.coords.iter()).all(|v| v.is_finite())) {
            return Err(bad(format!("pose {k} is not finite")));
        }
        if let Some(q) = &sampled.q {
            let dof = ctx.robot.map(|r| r.dof()).unwrap_or(q.ndof());
            if q.rows() != s.len() || q.ndof() != dof {
                return Err(bad(format!("a {} × {} joint table for {} samples of a {dof}-joint robot", q.rows(), q.ndof(), s.len())));
            }
            if let Some((row, joint, value)) = q.first_non_finite() {
                return Err(bad(format!("q[{row}][{joint}] = {value}")));
            }
            if let Some(robot) = ctx.robot
                && let Some((row, (joint, value))) = q.iter_rows().enumerate().find_map(|(k, row)| robot.limits().first_position_violation(row).map(|v| (k, v)))
            {
                return Err(bad(format!("q[{row}][{joint}] = {value} is outside the joint's range")));
            }
        }
        Ok(sampled)
    }

    fn own_path(&self, ctx: &ModeContext<'_>) -> Option<ModePath> {
        match self.call_in::<Option<Vec<f64>>>("own_path", ModeCall::OwnPath, None, ctx) {
            Ok((Some(stamps), Some(object))) if stamps.iter().all(|s| s.is_finite()) && stamps.windows(2).all(|w| w[1] > w[0]) => {
                Some(ModePath { path: Box::new(RemotePath::new(object)), stamps })
            }
            _ => None,
        }
    }

    fn report_metrics(&self, ctx: &ModeContext<'_>) -> BTreeMap<String, f64> {
        self.call_in("report_metrics", ModeCall::ReportMetrics, None, ctx).map(|(m, _)| m).unwrap_or_default()
    }

    fn snapshot(&self) -> Option<Box<dyn InteractionMode>> {
        match self.remote.call_with::<bool>("snapshot", &ModeCall::Snapshot, &[]) {
            Ok((true, Some(object))) => Some(Box::new(RemoteMode::new(object))),
            _ => None,
        }
    }

    fn motion_is_input(&self) -> bool {
        self.plain("motion_is_input", ModeCall::MotionIsInput).unwrap_or(true)
    }

    fn check_motion(&self, motion: &Motion, ctx: &ModeContext<'_>) -> Result<MotionCheck, ModeError> {
        let check = self.call_in::<Result<MotionCheck, ModeError>>("check_motion", |l| ModeCall::CheckMotion(motion.clone(), l), None, ctx)?.0?;
        let bad = |m: String| ModeError::Plugin(self.remote.fault("check_motion", m));
        let finite = |v: Option<f64>| v.is_none_or(f64::is_finite);
        if !finite(check.volume_margin) || !finite(check.obstacle_clearance) {
            return Err(bad("a margin is not finite".into()));
        }
        if let Some(k) = check.issues.iter().position(|i| ![i.t_start, i.t_end, i.s_start, i.s_end, i.depth, i.t_deepest].iter().all(|v| v.is_finite()) || i.t_end < i.t_start) {
            return Err(bad(format!("issue {k} has a non-finite or reversed range")));
        }
        Ok(check)
    }
}
