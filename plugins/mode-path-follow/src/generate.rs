//! The documented generator of the shipped case-study task files
//! (`assets/tasks/case2-s-curve.ron`, `assets/tasks/case3-circle.ron`).
//! Deterministic: fixed ChaCha8 seeds. `examples/generate_tasks.rs` writes
//! the files; a test checks the shipped copies equal the generator output.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::check::Obstacle;
use rpar_sdk::ArmPlane;
use crate::synth::{GroundTruth, cfv_sweep, probe_rotation, trace};
use crate::section::{PathFollowSection, ScriptStep};
use crate::task::{PathFollowTask, TaskLaw, TaskPlan, TaskSimulation, TaskTuning};

/// Trace noise σ per coordinate (m).
pub const TRACE_SIGMA: f64 = 0.0015;

fn mm(p: &Point3<f64>) -> [f64; 3] {
    let r = |v: f64| (v * 1e4).round() / 10.0;
    [r(p.x), r(p.y), r(p.z)]
}

fn axis(plane: &ArmPlane, p: &Point3<f64>, n: &Vector3<f64>, gamma_deg: f64) -> [f64; 3] {
    let q = probe_rotation(plane, p, n, gamma_deg.to_radians()).unwrap_or_default();
    let z = q * Vector3::z();
    let r = |v: f64| (v * 1e6).round() / 1e6;
    [r(z.x), r(z.y), r(z.z)]
}

/// Script: pick interior control points at `u`, frame above the start,
/// orient every control point (start, interior, end) with tilts `gamma_deg`.
fn script(gt: &GroundTruth, plane: &ArmPlane, interior_u: &[f64], gamma_deg: &[f64]) -> Vec<ScriptStep> {
    let mut s: Vec<ScriptStep> = interior_u.iter().map(|&u| ScriptStep::Pick { tip_mm: mm(&gt.point(u)) }).collect();
    s.push(ScriptStep::Next);
    s.push(ScriptStep::Frame { tip_mm: mm(&(gt.point(0.0) + gt.normal(0.0) * 0.08)) });
    let all_u: Vec<f64> = std::iter::once(0.0).chain(interior_u.iter().copied()).chain(std::iter::once(1.0)).collect();
    for (u, g) in all_u.iter().zip(gamma_deg) {
        let p = gt.point(*u);
        s.push(ScriptStep::Orient { tip_mm: mm(&p), axis: axis(plane, &p, &gt.normal(*u), *g) });
    }
    s
}

/// The Scorbot's arm plane (D-H base at the origin, kδ = +35 mm for Table 6-1).
pub fn scorbot_plane() -> ArmPlane {
    ArmPlane { base: Isometry3::identity(), lateral_offset: 0.035 }
}

fn trace_mm(gt: &GroundTruth, seed: u64) -> Vec<[f64; 3]> {
    trace(gt, 300, TRACE_SIGMA, seed).iter().map(mm).collect()
}

/// The `Task(...)` around a section: Scorbot ER-VII (the mode maps poses
/// onto its 5-DOF wrist), log-barrier TOPP at κ = (0.631, 2.51) (§6.4.2),
/// N = 100, 10 ms program period; simulated at a 1 ms control period with
/// PD + gravity feed-forward (the shoulder holds the arm at ≈ its 10 N·m
/// bound: plain PD needs a gravity-sized error and halts at m_u ≈ 1.001 up
/// to κ_τ = 40), §4.5.3 loop over κ_τ = 0.631, 2.51 and beyond the thesis
/// ladder 10, 40 (case III completes only at κ_τ = 10).
fn task(name: &str, mode_section: PathFollowSection) -> PathFollowTask {
    // The case studies' cells replay the tracing hand through the synthetic cameras
    // (assets/cells/case2/, case3/; the recordings come from tests/tracker_loop).
    let case = name.split('-').next().unwrap_or(name);
    PathFollowTask {
        name: name.into(),
        robot: "robot/scorbot-er7".into(),
        cell: Some(format!("../cells/{case}/cell.ron")),
        mode: "mode/path-following".into(),
        mode_options: BTreeMap::new(),
        interpolator: None,
        optimizer: Some("optimizer/log-barrier".into()),
        mode_section,
        plan: TaskPlan { segments: 100, kappa_tau: 0.631, kappa_v: 2.51, ladder: true, period_s: 0.01 },
        simulation: TaskSimulation {
            control_period_s: Some(0.001),
            law: TaskLaw::PdGravity,
            tuning: TaskTuning { enabled: true, tries_per_kappa: 5, kappa_ladder: Some(vec![0.631, 2.51, 10.0, 40.0]) },
        },
    }
}

/// Case II (§6.4): the spatial S-curve on a cylindrical surface.
pub fn case2() -> PathFollowTask {
    let gt = s_curve();
    let plane = scorbot_plane();
    let interior = [0.25, 0.5, 0.75];
    let gamma = [15.0, 10.0, 5.0, 0.0, -6.0];
    task("case2-s-curve", PathFollowSection {
        description: "Case study II (§6.4): spatial S-shaped curve on a curved (cylindrical) surface; 5 control points incl. start and end".into(),
        cfv_radius_mm: 60.0,
        tool_radius_mm: 12.0,
        alpha_deg: 30.0,
        n_s: 200,
        ik_seed_deg: ik_seed(),
        obstacles_si: Vec::new(),
        obstacles_mm: Vec::new(),
        generator: format!("rpar_mode_path_follow::generate::case2 (trace: 301 samples, σ = {} mm Gaussian, ChaCha8 seed 2; CFV sweep: 41 stations × heights 0–280 mm)", TRACE_SIGMA * 1e3),
        trace_mm: trace_mm(&gt, 2),
        cfv_sweep_mm: cfv_sweep(&gt, 40, 0.28, 0.04, 0.35).iter().map(mm).collect(),
        script: script(&gt, &plane, &interior, &gamma),
        ground_truth: Some(gt),
    })
}

/// The IK seed of the case studies (deg): elbow up, tool down.
pub fn ik_seed() -> Vec<f64> {
    vec![0.0, -80.0, 60.0, 70.0, 0.0]
}

/// Ground truth of case II.
pub fn s_curve() -> GroundTruth {
    GroundTruth::SCurveOnCylinder { x0_mm: 205.0, length_mm: 100.0, amplitude_mm: 40.0, cylinder_radius_mm: 250.0, axis_height_mm: 50.0 }
}

/// Ground truth of case III.
pub fn circle() -> GroundTruth {
    GroundTruth::Circle { centre_mm: [250.0, 0.0, 300.0], radius_mm: 50.0, start_deg: 180.0 }
}

/// Obstacles of case III: a post above the near side of the circle and the
/// raised edge (a wall) beyond its far side.
pub fn case3_obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle::Sphere { centre: Point3::new(0.205, -0.03, 0.43), radius: 0.025 },
        Obstacle::Cuboid { pose: Isometry3::translation(0.335, 0.0, 0.33), half_extents: Vector3::new(0.015, 0.08, 0.03) },
    ]
}

/// Case III (§6.5): the circle with an obstacle and an edge to avoid. The
/// session first leaves a collision between control points, then fixes it
/// in the modification mode (Fig. 6.9).
///
/// The session was recorded with natural-cubic orientation profiles (free
/// β slope at the ends): with the clamped scheme's zero end slopes the tool
/// meets the post near the start, so the task names `interp/natural-cubic`.
pub fn case3() -> PathFollowTask {
    let gt = circle();
    let plane = scorbot_plane();
    let interior = [0.25, 0.5, 0.75];
    let gamma = [15.0, 5.0, -12.0, 5.0, 15.0];
    let mut s = script(&gt, &plane, &interior, &gamma);
    // Modification: redefine the orientations next to the post.
    for u in [0.125, 0.875] {
        let p = gt.point(u);
        s.push(ScriptStep::Insert { tip_mm: mm(&p), axis: axis(&plane, &p, &gt.normal(u), 22.0) });
    }
    let mut t = task("case3-circle", PathFollowSection {
        description: "Case study III (§6.5): circular curve on a plate with a post above it and a raised edge beyond it".into(),
        cfv_radius_mm: 60.0,
        tool_radius_mm: 12.0,
        alpha_deg: 30.0,
        n_s: 200,
        ik_seed_deg: ik_seed(),
        obstacles_si: case3_obstacles(),
        obstacles_mm: Vec::new(),
        generator: format!("rpar_mode_path_follow::generate::case3 (trace: 301 samples, σ = {} mm Gaussian, ChaCha8 seed 3; CFV sweep: 41 stations × heights 0–280 mm)", TRACE_SIGMA * 1e3),
        trace_mm: trace_mm(&gt, 3),
        cfv_sweep_mm: cfv_sweep(&gt, 40, 0.28, 0.04, 0.35).iter().map(mm).collect(),
        script: s,
        ground_truth: Some(gt),
    });
    t.interpolator = Some("interp/natural-cubic".into());
    t
}
