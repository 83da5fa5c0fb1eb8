//! Shared test fixtures: an independent 2-DOF planar arm and an exact SOCP
//! solver (clarabel) of the discretised problems.
#![allow(dead_code, clippy::unwrap_used, clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use rpar_sdk::robot::LinkGeometry;
use rpar_sdk::{DynamicsTerms, Friction, IkError, JointLimit, JointPath, JointVector, Limits, LinkPoses, Pose, RobotError, RobotModel};

/// Two point masses on a planar arm in the vertical x–z plane; q measured
/// from the horizontal. Closed-form Lagrangian dynamics.
pub struct PlanarArm {
    pub m1: f64,
    pub m2: f64,
    pub l1: f64,
    pub l2: f64,
    pub limits: Limits,
    pub friction: [Friction; 2],
}

impl PlanarArm {
    pub fn new(tau_max: [f64; 2], vel_max: [f64; 2]) -> Self {
        Self {
            m1: 1.0,
            m2: 1.0,
            l1: 0.5,
            l2: 0.5,
            limits: Limits::new(vec![
                JointLimit::symmetric((-4.0, 4.0), vel_max[0], tau_max[0]),
                JointLimit::symmetric((-4.0, 4.0), vel_max[1], tau_max[1]),
            ])
            .unwrap(),
            friction: [Friction::default(); 2],
        }
    }
}

const G: f64 = 9.81;

impl RobotModel for PlanarArm {
    fn name(&self) -> &str {
        "planar-2r"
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
        let p1 = Vector3::new(self.l1 * q[0].cos(), 0.0, self.l1 * q[0].sin());
        let p2 = p1 + Vector3::new(self.l2 * (q[0] + q[1]).cos(), 0.0, self.l2 * (q[0] + q[1]).sin());
        let iso = |p: Vector3<f64>| Isometry3::from_parts(Translation3::from(p), UnitQuaternion::identity());
        Ok(LinkPoses { links: vec![iso(p1), iso(p2)], flange: iso(p2), end_effector: iso(p2) })
    }
    fn ik(&self, _t: &Pose, _seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        Err(IkError::Robot(RobotError::Unsupported("ik")))
    }
    fn jacobian(&self, _q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
        Err(RobotError::Unsupported("jacobian"))
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        let (m1, m2, l1, l2) = (self.m1, self.m2, self.l1, self.l2);
        let c2 = q[1].cos();
        let s2 = q[1].sin();
        let m11 = m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2);
        let m12 = m2 * (l2 * l2 + l1 * l2 * c2);
        let m22 = m2 * l2 * l2;
        let h = m2 * l1 * l2 * s2;
        tau[0] = m11 * qdd[0] + m12 * qdd[1] - h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
        tau[1] = m12 * qdd[0] + m22 * qdd[1] + h * qd[0] * qd[0];
        if terms.gravity {
            tau[0] += (m1 + m2) * G * l1 * q[0].cos() + m2 * G * l2 * (q[0] + q[1]).cos();
            tau[1] += m2 * G * l2 * (q[0] + q[1]).cos();
        }
        if terms.friction {
            for j in 0..2 {
                tau[j] += self.friction[j].torque(qd[j]);
            }
        }
        Ok(())
    }
    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        Vec::new()
    }
}

/// One linear constraint `a·b_i + c·b_{i+1} ≤ h` of stage i.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub stage: usize,
    pub a: f64,
    pub c: f64,
    pub h: f64,
}

/// The midpoint formulation's rows, built independently from path_dynamics.
pub fn midpoint_rows(robot: &dyn RobotModel, path: &JointPath) -> Vec<Row> {
    midpoint_rows_with(robot, path, robot.limits())
}

/// [`midpoint_rows`] with other limits than the robot's.
pub fn midpoint_rows_with(robot: &dyn RobotModel, path: &JointPath, limits: &rpar_sdk::Limits) -> Vec<Row> {
    let n = path.n_segments();
    let ds = 1.0 / n as f64;
    let lim = limits.joints().to_vec();
    let mut rows = Vec::new();
    for i in 0..n {
        let r = 2 * i + 1;
        let pd = robot.path_dynamics(path.q().row(r), path.dq().row(r), path.ddq().row(r)).unwrap();
        for j in 0..robot.dof() {
            // τ = m (y − x)/(2Δs) + c (x + y)/2 + g
            let a = -pd.m[j] / (2.0 * ds) + pd.c[j] / 2.0;
            let c = pd.m[j] / (2.0 * ds) + pd.c[j] / 2.0;
            rows.push(Row { stage: i, a, c, h: lim[j].torque_max - pd.g[j] });
            rows.push(Row { stage: i, a: -a, c: -c, h: pd.g[j] - lim[j].torque_min });
            let d = path.dq().row(r)[j];
            rows.push(Row { stage: i, a: d * d / 2.0, c: d * d / 2.0, h: lim[j].velocity_max.powi(2) });
        }
    }
    rows
}

/// The grid-point formulation's rows (TOPP-RA).
pub fn grid_rows(robot: &dyn RobotModel, path: &JointPath) -> Vec<Row> {
    let n = path.n_segments();
    let ds = 1.0 / n as f64;
    let lim = robot.limits().joints().to_vec();
    let mut rows = Vec::new();
    for i in 0..=n {
        let r = 2 * i;
        let pd = robot.path_dynamics(path.q().row(r), path.dq().row(r), path.ddq().row(r)).unwrap();
        for j in 0..robot.dof() {
            let d = path.dq().row(r)[j];
            let vm2 = lim[j].velocity_max.powi(2);
            if i < n {
                // τ = m (y − x)/(2Δs) + c x + g
                let a = -pd.m[j] / (2.0 * ds) + pd.c[j];
                let c = pd.m[j] / (2.0 * ds);
                rows.push(Row { stage: i, a, c, h: lim[j].torque_max - pd.g[j] });
                rows.push(Row { stage: i, a: -a, c: -c, h: pd.g[j] - lim[j].torque_min });
                rows.push(Row { stage: i, a: d * d, c: 0.0, h: vm2 });
            } else {
                rows.push(Row { stage: n - 1, a: 0.0, c: d * d, h: vm2 });
            }
        }
    }
    rows
}

/// min Σ t_i  s.t.  t_i (c_i + c_{i+1}) ≥ 2Δs, c_i² ≤ b_i, rows, b ≥ 0,
/// b_0 = b_start, b_N = b_end: the exact optimum of the discretised problem.
pub fn exact_duration(n: usize, rows: &[Row], b_start: f64, b_end: f64) -> f64 {
    exact_solution(n, rows, b_start, b_end).0
}

/// [`exact_duration`] and the optimal b_0 … b_N.
pub fn exact_solution(n: usize, rows: &[Row], b_start: f64, b_end: f64) -> (f64, Vec<f64>) {
    let nb = n + 1;
    let (ib, ic, it) = (0, nb, 2 * nb);
    let nvar = 2 * nb + n;
    let (mut ri, mut ci, mut vv, mut rhs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0usize;
    let put = |r: usize, c: usize, v: f64, ri: &mut Vec<usize>, ci: &mut Vec<usize>, vv: &mut Vec<f64>| {
        ri.push(r);
        ci.push(c);
        vv.push(v);
    };
    let mut cones = Vec::new();
    // Zero cone: b_0 = b_start, b_N = b_end.
    put(row, ib, 1.0, &mut ri, &mut ci, &mut vv);
    rhs.push(b_start);
    row += 1;
    put(row, ib + n, 1.0, &mut ri, &mut ci, &mut vv);
    rhs.push(b_end);
    row += 1;
    cones.push(SupportedConeT::ZeroConeT(2));
    // Non-negative: rows and b ≥ 0.
    let start_nn = row;
    for r in rows {
        // Rows scaled to unit largest coefficient: the interior-point method
        // then reaches full accuracy (unscaled torque rows of 1e4 next to
        // velocity rows of 1 end at AlmostSolved).
        let scale = r.a.abs().max(r.c.abs());
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let r = Row { stage: r.stage, a: r.a / scale, c: r.c / scale, h: r.h / scale };
        if r.a != 0.0 {
            put(row, ib + r.stage, r.a, &mut ri, &mut ci, &mut vv);
        }
        if r.c != 0.0 {
            put(row, ib + r.stage + 1, r.c, &mut ri, &mut ci, &mut vv);
        }
        rhs.push(r.h);
        row += 1;
    }
    for i in 0..nb {
        put(row, ib + i, -1.0, &mut ri, &mut ci, &mut vv);
        rhs.push(0.0);
        row += 1;
    }
    cones.push(SupportedConeT::NonnegativeConeT(row - start_nn));
    // c_i² ≤ b_i: (b_i + 1, 2 c_i, b_i − 1) ∈ SOC(3).
    for i in 0..nb {
        put(row, ib + i, -1.0, &mut ri, &mut ci, &mut vv);
        rhs.push(1.0);
        put(row + 1, ic + i, -2.0, &mut ri, &mut ci, &mut vv);
        rhs.push(0.0);
        put(row + 2, ib + i, -1.0, &mut ri, &mut ci, &mut vv);
        rhs.push(-1.0);
        row += 3;
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    // t_i (c_i + c_{i+1}) ≥ 2Δs: (t + C, 2√(2Δs), t − C) ∈ SOC(3).
    let w = (2.0 / n as f64).sqrt();
    for i in 0..n {
        put(row, it + i, -1.0, &mut ri, &mut ci, &mut vv);
        put(row, ic + i, -1.0, &mut ri, &mut ci, &mut vv);
        put(row, ic + i + 1, -1.0, &mut ri, &mut ci, &mut vv);
        rhs.push(0.0);
        rhs.push(2.0 * w);
        put(row + 2, it + i, -1.0, &mut ri, &mut ci, &mut vv);
        put(row + 2, ic + i, 1.0, &mut ri, &mut ci, &mut vv);
        put(row + 2, ic + i + 1, 1.0, &mut ri, &mut ci, &mut vv);
        rhs.push(0.0);
        row += 3;
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    let a = CscMatrix::new_from_triplets(row, nvar, ri, ci, vv);
    let p = CscMatrix::new_from_triplets(nvar, nvar, vec![], vec![], vec![]);
    let mut q = vec![0.0; nvar];
    for i in 0..n {
        q[it + i] = 1.0;
    }
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        max_iter: 400,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings).unwrap();
    solver.solve();
    let st = solver.solution.status;
    assert!(matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved), "clarabel: {st:?}");
    // The duration of the solver's b with the ends exactly as prescribed:
    // its objective Σ t_i carries the ends' equality residual (≈ 1e-8 on
    // b_0 = 0 is ≈ 1e-4 on √b_0, and 1e-5 s on the first segment's time).
    let mut b = solver.solution.x[ib..ib + nb].to_vec();
    b[0] = b_start;
    b[n] = b_end;
    for v in &mut b[1..n] {
        *v = v.max(0.0);
    }
    let duration = b.windows(2).map(|p| 2.0 / n as f64 / (p[0].sqrt() + p[1].sqrt())).sum();
    (duration, b)
}
