//! What planning produced, in the viewport: the path coloured by its check
//! result (§4.3: red where it leaves the CFV or collides), the planned and
//! the simulated end-effector traces (Fig. 4.10), the robot following the
//! probe (last feasible pose kept when out of reach, §3.3.2.2) or playing
//! the simulation back with the link of largest m_u highlighted (§4.5.2).

use bevy::color::palettes::css;
use bevy::prelude::*;
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use rpar_sdk::{Frame, Pose, RobotModel};

use crate::frames;
use crate::interaction::ProbeState;
use crate::providers::Providers;
use crate::replan::{PlanOutcome, PlanState};
use crate::robot_view::{LinkHighlight, RobotConfiguration};

/// Draws plans and drives the robot's configuration.
pub struct PlanViewPlugin;

impl Plugin for PlanViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Playback>()
            .init_resource::<ProbeFollow>()
            .init_resource::<TraceRendering>()
            .add_systems(Update, toggle_trace_rendering)
            // The robot follows this frame's probe pose, never last frame's.
            .add_systems(Update, (advance_playback, drive_robot).chain().after(crate::interaction::ProbeInput));
        if app.is_plugin_added::<bevy::gizmos::GizmoPlugin>() {
            app.add_systems(Update, draw_plan);
        }
    }
}

/// Playback of the simulated (or, without a simulation, the planned) trajectory.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct Playback {
    /// Show the trajectory instead of following the probe.
    pub active: bool,
    /// Time advances.
    pub playing: bool,
    /// Trajectory time (s).
    pub time: f64,
    /// Playback speed (1 = real time).
    pub speed: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self { active: false, playing: false, time: 0.0, speed: 1.0 }
    }
}

impl Playback {
    /// Starts from the beginning.
    pub fn restart(&mut self) {
        self.active = true;
        self.playing = true;
        self.time = 0.0;
    }
}

/// How the simulated trace is drawn (§4.5.1, Fig. 4.10): all of it in the
/// scene, or growing behind the end-effector as the playback runs. `T`
/// toggles.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceRendering {
    /// The whole simulated trace (Fig. 4.10(a)).
    #[default]
    Whole,
    /// Up to the playback time (Fig. 4.10(b)).
    Gradual,
}

fn toggle_trace_rendering(keys: Option<Res<ButtonInput<KeyCode>>>, mut mode: ResMut<TraceRendering>) {
    if keys.is_some_and(|k| k.just_pressed(KeyCode::KeyT)) {
        *mode = match *mode {
            TraceRendering::Whole => TraceRendering::Gradual,
            TraceRendering::Gradual => TraceRendering::Whole,
        };
    }
}

/// Whether the robot reaches the probe (§3.3.2.2).
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct ProbeFollow {
    /// The last probe tip had an IK solution.
    pub reachable: bool,
    /// Why not, when it had none.
    pub reason: Option<String>,
}

/// The current result, if one is current.
pub fn current_outcome(state: &PlanState) -> Option<&PlanOutcome> {
    state.current.as_ref().and_then(|(_, r)| r.as_ref().ok())
}

/// The end-effector pose used to follow a probe tip: the tool axis straight
/// down and x radial, the pose the pick-and-place mode plans with.
pub fn follow_pose(tip: &Point3<f64>) -> Pose {
    let radial = Vector3::new(tip.x, tip.y, 0.0).try_normalize(1e-9).unwrap_or_else(Vector3::x);
    let z = -Vector3::z();
    let y = z.cross(&radial);
    let r = Rotation3::from_basis_unchecked(&[radial, y, z]);
    Pose::new(Frame::Base, Frame::EndEffector, Isometry3::from_parts(tip.coords.into(), UnitQuaternion::from_rotation_matrix(&r)))
}

fn advance_playback(time: Res<Time>, state: Res<PlanState>, mut playback: ResMut<Playback>) {
    if !playback.playing {
        return;
    }
    let Some(end) = current_outcome(&state).and_then(|o| o.trajectory()).map(|t| t.duration) else {
        return;
    };
    let dt = time.delta_secs_f64() * playback.speed;
    playback.time += dt;
    if playback.time >= end {
        playback.time = end;
        playback.playing = false;
    }
}

/// q at `t` on a table sampled every `period` (linear between samples).
fn sample_table(rows: &rpar_sdk::JointTable, period: f64, t: f64) -> Option<Vec<f64>> {
    let n = rows.rows();
    if n == 0 || period.is_nan() || period <= 0.0 {
        return None;
    }
    let x = (t / period).clamp(0.0, (n - 1) as f64);
    let (i, f) = (x.floor() as usize, x.fract());
    let a = rows.row(i);
    let b = rows.row((i + 1).min(n - 1));
    Some(a.iter().zip(b).map(|(a, b)| a + f * (b - a)).collect())
}

/// q at `t` of a trajectory on its grid time stamps (linear between them).
fn trajectory_q(traj: &rpar_sdk::Trajectory, t: f64) -> Option<Vec<f64>> {
    let k = traj.t.partition_point(|&x| x <= t).clamp(1, traj.t.len().max(2) - 1);
    let (t0, t1) = (*traj.t.get(k - 1)?, *traj.t.get(k)?);
    let f = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 0.0 };
    let (a, b) = (traj.q.row(k - 1), traj.q.row(k));
    Some(a.iter().zip(b).map(|(a, b)| a + f * (b - a)).collect())
}

/// The simulation step at playback time `t`.
fn sim_step(sim: &rpar_pipeline::SimReport, t: f64) -> usize {
    ((t / sim.period).floor().max(0.0) as usize).min(sim.steps().saturating_sub(1))
}

fn drive_robot(
    providers: Res<Providers>,
    state: Res<PlanState>,
    playback: Res<Playback>,
    probe: Res<ProbeState>,
    mut config: ResMut<RobotConfiguration>,
    mut follow: ResMut<ProbeFollow>,
    mut highlight: ResMut<LinkHighlight>,
) {
    let Some(robot) = providers.robot() else {
        return;
    };
    let outcome = current_outcome(&state);
    if playback.active {
        let sim = outcome.and_then(|o| o.simulation());
        let q = match (sim, outcome.and_then(|o| o.trajectory())) {
            (Some(sim), _) if sim.steps() > 0 => sample_table(&sim.q, sim.period, playback.time),
            (_, Some(traj)) => trajectory_q(traj, playback.time),
            _ => None,
        };
        // The joint with the largest m_u at this instant (eq. 4.26).
        let hot = sim.filter(|s| s.steps() > 0).map(|s| {
            let k = sim_step(s, playback.time);
            (s.mu_joint.get(k).copied().unwrap_or(0), s.mu.get(k).copied().unwrap_or(0.0))
        });
        let new_highlight = LinkHighlight(hot.map(|(j, mu)| (j + 1, mu)));
        if *highlight != new_highlight {
            *highlight = new_highlight;
        }
        if let Some(q) = q.filter(|q| q.len() == robot.dof()) {
            config.0 = q;
        }
        return;
    }
    if highlight.0.is_some() {
        highlight.0 = None;
    }
    let Some(pose) = probe.pose.as_ref().filter(|p| !p.stale && p.tip.parent == Frame::Base) else {
        return;
    };
    if !probe.is_changed() {
        return;
    }
    follow_probe(robot.as_ref(), &pose.tip_position(), &mut config, &mut follow);
}

/// Moves the configuration to the IK solution of the probe tip nearest the
/// present one; out of reach, the last feasible configuration stays.
pub fn follow_probe(robot: &dyn RobotModel, tip: &Point3<f64>, config: &mut RobotConfiguration, follow: &mut ProbeFollow) {
    let seed = if config.0.len() == robot.dof() { config.0.clone() } else { vec![0.0; robot.dof()] };
    match robot.ik(&follow_pose(tip), &seed) {
        Ok(solutions) if !solutions.is_empty() => {
            config.0 = solutions[0].iter().copied().collect();
            *follow = ProbeFollow { reachable: true, reason: None };
        }
        Ok(_) => *follow = ProbeFollow { reachable: false, reason: Some("no IK solution inside the joint ranges".into()) },
        Err(e) => *follow = ProbeFollow { reachable: false, reason: Some(e.to_string()) },
    }
}

/// The end-effector at every row of a joint table (`None` where FK fails).
fn ee_points(robot: &dyn RobotModel, rows: &rpar_sdk::JointTable) -> Vec<Option<Vec3>> {
    (0..rows.rows()).map(|i| robot.fk(rows.row(i)).ok().map(|p| frames::vector(&p.end_effector.translation.vector))).collect()
}

/// At most about `max_points` of the first `upto` points, evenly strided.
fn ee_trace(points: &[Option<Vec3>], upto: usize, max_points: usize) -> Vec<Vec3> {
    let n = points.len().min(upto);
    let stride = (n / max_points.max(1)).max(1);
    points[..n].iter().step_by(stride).filter_map(|p| *p).collect()
}

/// The EE traces of the result drawn, computed once per result (not per frame).
#[derive(Default)]
struct TraceCache {
    /// Which result and robot they belong to.
    key: Option<(usize, usize)>,
    planned: Vec<Option<Vec3>>,
    simulated: Vec<Option<Vec3>>,
}

fn draw_plan(
    mut gizmos: Gizmos,
    providers: Res<Providers>,
    state: Res<PlanState>,
    playback: Res<Playback>,
    rendering: Res<TraceRendering>,
    mut traces: Local<TraceCache>,
) {
    // A result for an older request is drawn grey: never as current.
    if state.current.is_none()
        && let Some((_, Ok(old))) = &state.previous
        && let Some(r) = &old.replan
    {
        gizmos.linestrip(r.samples.poses.iter().map(|p| frames::vector(&p.translation())), css::GRAY);
    }
    let Some(outcome) = current_outcome(&state) else {
        return;
    };
    let Some(replan) = &outcome.replan else {
        return;
    };
    // The path, red on every stretch with a check issue, orange where no
    // timing meets the robot's bounds.
    let issues = &replan.samples.issues;
    let bad = |s: f64| issues.iter().any(|i| i.covers(s));
    let infeasible = |s: f64| replan.infeasible.as_ref().is_some_and(|i| s >= i.s_start - 1e-12 && s <= i.s_end + 1e-12);
    for (k, w) in replan.samples.poses.windows(2).enumerate() {
        let s = replan.samples.s.get(k).copied().unwrap_or(0.0);
        let c = if bad(s) {
            css::RED
        } else if infeasible(s) {
            css::ORANGE
        } else {
            css::LIME
        };
        gizmos.line(frames::vector(&w[0].translation()), frames::vector(&w[1].translation()), c);
    }
    let Some(robot) = providers.robot() else {
        return;
    };
    draw_self_collision(&mut gizmos, robot.as_ref(), replan);
    let key = (std::sync::Arc::as_ptr(replan) as usize, std::sync::Arc::as_ptr(&robot) as *const () as usize);
    if traces.key != Some(key) {
        *traces = TraceCache {
            key: Some(key),
            planned: outcome.trajectory().map(|t| ee_points(robot.as_ref(), &t.q)).unwrap_or_default(),
            simulated: outcome.simulation().map(|s| ee_points(robot.as_ref(), &s.q)).unwrap_or_default(),
        };
    }
    if outcome.trajectory().is_some() {
        gizmos.linestrip(ee_trace(&traces.planned, usize::MAX, 400), css::AQUA);
    }
    if let Some(sim) = outcome.simulation() {
        let upto = match *rendering {
            TraceRendering::Gradual if playback.active => sim_step(sim, playback.time) + 1,
            _ => usize::MAX,
        };
        draw_simulated_trace(&mut gizmos, &traces.simulated, upto, sim.period, outcome.execution());
    }
}

/// The simulated EE trace, red over every time range where the executed
/// motion violates a check (issue 18), with a red ball at each deepest point.
fn draw_simulated_trace(gizmos: &mut Gizmos, points: &[Option<Vec3>], upto: usize, period: f64, execution: Option<&rpar_sdk::mode::MotionCheck>) {
    let n = points.len().min(upto);
    let stride = (n / 400).max(1);
    let issues = execution.map(|c| c.issues.as_slice()).unwrap_or_default();
    let bad = |k: usize| {
        let t = k as f64 * period;
        issues.iter().any(|i| t >= i.t_start - period && t <= i.t_end + period)
    };
    let mut k = 0;
    while k + 1 < n {
        let next = (k + stride).min(n - 1);
        if let (Some(a), Some(b)) = (points[k], points[next]) {
            gizmos.line(a, b, if bad(k) || bad(next) { css::RED } else { css::FUCHSIA });
        }
        k = next;
    }
    for i in issues {
        let k = ((i.t_deepest / period).round().max(0.0) as usize).min(points.len().saturating_sub(1));
        if k < n
            && let Some(p) = points.get(k).copied().flatten()
        {
            gizmos.sphere(Isometry3d::from_translation(p), 0.012, css::RED);
        }
    }
}

/// The robot at the first self-colliding sample of a failed path, as a
/// grey skeleton with the two colliding links red (§4.3, Fig. 4.7).
fn draw_self_collision(gizmos: &mut Gizmos, robot: &dyn RobotModel, replan: &rpar_pipeline::plan::Replan) {
    let Some((issue, (a, b))) = replan.samples.issues.iter().find_map(|i| match i.reason {
        rpar_sdk::mode::IssueReason::SelfCollision { link_a, link_b } => Some((i, (link_a, link_b))),
        _ => None,
    }) else {
        return;
    };
    let Some(q) = &replan.samples.q else {
        return;
    };
    let k = replan.samples.s.partition_point(|&s| s < issue.s_start).min(q.rows().saturating_sub(1));
    let Ok(poses) = robot.fk(q.row(k)) else {
        return;
    };
    // Frame 0 is the base; link i's shape hangs on frame i, up to frame i + 1.
    let mut frames_b: Vec<Vec3> = vec![Vec3::ZERO];
    frames_b.extend(poses.links.iter().map(|l| frames::vector(&l.translation.vector)));
    frames_b.push(frames::vector(&poses.end_effector.translation.vector));
    for (i, w) in frames_b.windows(2).enumerate() {
        let hit = i == a || i == b;
        gizmos.line(w[0], w[1], if hit { css::RED } else { css::SILVER });
        if hit {
            gizmos.sphere(Isometry3d::from_translation(w[0]), 0.02, css::RED);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follow_pose_points_the_tool_down_with_x_radial() {
        let p = follow_pose(&Point3::new(0.0, 0.3, 0.2));
        let r = p.iso.rotation.to_rotation_matrix();
        assert!((r * Vector3::z() + Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
        assert_eq!(p.translation(), Vector3::new(0.0, 0.3, 0.2));
    }

    #[test]
    fn tables_are_sampled_linearly_and_clamped() {
        let rows = rpar_sdk::JointTable::from_rows(&[vec![0.0, 1.0], vec![1.0, 3.0]]).unwrap();
        assert_eq!(sample_table(&rows, 0.1, 0.05), Some(vec![0.5, 2.0]));
        assert_eq!(sample_table(&rows, 0.1, 9.0), Some(vec![1.0, 3.0]));
        assert_eq!(sample_table(&rows, 0.0, 0.0), None);
    }
}
