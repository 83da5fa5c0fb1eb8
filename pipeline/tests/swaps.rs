//! Providers swapped by id give the expected results, and the κ ladder and
//! the §4.5.3 loop reuse one prepared path (issue "Swappable for real").
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::{limits_with_velocity, scorbot, torque_bound_path};
use rpar_optim_logbarrier::LogBarrierOptimizer;
use rpar_pipeline::plan::{PlanReport, repo_assets_root, run_plan_with};
use rpar_pipeline::tuning::{TuningConfig, tune};
use rpar_pipeline::SimConfig;
use rpar_sdk::optimizer::KAPPA_TAU_LADDER;
use rpar_sdk::robot::LinkGeometry;
use rpar_sdk::{
    DynamicsTerms, Friction, IkError, JointVector, Limits, LinkPoses, Optimizer, OptimizerParams, PathDynamics, Pose,
    ProviderConfig, RobotError, RobotModel, Selection,
};

fn plan(task: &str, overrides: Selection) -> PlanReport {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let run = RUNS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("rpar-swap-{}-{task}-{run}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let registry = rpar_builtins::builtin_registry(&repo_assets_root());
    let path: PathBuf = repo_assets_root().join("tasks").join(task);
    let r = run_plan_with(&path, &dir, &registry, &overrides).unwrap_or_else(|e| panic!("{task}: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    r
}

fn using(id: &str) -> Selection {
    Selection::default().select(id, ProviderConfig::default()).unwrap()
}

#[test]
fn case_ii_with_the_natural_cubic_differs_from_the_default_and_passes_its_checks() {
    let default = plan("case2-s-curve.ron", Selection::default());
    let natural = plan("case2-s-curve.ron", using("interp/natural-cubic"));
    assert_eq!(default.providers[2], "interp/clamped-cubic");
    assert_eq!(natural.providers[2], "interp/natural-cubic");
    assert!(natural.checks.passed, "{:?}", natural.checks.issues);
    let (a, b) = (default.duration_s.unwrap(), natural.duration_s.unwrap());
    eprintln!("case II: T = {a:.6} s (clamped-cubic β ends), {b:.6} s (natural-cubic)");
    assert!((a - b).abs() > 1e-6, "the interpolator's orientation profile changes the plan: {a} vs {b}");
}

#[test]
fn case_ii_with_the_scorbot_from_its_urdf_gives_the_presets_duration() {
    let preset = plan("case2-s-curve.ron", Selection::default());
    let urdf = repo_assets_root().join("robots/scorbot-er7/robot.urdf");
    let from_urdf = Selection::default().select("robot/serial-chain", ProviderConfig::default().with("path", &urdf.display().to_string())).unwrap();
    let data = plan("case2-s-curve.ron", from_urdf);
    assert_eq!(data.providers[0], "robot/serial-chain");
    assert!(data.checks.passed, "{:?}", data.checks.issues);
    let (a, b) = (preset.duration_s.unwrap(), data.duration_s.unwrap());
    eprintln!("case II: preset T = {a:.12} s, URDF T = {b:.12} s");
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
}

#[test]
fn case_i_with_reachability_is_no_faster_than_the_certified_lower_bound() {
    let barrier = plan("case1-pick-and-place.ron", Selection::default());
    let reach = plan("case1-pick-and-place.ron", using("optimizer/reachability"));
    assert_eq!(reach.providers[3], "optimizer/reachability");
    // The tightest certified bound: that of the smallest κ of the ladder.
    let lb = barrier.kappa_table.iter().filter_map(|r| r.lower_bound_s).chain(barrier.lower_bound_s).fold(f64::NEG_INFINITY, f64::max);
    assert!(lb > 0.0, "the log-barrier certifies a bound");
    let t = reach.duration_s.unwrap();
    eprintln!("case I: reachability T = {t:.6} s, log-barrier T = {:.6} s, certified bound {lb:.6} s", barrier.duration_s.unwrap());
    assert!(t >= lb - 1e-9, "reachability {t} below the certified bound {lb}");
}

/// The Scorbot preset counting its path-coefficient evaluations.
struct Counting<R> {
    inner: R,
    samples: AtomicUsize,
}

impl<R: RobotModel> RobotModel for Counting<R> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn limits(&self) -> &Limits {
        self.inner.limits()
    }
    fn friction(&self) -> &[Friction] {
        self.inner.friction()
    }
    fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        self.inner.fk(q)
    }
    fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
        self.inner.ik(target, seed)
    }
    fn jacobian(&self, q: &[f64]) -> Result<nalgebra::DMatrix<f64>, RobotError> {
        self.inner.jacobian(q)
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
        self.inner.rnea(q, qd, qdd, terms, tau)
    }
    fn collision_geometry(&self) -> Vec<LinkGeometry> {
        self.inner.collision_geometry()
    }
    fn mass_matrix(&self, q: &[f64]) -> Result<nalgebra::DMatrix<f64>, RobotError> {
        self.inner.mass_matrix(q)
    }
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<JointVector, RobotError> {
        self.inner.forward_dynamics(q, qd, tau)
    }
    fn path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Result<PathDynamics, RobotError> {
        self.samples.fetch_add(1, Ordering::Relaxed);
        self.inner.path_dynamics(q, dq, ddq)
    }
    fn fill_path_dynamics(&self, q: &[f64], dq: &[f64], ddq: &[f64], out: &mut PathDynamics) -> Result<(), RobotError> {
        self.samples.fetch_add(1, Ordering::Relaxed);
        self.inner.fill_path_dynamics(q, dq, ddq, out)
    }
}

#[test]
fn the_ladder_and_the_tuning_loop_evaluate_the_path_dynamics_once_per_path() {
    let robot = Counting { inner: scorbot(), samples: AtomicUsize::new(0) };
    let path = torque_bound_path(100);
    let limits = limits_with_velocity(&robot, 5.0);
    let opt = LogBarrierOptimizer;
    // One solve: the samples of one pass over the path.
    opt.optimize(&robot, &path, &limits, &OptimizerParams::default()).unwrap();
    let per_pass = robot.samples.swap(0, Ordering::Relaxed);
    assert!(per_pass >= path.n_segments(), "one pass evaluates every midpoint: {per_pass}");
    // The ladder on one prepared context: one pass for five κ.
    let mut context = opt.prepare(&robot, &path, &limits).unwrap();
    let durations: Vec<f64> = KAPPA_TAU_LADDER
        .iter()
        .map(|&kappa_tau| context.solve(&OptimizerParams { kappa_tau, ..OptimizerParams::default() }).unwrap().duration)
        .collect();
    assert_eq!(robot.samples.swap(0, Ordering::Relaxed), per_pass, "the ladder evaluated the path once");
    // Each prepared solve is the one-shot solve.
    for (&kappa_tau, d) in KAPPA_TAU_LADDER.iter().zip(&durations) {
        let direct = opt.optimize(&robot, &path, &limits, &OptimizerParams { kappa_tau, ..OptimizerParams::default() }).unwrap();
        assert_eq!(direct.duration, *d, "κ_τ = {kappa_tau}");
    }
    robot.samples.store(0, Ordering::Relaxed);
    // The tuning loop over the ladder (several gain tries per κ): one pass.
    let config = TuningConfig { sim: SimConfig { control_period: 1e-3, ..SimConfig::for_robot(&robot) }, ..TuningConfig::default() };
    let report = tune(&robot, &opt, &path, &limits, &config, None).unwrap();
    assert!(report.attempts.len() > 1, "the loop tried several settings");
    assert_eq!(robot.samples.load(Ordering::Relaxed), per_pass, "{} attempts, one path-dynamics pass", report.attempts.len());
}
