//! The simulation panel (§4.5, §5.3.6, Fig. 6.2): PD gains per joint, the
//! control law, playback of the simulated run, the normalised measure m_u
//! (eq. 4.26, 5.8) over time with the halt, and the §4.5.2 tuning hints.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, VLine};
use rpar_pipeline::simulate::Halt;
use rpar_pipeline::tuning::{TuningConfig, adjust_gains};
use rpar_pipeline::{ControlLaw, Gains, SimReport};
use rpar_sdk::error::Constraint;
use rpar_sdk::optimizer::KAPPA_TAU_LADDER;

use super::{PanelAction, PanelActions, ShownPlan, playback_extent, shown_plan, stale_banner};
use crate::plan_view::Playback;
use crate::replan::PlanState;
use crate::session::EditorSession;

/// m_u above this (but ≤ 1) is "close to the limit".
pub const NEAR_LIMIT_MU: f64 = 0.9;

/// End-effector deviation (mm) above which tighter gains are suggested.
pub const TRACKING_HINT_MM: f64 = 2.0;

/// Gain factor suggested for a joint that tracks poorly.
pub const TRACKING_GAIN_SCALE: f64 = 1.25;

/// The panel's own state.
#[derive(Resource, Debug, Default)]
pub struct SimulationPanel;

/// What a hint offers to do.
#[derive(Clone, Debug, PartialEq)]
pub enum HintAction {
    /// Use these gains.
    SetGains(Gains),
    /// Re-plan with this κ_τ.
    SetKappaTau(f64),
    /// Both: what the §4.5.3 loop found.
    SetKappaAndGains(f64, Gains),
}

/// One tuning hint (§4.5.2–4.5.3).
#[derive(Clone, Debug, PartialEq)]
pub struct TuningHint {
    /// Something is wrong (halt, near the limit, poor tracking).
    pub warning: bool,
    /// What to do, for people.
    pub text: String,
    /// The change the hint proposes, if one.
    pub action: Option<HintAction>,
}

impl TuningHint {
    fn info(text: String) -> Self {
        Self { warning: false, text, action: None }
    }

    fn warn(text: String, action: Option<HintAction>) -> Self {
        Self { warning: true, text, action }
    }
}

/// What the §4.5.3 loop (run in the background when the simulation halts)
/// found: the κ_τ and gains of the first attempt that completes, or that
/// none of its attempts did.
pub fn loop_hint(report: &rpar_pipeline::TuningReport) -> TuningHint {
    match &report.tuned {
        Some(t) => TuningHint::warn(
            format!(
                "§4.5.3 loop: completes at κ_τ = {} (T = {:.3} s, max m_u {:.3}) with Kp {:?}, Kd {:?}",
                t.kappa_tau,
                t.trajectory.duration,
                t.report.max_mu(),
                t.gains.kp.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(),
                t.gains.kd.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()
            ),
            Some(HintAction::SetKappaAndGains(t.kappa_tau, t.gains.clone())),
        ),
        None if report.last_violation.is_some() => TuningHint::warn(
            format!("§4.5.3 loop: no setting of its {} attempts executes collision-free; widen the CFV or move the control points away from its edge", report.attempts.len()),
            None,
        ),
        None => TuningHint::warn(format!("§4.5.3 loop: none of its {} attempts completes; lower the speed (κ) or raise the gains by hand", report.attempts.len()), None),
    }
}

/// Whether the executed motion's check found a violation.
fn violates(check: Option<&rpar_sdk::mode::MotionCheck>) -> bool {
    check.is_some_and(|c| c.states > 0 && !c.issues.is_empty())
}

/// One line on the executed motion's check (issue 18): collision-free with
/// its margins, or the deepest violation in red.
fn execution_notice(ui: &mut egui::Ui, check: Option<&rpar_sdk::mode::MotionCheck>, halted: bool) {
    let Some(check) = check.filter(|c| c.states > 0) else {
        return;
    };
    match check.issues.iter().max_by(|a, b| a.depth.total_cmp(&b.depth)) {
        Some(worst) => {
            egui::Frame::new().fill(egui::Color32::from_rgb(110, 25, 25)).inner_margin(6.0).show(ui, |ui| {
                ui.colored_label(
                    egui::Color32::WHITE,
                    format!("■ executed motion: {} (red on the simulated trace)", rpar_pipeline::plan::report::motion_issue_text(worst)),
                );
            });
        }
        None => {
            let upto = if halted { " up to the halt" } else { "" };
            let mut text = format!("executed motion{upto} collision-free ({} configurations checked", check.states);
            if let Some(m) = check.volume_margin {
                text += &format!(", ≥ {:.1} mm inside the CFV", m * 1e3);
            }
            if let Some(c) = check.obstacle_clearance {
                text += &format!(", ≥ {:.0} mm from obstacles", c * 1e3);
            }
            ui.label(text + ")");
        }
    }
}

/// The next larger κ_τ of the ladder, if any (§4.5.3: a more conservative barrier).
pub fn next_kappa_tau(kappa_tau: f64) -> Option<f64> {
    KAPPA_TAU_LADDER.iter().copied().find(|&k| k > kappa_tau * (1.0 + 1e-9))
}

fn gains_fit(gains: &Gains, joint: usize) -> bool {
    joint < gains.kp.len() && gains.kp.len() == gains.kd.len()
}

fn kappa_hint(kappa_tau: f64, why: &str) -> TuningHint {
    match next_kappa_tau(kappa_tau) {
        Some(k) => TuningHint::warn(format!("re-plan with κ_τ = {k} (now {kappa_tau}) {why}"), Some(HintAction::SetKappaTau(k))),
        None => TuningHint::warn(format!("κ_τ = {kappa_tau} is the largest of the ladder: raise κ_v or change the path {why}"), None),
    }
}

fn halt_hints(h: &Halt, gains: &Gains, kappa_tau: f64) -> Vec<TuningHint> {
    let j = h.joint;
    let mut hints = vec![TuningHint::warn(format!("joint {} exceeded its {} limit at t = {:.3} s (m_u = {:.2})", j + 1, h.constraint, h.time, h.mu), None)];
    // The loop's own rule (pipeline::tuning::adjust_gains), offered as one click.
    let rule = TuningConfig::default();
    if gains_fit(gains, j) {
        let g = adjust_gains(gains, h, &rule);
        let text = match h.constraint {
            Constraint::Velocity => format!("more damping on joint {}: Kd {:.3} -> {:.3}", j + 1, gains.kd[j], g.kd[j]),
            _ => format!(
                "softer joint {} (less torque for the same error): Kp {:.3} -> {:.3}, Kd {:.3} -> {:.3}",
                j + 1,
                gains.kp[j],
                g.kp[j],
                gains.kd[j],
                g.kd[j]
            ),
        };
        hints.push(TuningHint::warn(text, Some(HintAction::SetGains(g))));
    }
    if h.constraint != Constraint::Velocity {
        hints.push(kappa_hint(kappa_tau, "for more torque margin"));
    }
    hints
}

/// Index of the largest entry (first on ties), if any.
fn argmax(v: impl Iterator<Item = f64>) -> Option<(usize, f64)> {
    v.enumerate().fold(None, |best, (i, x)| match best {
        Some((_, b)) if x <= b => best,
        _ if x.is_finite() => Some((i, x)),
        _ => best,
    })
}

/// The §4.5.2 hints for a simulation run with `gains` at `kappa_tau`: after a
/// halt, the halting joint's gains (the tuning loop's rule) and the next κ_τ;
/// after a completed run, the joint closest to its limit and the joint that
/// tracks worst.
pub fn tuning_hints(report: &SimReport, gains: &Gains, kappa_tau: f64) -> Vec<TuningHint> {
    if report.steps() == 0 {
        return vec![TuningHint::info("nothing was simulated".into())];
    }
    if let Some(h) = &report.halt {
        return halt_hints(h, gains, kappa_tau);
    }
    let mut hints = Vec::new();
    let (k, max_mu) = argmax(report.mu.iter().copied()).unwrap_or((0, 0.0));
    let joint = report.mu_joint.get(k).copied().unwrap_or(0);
    let constraint = report.mu_constraint.get(k).copied().unwrap_or(Constraint::Torque);
    let t = k as f64 * report.period;
    if max_mu > NEAR_LIMIT_MU {
        hints.push(TuningHint::warn(
            format!("joint {} comes close to its {constraint} limit (m_u = {max_mu:.2} at t = {t:.3} s)", joint + 1),
            None,
        ));
        if constraint == Constraint::Velocity {
            if gains_fit(gains, joint) {
                let mut g = gains.clone();
                g.kd[joint] *= TuningConfig::default().velocity_kd_scale;
                hints.push(TuningHint::warn(format!("more damping on joint {}: Kd -> {:.3}", joint + 1, g.kd[joint]), Some(HintAction::SetGains(g))));
            }
        } else {
            hints.push(kappa_hint(kappa_tau, "to keep the torques further from saturation"));
        }
    }
    let ee = report.max_ee_deviation_mm();
    let errors = report.max_joint_error();
    if ee > TRACKING_HINT_MM
        && let Some((worst, err)) = argmax(errors.iter().copied())
        && gains_fit(gains, worst)
    {
        let mut g = gains.clone();
        g.kp[worst] *= TRACKING_GAIN_SCALE;
        g.kd[worst] *= TRACKING_GAIN_SCALE;
        let caution = if max_mu > NEAR_LIMIT_MU && worst == joint { " (watch its m_u: stiffer means more torque)" } else { "" };
        hints.push(TuningHint::warn(
            format!(
                "the end-effector deviates up to {ee:.2} mm; joint {} tracks worst ({err:.4} rad): raise its Kp/Kd to {:.3}/{:.3}{caution}",
                worst + 1,
                g.kp[worst],
                g.kd[worst]
            ),
            Some(HintAction::SetGains(g)),
        ));
    }
    if hints.is_empty() {
        hints.push(TuningHint::info(format!(
            "completed: max m_u = {max_mu:.2} <= 1 (joint {}), EE deviation <= {ee:.2} mm — the gains suit this trajectory",
            joint + 1
        )));
    }
    hints
}

/// Advances the playback by one control period (to the next multiple of
/// `period`), paused, never past `end`.
pub fn step_playback(playback: &mut Playback, period: f64, end: f64) {
    playback.active = true;
    playback.playing = false;
    if !(period.is_finite() && period > 0.0 && end.is_finite()) {
        return;
    }
    let next = ((playback.time / period + 1e-9).floor() + 1.0) * period;
    playback.time = next.clamp(0.0, end.max(0.0));
}

/// m_u(t) (eq. 5.8) at every control step.
pub fn mu_series(report: &SimReport) -> Vec<[f64; 2]> {
    report.mu.iter().enumerate().map(|(k, &m)| [k as f64 * report.period, m]).filter(|[_, m]| m.is_finite()).collect()
}

const LAWS: [(ControlLaw, &str); 4] = [
    (ControlLaw::Pd, "PD (thesis)"),
    (ControlLaw::PdGravity, "PD + gravity"),
    (ControlLaw::PdGravityFriction, "PD + gravity + friction"),
    (ControlLaw::ComputedTorque, "computed torque"),
];

fn law_name(law: ControlLaw) -> &'static str {
    LAWS.iter().find(|(l, _)| *l == law).map(|(_, n)| *n).unwrap_or("?")
}

fn gains_editor(ui: &mut egui::Ui, gains: &Gains, actions: &mut PanelActions) {
    let mut g = gains.clone();
    let mut changed = false;
    egui::Grid::new("gains").striped(true).show(ui, |ui| {
        ui.strong("joint");
        ui.strong("Kp");
        ui.strong("Kd");
        ui.end_row();
        for j in 0..g.kp.len().min(g.kd.len()) {
            ui.label(format!("{}", j + 1));
            changed |= ui.add(egui::DragValue::new(&mut g.kp[j]).speed(0.5).range(0.0..=1e5).max_decimals(3)).changed();
            changed |= ui.add(egui::DragValue::new(&mut g.kd[j]).speed(0.1).range(0.0..=1e5).max_decimals(3)).changed();
            ui.end_row();
        }
    });
    if changed {
        actions.0.push(PanelAction::SetGains { kp: g.kp, kd: g.kd });
    }
}

fn playback_controls(ui: &mut egui::Ui, playback: &Playback, end: f64, actions: &mut PanelActions) {
    ui.horizontal(|ui| {
        if playback.playing {
            if ui.button("⏸ pause").clicked() {
                actions.0.push(PanelAction::Pause);
            }
        } else if ui.button("▶ play").clicked() {
            actions.0.push(PanelAction::Play);
        }
        if ui.button("⏭ step").on_hover_text("advance one control period").clicked() {
            actions.0.push(PanelAction::Step);
        }
        if ui.button("⏮ restart").clicked() {
            actions.0.push(PanelAction::Restart);
        }
        if ui.add_enabled(playback.active, egui::Button::new("follow probe")).clicked() {
            actions.0.push(PanelAction::FollowProbe);
        }
    });
    let mut t = playback.time.clamp(0.0, end);
    if ui.add(egui::Slider::new(&mut t, 0.0..=end).text("t (s)").max_decimals(3)).changed() {
        actions.0.push(PanelAction::Seek(t));
    }
}

fn mu_plot(ui: &mut egui::Ui, report: &SimReport, now: f64) {
    Plot::new("plot-mu")
        .height(150.0)
        .legend(Legend::default())
        .include_y(0.0)
        .include_y(1.1)
        .x_axis_label("t (s)")
        .y_axis_label("m_u")
        .show(ui, |p| {
            p.line(Line::new("m_u", PlotPoints::new(mu_series(report))));
            p.hline(HLine::new("limit", 1.0).color(egui::Color32::LIGHT_RED));
            p.vline(VLine::new("now", now).color(egui::Color32::LIGHT_BLUE));
        });
}

fn hints_list(ui: &mut egui::Ui, hints: &[TuningHint], kappa_v: f64, enabled: bool, actions: &mut PanelActions) {
    for h in hints {
        ui.horizontal_wrapped(|ui| {
            // The button first: it stays where the eye and the pointer expect it.
            if let Some(a) = &h.action
                && ui.add_enabled(enabled, egui::Button::new("apply")).clicked()
            {
                match a {
                    HintAction::SetGains(g) => actions.0.push(PanelAction::SetGains { kp: g.kp.clone(), kd: g.kd.clone() }),
                    HintAction::SetKappaTau(k) => actions.0.push(PanelAction::SetKappa { tau: *k, v: kappa_v }),
                    HintAction::SetKappaAndGains(k, g) => {
                        actions.0.push(PanelAction::SetGains { kp: g.kp.clone(), kd: g.kd.clone() });
                        actions.0.push(PanelAction::SetKappa { tau: *k, v: kappa_v });
                    }
                }
            }
            let mark = if h.warning { "⚠" } else { "✔" };
            ui.label(format!("{mark} {}", h.text));
        });
    }
}

/// The simulation window.
pub fn simulation_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    es: Res<EditorSession>,
    state: Res<PlanState>,
    playback: Res<Playback>,
    mut actions: ResMut<PanelActions>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let r = ctx.content_rect();
    let max_height = (r.height() * 0.36).clamp(120.0, 320.0);
    dock.section(ctx, "Simulation", |ui| {
        egui::ScrollArea::vertical().max_height(max_height).min_scrolled_height(max_height).show(ui, |ui| simulation_contents(ui, &es, &state, &playback, &mut actions));
    });
    Ok(())
}

/// The simulation panel's contents: first the result (a halt with its
/// cause and the one-click fix, or the completed run) and the playback, then
/// the controller (law, gains), then m_u over time and the tuning hints.
pub(crate) fn simulation_contents(ui: &mut egui::Ui, es: &EditorSession, state: &PlanState, playback: &Playback, actions: &mut PanelActions) {
    let (Some(session), Some(context)) = (&es.session, &es.context) else {
        ui.weak("no session open");
        return;
    };
    let gains = context.sim_config().gains;
    let law = session.task.simulation.law;
    let kappa_v = session.task.plan.kappa_v;
    let shown = shown_plan(state);
    stale_banner(ui, &shown, state);
    let outcome = shown.outcome();
    let current = matches!(shown, ShownPlan::Current(_));
    let report = outcome.and_then(|o| o.simulation());
    let mut hints = report.map(|r| tuning_hints(r, &gains, session.task.plan.kappa_tau)).unwrap_or_default();
    if let (Some(o), Some(r)) = (outcome, report)
        && (r.halt.is_some() || violates(o.execution()))
        && let Some(t) = o.tuning.as_deref()
    {
        hints.insert(0, loop_hint(t));
    }
    // A halt is a notice with its cause and the one-click fix beside it.
    let suggested = report.and_then(|r| r.halt.as_ref()).and(hints.iter().position(|h| h.action.is_some()));
    if let Some(o) = outcome {
        ui.scope(|ui| {
            if !current {
                ui.disable();
            }
            match report {
                None => {
                    ui.weak("no simulation for this result");
                }
                Some(r) => {
                    if let Some(h) = &r.halt {
                        egui::Frame::new().fill(egui::Color32::from_rgb(110, 25, 25)).inner_margin(6.0).show(ui, |ui| {
                            ui.colored_label(egui::Color32::WHITE, format!("■ simulation {h}"));
                            if let Some(i) = suggested {
                                ui.visuals_mut().override_text_color = Some(egui::Color32::WHITE);
                                hints_list(ui, &hints[i..=i], kappa_v, current, actions);
                            }
                        });
                    } else {
                        ui.label(format!("completed: {} steps, max m_u {:.3}, max EE deviation {:.2} mm", r.steps(), r.max_mu(), r.max_ee_deviation_mm()));
                    }
                    execution_notice(ui, o.execution(), r.halt.is_some());
                }
            }
            if let Some((end, _)) = playback_extent(state, es).or(o.duration.map(|d| (d, 0.0))) {
                playback_controls(ui, playback, end, actions);
            }
        });
        ui.separator();
    }
    ui.horizontal(|ui| {
        ui.label("control law");
        let mut chosen = law;
        egui::ComboBox::from_id_salt("control-law").selected_text(law_name(law)).show_ui(ui, |ui| {
            for (l, name) in LAWS {
                ui.selectable_value(&mut chosen, l, name);
            }
        });
        if chosen != law {
            actions.0.push(PanelAction::SetLaw(chosen));
        }
    });
    egui::CollapsingHeader::new("gains").default_open(true).show(ui, |ui| gains_editor(ui, &gains, actions));
    if !es.simulate {
        ui.weak("the simulation is off for this session");
    }
    if let Some(r) = report {
        ui.scope(|ui| {
            if !current {
                ui.disable();
            }
            mu_plot(ui, r, playback.time);
            ui.strong("Tuning hints (§4.5.2)");
            let rest: Vec<TuningHint> = hints.iter().enumerate().filter(|(i, _)| Some(*i) != suggested).map(|(_, h)| h.clone()).collect();
            hints_list(ui, &rest, kappa_v, current, actions);
        });
    }
}

#[cfg(test)]
mod tests {
    use rpar_sdk::JointTable;

    use super::*;

    fn report(mu: Vec<f64>, joints: Vec<usize>, constraint: Constraint, ee_mm: f64, halt: Option<Halt>) -> SimReport {
        let n = mu.len();
        let mut joint_error = JointTable::zeros(n, 2);
        if n > 0 {
            joint_error.row_mut(n - 1)[1] = 0.01;
        }
        SimReport {
            period: 0.01,
            q: JointTable::zeros(n, 2),
            qd: JointTable::zeros(n, 2),
            tau: JointTable::zeros(n, 2),
            joint_error,
            ee_deviation: vec![ee_mm * 1e-3; n],
            mu_constraint: vec![constraint; n],
            mu_joint: joints,
            mu,
            halt,
        }
    }

    fn gains() -> Gains {
        Gains { kp: vec![100.0, 50.0], kd: vec![10.0, 5.0] }
    }

    fn halt(joint: usize, constraint: Constraint) -> Halt {
        Halt { step: 2, time: 0.02, joint, constraint, value: 12.0, bound: 10.0, mu: 1.2, q: vec![0.0; 2] }
    }

    #[test]
    fn a_torque_halt_softens_the_joint_and_offers_the_next_kappa() {
        let r = report(vec![0.5, 0.8, 1.2], vec![0, 1, 1], Constraint::Torque, 0.0, Some(halt(1, Constraint::Torque)));
        let hints = tuning_hints(&r, &gains(), 0.158);
        assert!(hints[0].text.contains("joint 2 exceeded its torque limit at t = 0.020 s"), "{}", hints[0].text);
        let Some(HintAction::SetGains(g)) = &hints[1].action else { panic!("no gain hint: {hints:?}") };
        assert_eq!(g.kp, vec![100.0, 50.0 * 0.85]);
        assert_eq!(g.kd, vec![10.0, 5.0 * 0.7]);
        assert_eq!(hints[2].action, Some(HintAction::SetKappaTau(0.631)));
        // At the top of the ladder there is no larger κ_τ to offer.
        let top = tuning_hints(&r, &gains(), 2.51);
        assert!(top.last().is_some_and(|h| h.action.is_none() && h.text.contains("largest")));
    }

    #[test]
    fn a_velocity_halt_adds_damping_only() {
        let r = report(vec![1.3], vec![0], Constraint::Velocity, 0.0, Some(halt(0, Constraint::Velocity)));
        let hints = tuning_hints(&r, &gains(), 0.631);
        assert_eq!(hints.len(), 2);
        let Some(HintAction::SetGains(g)) = &hints[1].action else { panic!("{hints:?}") };
        assert_eq!((g.kp[0], g.kd[0]), (100.0, 13.0));
    }

    #[test]
    fn completed_runs_name_the_joint_near_its_limit_and_the_worst_tracker() {
        let r = report(vec![0.2, 0.95, 0.3], vec![0, 0, 1], Constraint::Torque, 3.0, None);
        let hints = tuning_hints(&r, &gains(), 0.04);
        assert!(hints[0].text.contains("joint 1 comes close to its torque limit (m_u = 0.95 at t = 0.010 s)"), "{}", hints[0].text);
        assert_eq!(hints[1].action, Some(HintAction::SetKappaTau(0.158)));
        let Some(HintAction::SetGains(g)) = &hints[2].action else { panic!("{hints:?}") };
        assert_eq!((g.kp[1], g.kd[1]), (62.5, 6.25), "joint 2 tracks worst");
        // A quiet run: one reassuring line, nothing to apply.
        let quiet = tuning_hints(&report(vec![0.2, 0.4], vec![0, 0], Constraint::Torque, 0.5, None), &gains(), 0.04);
        assert_eq!(quiet.len(), 1);
        assert!(!quiet[0].warning && quiet[0].action.is_none());
        // Gains of the wrong size never index out of bounds.
        let short = Gains { kp: vec![1.0], kd: vec![1.0] };
        let hints = tuning_hints(&report(vec![1.2], vec![1], Constraint::Torque, 0.0, Some(halt(1, Constraint::Torque))), &short, 0.04);
        assert!(hints.iter().all(|h| !matches!(h.action, Some(HintAction::SetGains(_)))));
        assert_eq!(tuning_hints(&report(vec![], vec![], Constraint::Torque, 0.0, None), &gains(), 0.04).len(), 1);
    }

    #[test]
    fn stepping_advances_one_period_and_stops_at_the_end() {
        let mut p = Playback { active: false, playing: true, time: 0.0, speed: 1.0 };
        step_playback(&mut p, 0.01, 0.025);
        assert!(p.active && !p.playing);
        assert!((p.time - 0.01).abs() < 1e-12);
        p.time = 0.0149;
        step_playback(&mut p, 0.01, 0.025);
        assert!((p.time - 0.02).abs() < 1e-12, "to the next multiple of the period");
        step_playback(&mut p, 0.01, 0.025);
        assert!((p.time - 0.025).abs() < 1e-12, "clamped at the end");
        step_playback(&mut p, 0.0, 0.025);
        assert!((p.time - 0.025).abs() < 1e-12, "a bad period changes nothing");
    }

    #[test]
    fn the_mu_curve_is_sampled_at_the_control_period() {
        let r = report(vec![0.1, f64::NAN, 0.3], vec![0; 3], Constraint::Torque, 0.0, None);
        assert_eq!(mu_series(&r), vec![[0.0, 0.1], [0.02, 0.3]]);
        assert_eq!(next_kappa_tau(0.01), Some(0.04));
        assert_eq!(next_kappa_tau(0.5), Some(0.631));
        assert_eq!(next_kappa_tau(2.51), None);
    }
}
