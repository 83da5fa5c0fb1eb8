//! A provider of each kind written the way a third party would: outside
//! `plugins/`, against the SDK only, registered through one [`RparPlugin`].
//! They are small but real — the robot's dynamics are the closed form of a
//! planar two-link arm, the optimiser's trajectory respects every limit —
//! so a host that plans with them must get a correct result.
//!
//! Ids: `robot/toy-planar`, `interp/toy-polyline`, `optimizer/toy-constant`,
//! `mode/toy-waypoints`, `tracker/toy-replay`.

use nalgebra::{DMatrix, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::error::{IkError, InterpError, ModeError, PlanError, RobotError, TrackerError};
use rpar_sdk::joint::check_joint_slice;
use rpar_sdk::mode::{IssueReason, ModeContext, ModeResponse, PathIssue, PathRequest, SampledPath, SectionError, StepInfo};
use rpar_sdk::overlay::{OverlayItem, Rgba, Shape, Style};
use rpar_sdk::registry::{InterpolatorKind, ModeKind, OptimizerKind, RobotKind, TrackerKind};
use rpar_sdk::robot::LinkGeometry;
use rpar_sdk::{
    DynamicsTerms, FitOptions, Frame, Friction, GeometricPath, InteractionMode, Interpolator, JointLimit, JointPath,
    JointTable, JointVector, Limits, LinkPoses, Optimizer, OptimizerParams, Overlay, Pose, ProbeAction, ProbeEvent,
    ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RobotModel, RparPlugin, TrackedPose, Tracker,
    TrackerStatus, Trajectory,
};

/// Registers the five toy providers.
pub struct ToyPlugin;

fn info(id: &str, what: &str) -> Result<ProviderInfo, RegistryError> {
    ProviderInfo::builtin(id, "rpar-workspace-tests", "0.0.1", what)
}

impl RparPlugin for ToyPlugin {
    fn name(&self) -> &str {
        "toy"
    }

    fn build(&self, r: &mut Registry) -> Result<(), RegistryError> {
        r.register::<RobotKind>(info("robot/toy-planar", "planar two-link arm, point masses")?, |_: &ProviderConfig| {
            Ok(Box::new(PlanarArm::new()) as Box<dyn RobotModel>)
        })?;
        r.register::<InterpolatorKind>(info("interp/toy-polyline", "straight segments, chord-length stamps")?, |_: &ProviderConfig| {
            Ok(Box::new(Polyline) as Box<dyn Interpolator>)
        })?;
        r.register::<OptimizerKind>(info("optimizer/toy-constant", "the fastest constant path speed within the limits")?, |_: &ProviderConfig| {
            Ok(Box::new(ConstantSpeed) as Box<dyn Optimizer>)
        })?;
        r.register::<ModeKind>(info("mode/toy-waypoints", "waypoints placed with the probe")?, |_: &ProviderConfig| {
            Ok(Box::new(Waypoints::default()) as Box<dyn InteractionMode>)
        })?;
        r.register::<TrackerKind>(info("tracker/toy-replay", "replays a circle of tip poses")?, |cfg: &ProviderConfig| {
            let radius = match cfg.get("radius_mm") {
                None => 0.3,
                Some(v) => v.parse::<f64>().ok().filter(|r| r.is_finite() && *r > 0.0).map(|r| r * 1e-3).ok_or_else(|| ProviderError {
                    id: "tracker/toy-replay".into(),
                    message: format!("option radius_mm = {v:?}: expected a positive number"),
                })?,
            };
            Ok(Box::new(Replay { radius, polls: 0 }) as Box<dyn Tracker>)
        })?;
        Ok(())
    }
}

// ---------------------------------------------------------------- robot

/// A planar 2R arm in the horizontal plane z = 0 (gravity along −z does no
/// work), point masses at the link ends. τ = M(q) q̈ + C(q, q̇) q̇ with
/// `M11 = m1 l1² + m2 (l1² + 2 l1 l2 c2 + l2²)`, `M12 = m2 (l1 l2 c2 + l2²)`,
/// `M22 = m2 l2²`, `h = m2 l1 l2 s2`:
/// `τ1 = M11 q̈1 + M12 q̈2 − h (2 q̇1 q̇2 + q̇2²)`, `τ2 = M12 q̈1 + M22 q̈2 + h q̇1²`.
pub struct PlanarArm {
    /// Link lengths (m).
    pub l: [f64; 2],
    /// End masses (kg).
    pub m: [f64; 2],
    limits: Limits,
    friction: [Friction; 2],
}

impl PlanarArm {
    /// l = 0.3, 0.25 m; m = 1.0, 0.5 kg; ±2.8 rad, 1.5 rad/s, 4 N·m.
    pub fn new() -> Self {
        let j = JointLimit::symmetric((-2.8, 2.8), 1.5, 4.0);
        Self { l: [0.3, 0.25], m: [1.0, 0.5], limits: Limits::new(vec![j, j]).expect("valid limits"), friction: [Friction::default(); 2] }
    }
}

impl Default for PlanarArm {
    fn default() -> Self {
        Self::new()
    }
}

fn planar(x: f64, y: f64, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, 0.0), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle))
}

impl RobotModel for PlanarArm {
    fn name(&self) -> &str {
        "toy-planar"
    }
    fn dof(&self) -> usize {
        2
    }
    fn limits(&self) -> &Limits {
        &self.limits
    }
    fn friction(&self) -> &[Friction] {
        &self.friction
    }

    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        check_joint_slice("q", q, 2)?;
        let [l1, l2] = self.l;
        let (x1, y1) = (l1 * q[0].cos(), l1 * q[0].sin());
        let tip = planar(x1 + l2 * (q[0] + q[1]).cos(), y1 + l2 * (q[0] + q[1]).sin(), q[0] + q[1]);
        Ok(LinkPoses { links: vec![planar(0.0, 0.0, q[0]), planar(x1, y1, q[0] + q[1])], flange: tip, end_effector: tip })
    }

    /// Position-only IK in z = 0 (a planar positioner): both elbow branches
    /// inside the ranges, nearest to the seed first.
    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        if target.parent != Frame::Base {
            return Err(IkError::WrongFrame { expected: Frame::Base, got: target.parent.clone() });
        }
        check_joint_slice("seed", seed, 2)?;
        let p = target.translation();
        let [l1, l2] = self.l;
        let r2 = p.x * p.x + p.y * p.y;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        let outside = (r2.sqrt() - (l1 + l2)).max((l1 - l2).abs() - r2.sqrt()).max(p.z.abs());
        if !(c2.abs() <= 1.0) || p.z.abs() > 1e-9 {
            return Err(IkError::Unreachable { distance_m: if outside.is_finite() { outside.max(0.0) } else { f64::INFINITY } });
        }
        let mut sols: Vec<JointVector> = [1.0, -1.0]
            .iter()
            .map(|sign| {
                let q2 = sign * c2.acos();
                let q1 = p.y.atan2(p.x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
                JointVector::from_vec(vec![q1, q2])
            })
            .filter(|q| self.limits.joints().iter().zip(q.iter()).all(|(l, v)| l.contains_position(*v)))
            .collect();
        if sols.is_empty() {
            return Err(IkError::JointLimit { joint: 1, value: c2.acos() });
        }
        let dist = |q: &JointVector| q.iter().zip(seed).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        sols.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        Ok(sols)
    }

    fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        check_joint_slice("q", q, 2)?;
        let [l1, l2] = self.l;
        let (s1, c1, s12, c12) = (q[0].sin(), q[0].cos(), (q[0] + q[1]).sin(), (q[0] + q[1]).cos());
        #[rustfmt::skip]
        let j = DMatrix::from_row_slice(6, 2, &[
            -l1 * s1 - l2 * s12, -l2 * s12,
             l1 * c1 + l2 * c12,  l2 * c12,
             0.0, 0.0,
             0.0, 0.0,
             0.0, 0.0,
             1.0, 1.0,
        ]);
        Ok(j)
    }

    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], _terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        for (what, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            check_joint_slice(what, v, 2)?;
        }
        let ([l1, l2], [m1, m2]) = (self.l, self.m);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + 2.0 * l1 * l2 * c2 + l2 * l2);
        let m12 = m2 * (l1 * l2 * c2 + l2 * l2);
        let m22 = m2 * l2 * l2;
        let h = m2 * l1 * l2 * s2;
        tau[0] = m11 * qdd[0] + m12 * qdd[1] - h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
        tau[1] = m12 * qdd[0] + m22 * qdd[1] + h * qd[0] * qd[0];
        Ok(())
    }

    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        Vec::new()
    }
}

// ---------------------------------------------------------------- interpolator

/// Straight segments between the points, s proportional to chord length.
pub struct Polyline;

struct PolylinePath {
    points: Vec<Point3<f64>>,
    /// Normalised cumulative chord length at each point.
    stamps: Vec<f64>,
}

impl PolylinePath {
    fn segment(&self, s: f64) -> (usize, f64) {
        let s = if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) };
        let k = self.stamps.partition_point(|&t| t <= s).clamp(1, self.stamps.len() - 1) - 1;
        (k, (s - self.stamps[k]) / (self.stamps[k + 1] - self.stamps[k]))
    }
}

impl GeometricPath for PolylinePath {
    fn position(&self, s: f64) -> Point3<f64> {
        let (k, u) = self.segment(s);
        self.points[k] + (self.points[k + 1] - self.points[k]) * u
    }
    fn d1(&self, s: f64) -> Vector3<f64> {
        let (k, _) = self.segment(s);
        (self.points[k + 1] - self.points[k]) / (self.stamps[k + 1] - self.stamps[k])
    }
    fn d2(&self, _s: f64) -> Vector3<f64> {
        Vector3::zeros()
    }
}

impl Interpolator for Polyline {
    fn fit(&self, points: &[Point3<f64>], _options: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
        if points.len() < 2 {
            return Err(InterpError::TooFewPoints { scheme: "toy-polyline", needed: 2, got: points.len() });
        }
        if let Some(index) = points.iter().position(|p| !p.coords.iter().all(|c| c.is_finite())) {
            return Err(InterpError::NotFinite { index });
        }
        let mut stamps = vec![0.0];
        for (index, w) in points.windows(2).enumerate() {
            let d = (w[1] - w[0]).norm();
            if !(d > 1e-12) {
                return Err(InterpError::CoincidentPoints { index });
            }
            stamps.push(stamps[index] + d);
        }
        let total = stamps[stamps.len() - 1];
        stamps.iter_mut().for_each(|t| *t /= total);
        Ok(Box::new(PolylinePath { points: points.to_vec(), stamps }))
    }
}

// ---------------------------------------------------------------- optimiser

/// The largest constant b = ṡ² (so s̈ = 0, q̇ = q' √b, τ = c(s) b) for which
/// every joint velocity and midpoint torque stays within the limits; the
/// path is entered and left at that speed (not rest-to-rest).
pub struct ConstantSpeed;

impl Optimizer for ConstantSpeed {
    fn optimize(&self, robot: &dyn RobotModel, path: &JointPath, limits: &Limits, _params: &OptimizerParams) -> Result<Trajectory, PlanError> {
        let n = path.n_segments();
        let nd = robot.dof();
        let joints = limits.joints();
        let mut b = f64::INFINITY;
        for k in 0..=2 * n {
            let (dq, ddq) = (path.dq().row(k), path.ddq().row(k));
            for j in 0..nd {
                if dq[j].abs() > 1e-12 {
                    b = b.min((joints[j].velocity_max / dq[j]).powi(2));
                }
            }
            // τ = c b with c = M q'' + C(q, q') q' (zero gravity, no friction here).
            let mut c = vec![0.0; nd];
            robot.rnea(path.q().row(k), dq, ddq, DynamicsTerms::INERTIAL, &mut c)?;
            for (j, cj) in c.iter().enumerate() {
                let bound = if *cj > 0.0 { joints[j].torque_max } else { -joints[j].torque_min };
                if cj.abs() > 1e-12 {
                    b = b.min(bound / cj.abs());
                }
            }
        }
        if !(b.is_finite() && b > 0.0) {
            return Err(PlanError::InvalidPath(format!("no positive constant speed (b = {b})")));
        }
        let bs = vec![b; n + 1];
        let t = Trajectory::time_stamps(&bs);
        let grid = |table: &JointTable, scale: f64| -> JointTable {
            let rows: Vec<Vec<f64>> = (0..=n).map(|i| table.row(2 * i).iter().map(|v| v * scale).collect()).collect();
            JointTable::from_rows(&rows).expect("rectangular")
        };
        let mid = |f: &dyn Fn(usize) -> Vec<f64>| JointTable::from_rows(&(0..n).map(f).collect::<Vec<_>>()).expect("rectangular");
        let qdd = mid(&|i| path.ddq().row(2 * i + 1).iter().map(|v| v * b).collect());
        let tau = mid(&|i| {
            let k = 2 * i + 1;
            let qd: Vec<f64> = path.dq().row(k).iter().map(|v| v * b.sqrt()).collect();
            let qdd: Vec<f64> = path.ddq().row(k).iter().map(|v| v * b).collect();
            robot.inverse_dynamics(path.q().row(k), &qd, &qdd).map(|t| t.iter().copied().collect()).unwrap_or_else(|_| vec![f64::NAN; nd])
        });
        if tau.iter_rows().flatten().any(|v| !v.is_finite()) {
            return Err(PlanError::InvalidPath("inverse dynamics failed on the path".into()));
        }
        let energy = (0..n)
            .map(|i| (t[i + 1] - t[i]) * tau.row(i).iter().zip(joints).map(|(v, l)| (v / l.torque_max).powi(2)).sum::<f64>())
            .sum();
        Ok(Trajectory {
            s: (0..=n).map(|i| i as f64 / n as f64).collect(),
            duration: t[n],
            b: bs,
            t,
            q: grid(path.q(), 1.0),
            qd: grid(path.dq(), b.sqrt()),
            qdd,
            tau,
            energy,
            lower_bound: None,
            t_star: None,
            iterations: 0,
        })
    }
}

// ---------------------------------------------------------------- mode

/// Waypoints: Primary places the probe tip; the path runs through them in
/// order. Task section: `ToyWaypoints(points_mm: [(x, y, z), …])`.
#[derive(Clone, Default)]
pub struct Waypoints {
    points: Vec<Point3<f64>>,
}

#[derive(serde::Deserialize)]
#[serde(rename = "ToyWaypoints", deny_unknown_fields)]
struct Section {
    points_mm: Vec<(f64, f64, f64)>,
}

impl InteractionMode for Waypoints {
    fn steps(&self) -> Vec<StepInfo> {
        vec![StepInfo { id: "place".into(), title: "Place waypoints".into(), hint: "Primary places the probe tip".into() }]
    }
    fn current_step(&self) -> usize {
        0
    }
    fn handle(&mut self, e: &ProbeEvent, _ctx: &ModeContext<'_>) -> Result<ModeResponse, ModeError> {
        match (e.action, &e.tip) {
            (Some(ProbeAction::Primary), Some(tip)) => {
                self.points.push(Point3::from(tip.translation()));
                Ok(ModeResponse::PathChanged)
            }
            (Some(ProbeAction::Primary), None) => Err(ModeError::Rejected("the probe is not tracked".into())),
            (Some(a), _) => Err(ModeError::NotAllowed { action: a.to_string(), step: "place".into() }),
            (None, _) => Ok(ModeResponse::Unchanged),
        }
    }
    fn path_request(&self) -> Option<PathRequest> {
        (self.points.len() >= 2).then(|| PathRequest { points: self.points.clone(), orientations: None, fit: FitOptions::default() })
    }
    fn overlay(&self) -> Overlay {
        let style = Style { color: Rgba([0.9, 0.6, 0.1, 1.0]), width: 2.0 };
        Overlay {
            items: vec![
                OverlayItem { id: "waypoints".into(), shape: Shape::Points(self.points.clone()), style, highlight: false, tooltip: None },
                OverlayItem { id: "polygon".into(), shape: Shape::Polyline(self.points.clone()), style, highlight: false, tooltip: None },
            ],
        }
    }
    fn load_task_section(&mut self, ron_text: &str, _ctx: &ModeContext<'_>) -> Result<ModeResponse, SectionError> {
        let s: Section = ron::from_str(ron_text).map_err(|e| SectionError {
            position: Some((e.span.start.line, e.span.start.col)),
            field: None,
            message: e.code.to_string(),
        })?;
        self.points = s.points_mm.iter().map(|&(x, y, z)| Point3::new(x, y, z) * 1e-3).collect();
        Ok(ModeResponse::PathChanged)
    }
    /// IK at every sample, seeded by the previous one; an unreachable
    /// sample is an issue, not an error.
    fn sample_path(&self, path: &dyn GeometricPath, s: &[f64], ctx: &ModeContext<'_>) -> Result<SampledPath, ModeError> {
        let robot = ctx.robot.ok_or_else(|| ModeError::Rejected("no robot".into()))?;
        let mut q = JointTable::zeros(s.len(), robot.dof());
        let mut seed = vec![0.0, 1.0];
        let mut issues: Vec<PathIssue> = Vec::new();
        let mut poses = Vec::new();
        for (k, &sk) in s.iter().enumerate() {
            let pose = Pose::from_parts(Frame::Base, Frame::EndEffector, path.position(sk).coords, UnitQuaternion::identity());
            match robot.ik(&pose, &seed) {
                Ok(sols) => {
                    q.row_mut(k).copy_from_slice(sols[0].as_slice());
                    seed = sols[0].as_slice().to_vec();
                }
                Err(_) => match issues.last_mut() {
                    Some(last) if last.s_end >= s[k.saturating_sub(1)] => last.s_end = sk,
                    _ => issues.push(PathIssue { s_start: sk, s_end: sk, reason: IssueReason::Unreachable }),
                },
            }
            poses.push(pose);
        }
        Ok(SampledPath { s: s.to_vec(), poses, q: issues.is_empty().then_some(q), issues })
    }
    fn snapshot(&self) -> Option<Box<dyn InteractionMode>> {
        Some(Box::new(self.clone()))
    }
}

// ---------------------------------------------------------------- tracker

/// Tip poses on a circle of `radius` in z = 0, one per poll, at 30 Hz.
pub struct Replay {
    radius: f64,
    polls: usize,
}

impl Tracker for Replay {
    fn poll(&mut self, now: f64) -> Result<Option<TrackedPose>, TrackerError> {
        let a = self.polls as f64 / 30.0;
        self.polls += 1;
        let tip = Pose::from_parts(Frame::Base, Frame::Tip, Vector3::new(self.radius * a.cos(), self.radius * a.sin(), 0.0), UnitQuaternion::identity());
        Ok(Some(TrackedPose { stamp: now, tip, confidence: 1.0, stale: false }))
    }
    fn status(&self) -> TrackerStatus {
        TrackerStatus::Tracking
    }
}
