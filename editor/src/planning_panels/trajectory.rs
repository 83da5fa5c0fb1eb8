//! The trajectory panel (§4.4.4, Fig. 6.2): κ_τ / κ_v of the log-barrier
//! TOPP, the κ_τ ladder, plots of b(s), τ(t) and q̇(t), and the unified
//! outputs table (duration, energy, certified lower bound, iterations).

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use egui_plot::{Legend, Line, Plot, PlotPoints};
use rpar_sdk::optimizer::{KAPPA_TAU_LADDER, KAPPA_V_LADDER};
use rpar_sdk::{JointTable, Trajectory};

use super::{PanelAction, PanelActions, ShownPlan, shown_plan, stale_banner};
use crate::replan::{PlanOutcome, PlanState};
use crate::session::EditorSession;

/// Which plot the panel shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlotKind {
    /// b(s) = ṡ² (Fig. 4.6).
    #[default]
    B,
    /// τ(t) per joint (Fig. 4.8).
    Torque,
    /// q̇(t) per joint.
    Velocity,
}

/// The panel's own state.
#[derive(Resource, Debug, Default)]
pub struct TrajectoryPanel {
    /// The plot shown.
    pub plot: PlotKind,
    /// Overlay the κ_τ ladder (one joint for τ and q̇).
    pub overlay_ladder: bool,
    /// The joint of the ladder overlay (0-based).
    pub overlay_joint: usize,
}

/// One plotted curve.
pub type Series = Vec<[f64; 2]>;

fn finite(points: impl Iterator<Item = [f64; 2]>) -> Series {
    points.filter(|[x, y]| x.is_finite() && y.is_finite()).collect()
}

/// b(s) on the grid.
pub fn b_series(traj: &Trajectory) -> Series {
    finite(traj.s.iter().zip(&traj.b).map(|(&s, &b)| [s, b]))
}

/// Midpoints of consecutive grid times (where τ and q̈ live).
fn midpoints(t: &[f64]) -> Vec<f64> {
    t.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}

fn column_over(times: &[f64], table: &JointTable, joint: usize) -> Series {
    if joint >= table.ndof() {
        return Vec::new();
    }
    finite(times.iter().zip(table.iter_rows()).map(|(&t, r)| [t, r[joint]]))
}

/// τ_j(t) of one joint at the segment midpoints.
pub fn torque_series(traj: &Trajectory, joint: usize) -> Series {
    column_over(&midpoints(&traj.t), &traj.tau, joint)
}

/// q̇_j(t) of one joint at the grid points.
pub fn velocity_series(traj: &Trajectory, joint: usize) -> Series {
    column_over(&traj.t, &traj.qd, joint)
}

/// The curves of `kind`: every joint of `traj`, named.
pub fn joint_curves(traj: &Trajectory, kind: PlotKind) -> Vec<(String, Series)> {
    match kind {
        PlotKind::B => vec![("b(s)".to_owned(), b_series(traj))],
        PlotKind::Torque => (0..traj.tau.ndof()).map(|j| (format!("τ{}", j + 1), torque_series(traj, j))).collect(),
        PlotKind::Velocity => (0..traj.qd.ndof()).map(|j| (format!("dq{}/dt", j + 1), velocity_series(traj, j))).collect(),
    }
}

/// The curves of `kind` for every solved rung of the ladder (one joint for τ, q̇).
pub fn ladder_curves(ladder: &[(f64, Result<Trajectory, String>)], kind: PlotKind, joint: usize) -> Vec<(String, Series)> {
    ladder
        .iter()
        .filter_map(|(k, r)| r.as_ref().ok().map(|t| (*k, t)))
        .map(|(k, t)| {
            let s = match kind {
                PlotKind::B => b_series(t),
                PlotKind::Torque => torque_series(t, joint),
                PlotKind::Velocity => velocity_series(t, joint),
            };
            (format!("κ_τ = {k}"), s)
        })
        .collect()
}

/// The figures of one solved trajectory (the "unified outputs", §4.4.4).
#[derive(Clone, Debug, PartialEq)]
pub struct Figures {
    /// t_opt (s).
    pub duration: f64,
    /// E_opt.
    pub energy: f64,
    /// Certified lower bound on the time-optimal duration (s).
    pub lower_bound: Option<f64>,
    /// (T − T_lb)/T_lb in %.
    pub gap_percent: Option<f64>,
    /// T*, the time-optimal duration of the same problem (s).
    pub t_star: Option<f64>,
    /// (T − T*)/T* in %.
    pub slower_percent: Option<f64>,
    /// Solver iterations.
    pub iterations: usize,
}

impl Figures {
    /// The figures of `traj`.
    pub fn of(traj: &Trajectory) -> Self {
        Self {
            duration: traj.duration,
            energy: traj.energy,
            lower_bound: traj.lower_bound,
            gap_percent: traj.optimality_gap().map(|g| 100.0 * g),
            t_star: traj.t_star,
            slower_percent: traj.gap_to_t_star().map(|g| 100.0 * g),
            iterations: traj.iterations,
        }
    }

    /// "x % slower than the time-optimal T* s" when the optimiser reports
    /// T*; else "at most x % above time-optimal" from the certified bound;
    /// else why that is unknown.
    pub fn gap_text(&self) -> String {
        match (self.t_star, self.slower_percent, self.gap_percent) {
            (Some(ts), Some(g), _) if g < 0.005 => format!("time-optimal ({ts:.3} s)"),
            (Some(ts), Some(g), _) => format!("{g:.2} % slower than the time-optimal {ts:.3} s"),
            (_, _, Some(g)) => format!("at most {g:.2} % above time-optimal"),
            _ => "no certified bound".to_owned(),
        }
    }
}

/// One row of the unified outputs table.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputRow {
    /// κ_τ.
    pub kappa_tau: f64,
    /// The figures, or why the optimiser failed at this κ.
    pub result: Result<Figures, String>,
    /// The task's own κ_τ (the trajectory the plots and the simulation use).
    pub selected: bool,
}

/// The table: every rung of the ladder, or, without one, the task's trajectory.
pub fn output_rows(outcome: &PlanOutcome, kappa_tau: f64) -> Vec<OutputRow> {
    let same = |k: f64| (k - kappa_tau).abs() <= 1e-9 * kappa_tau.abs().max(1.0);
    let mut rows: Vec<OutputRow> = outcome
        .ladder
        .iter()
        .map(|(k, r)| OutputRow { kappa_tau: *k, result: r.as_ref().map(Figures::of).map_err(Clone::clone), selected: same(*k) })
        .collect();
    if !rows.iter().any(|r| r.selected)
        && let Some(t) = outcome.trajectory()
    {
        rows.push(OutputRow { kappa_tau, result: Ok(Figures::of(t)), selected: true });
        rows.sort_by(|a, b| a.kappa_tau.total_cmp(&b.kappa_tau));
    }
    rows
}

fn kappa_combo(ui: &mut egui::Ui, id: &str, value: f64, ladder: &[f64]) -> Option<f64> {
    let mut chosen = value;
    egui::ComboBox::from_id_salt(id).selected_text(format!("{value}")).width(70.0).show_ui(ui, |ui| {
        for &k in ladder {
            ui.selectable_value(&mut chosen, k, format!("{k}"));
        }
    });
    (chosen != value).then_some(chosen)
}

fn plot_curves(ui: &mut egui::Ui, id: &str, x_label: &str, y_label: &str, curves: Vec<(String, Series)>) {
    Plot::new(id)
        .height(170.0)
        .legend(Legend::default())
        .x_axis_label(x_label.to_owned())
        .y_axis_label(y_label.to_owned())
        .show(ui, |p| {
            for (name, points) in curves {
                p.line(Line::new(name, PlotPoints::new(points)));
            }
        });
}

fn outputs_table(ui: &mut egui::Ui, rows: &[OutputRow]) {
    egui::Grid::new("unified-outputs").striped(true).show(ui, |ui| {
        for h in ["κ_τ", "T (s)", "E", "T_lb (s)", "optimality", "iter."] {
            ui.strong(h);
        }
        ui.end_row();
        for r in rows {
            let k = format!("{}{}", r.kappa_tau, if r.selected { " ◀" } else { "" });
            if r.selected {
                ui.strong(k);
            } else {
                ui.label(k);
            }
            match &r.result {
                Ok(f) => {
                    ui.label(format!("{:.4}", f.duration));
                    ui.label(format!("{:.4}", f.energy));
                    ui.label(f.lower_bound.map(|b| format!("{b:.4}")).unwrap_or_else(|| "—".into()));
                    ui.label(f.gap_text());
                    ui.label(f.iterations.to_string());
                }
                Err(e) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, "failed").on_hover_text(e);
                    for _ in 0..4 {
                        ui.label("");
                    }
                }
            }
            ui.end_row();
        }
    });
}

fn results(ui: &mut egui::Ui, panel: &mut TrajectoryPanel, outcome: &PlanOutcome, kappa_tau: f64) {
    ui.weak(&outcome.summary);
    let Some(traj) = outcome.trajectory() else {
        let infeasible = outcome.replan.as_ref().is_some_and(|r| r.infeasible.is_some());
        ui.label(if infeasible {
            "no trajectory: no timing meets the robot's bounds on the orange stretch of the path"
        } else {
            "no trajectory: the path did not pass its checks or IK failed"
        });
        return;
    };
    ui.horizontal(|ui| {
        ui.selectable_value(&mut panel.plot, PlotKind::B, "b(s)");
        ui.selectable_value(&mut panel.plot, PlotKind::Torque, "τ(t)");
        ui.selectable_value(&mut panel.plot, PlotKind::Velocity, "dq/dt");
        ui.separator();
        ui.add_enabled(!outcome.ladder.is_empty(), egui::Checkbox::new(&mut panel.overlay_ladder, "κ_τ overlay"));
    });
    let overlay = panel.overlay_ladder && !outcome.ladder.is_empty();
    if overlay && panel.plot != PlotKind::B {
        let n = traj.qd.ndof().max(1);
        panel.overlay_joint = panel.overlay_joint.min(n - 1);
        ui.horizontal(|ui| {
            ui.label("joint");
            for j in 0..n {
                ui.selectable_value(&mut panel.overlay_joint, j, format!("{}", j + 1));
            }
        });
    }
    let curves = if overlay { ladder_curves(&outcome.ladder, panel.plot, panel.overlay_joint) } else { joint_curves(traj, panel.plot) };
    match panel.plot {
        PlotKind::B => plot_curves(ui, "plot-b", "s", "b = (ds/dt)² (1/s²)", curves),
        PlotKind::Torque => plot_curves(ui, "plot-tau", "t (s)", "τ (N·m)", curves),
        PlotKind::Velocity => plot_curves(ui, "plot-qd", "t (s)", "dq/dt (rad/s)", curves),
    }
    ui.separator();
    ui.strong("Unified outputs");
    outputs_table(ui, &output_rows(outcome, kappa_tau));
    ui.weak(format!("computed in {:.0} ms", outcome.compute_ms));
}

/// The trajectory window.
pub fn trajectory_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut panel: ResMut<TrajectoryPanel>,
    es: Res<EditorSession>,
    state: Res<PlanState>,
    mut actions: ResMut<PanelActions>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let max_height = (ctx.content_rect().height() * 0.5).clamp(160.0, 480.0);
    dock.section(ctx, "Trajectory", |ui| {
        egui::ScrollArea::vertical().max_height(max_height).min_scrolled_height(max_height).show(ui, |ui| trajectory_contents(ui, &mut panel, &es, &state, &mut actions));
    });
    Ok(())
}

pub(crate) fn trajectory_contents(ui: &mut egui::Ui, panel: &mut TrajectoryPanel, es: &EditorSession, state: &PlanState, actions: &mut PanelActions) {
    let Some(session) = &es.session else {
        ui.weak("no session open: Session ▸ New task, or open a task (rpar edit TASK.ron), to plan");
        return;
    };
    let plan = &session.task.plan;
    ui.horizontal(|ui| {
        ui.label("κ_τ");
        if let Some(tau) = kappa_combo(ui, "kappa-tau", plan.kappa_tau, &KAPPA_TAU_LADDER) {
            actions.0.push(PanelAction::SetKappa { tau, v: plan.kappa_v });
        }
        ui.label("κ_v");
        if let Some(v) = kappa_combo(ui, "kappa-v", plan.kappa_v, &KAPPA_V_LADDER) {
            actions.0.push(PanelAction::SetKappa { tau: plan.kappa_tau, v });
        }
        let mut ladder = es.ladder;
        if ui.checkbox(&mut ladder, "solve the ladder").on_hover_text("also optimise every κ_τ of {0.01 … 2.51}").changed() {
            actions.0.push(PanelAction::SetLadder(ladder));
        }
    });
    ui.horizontal_wrapped(|ui| super::job_progress(ui, state, actions, false));
    ui.separator();
    let shown = shown_plan(state);
    stale_banner(ui, &shown, state);
    match shown {
        ShownPlan::Nothing => {
            ui.weak(if state.is_running() { "planning…" } else { "nothing planned yet: complete the mode's workflow" });
        }
        ShownPlan::Failed { .. } => {}
        ShownPlan::Current(o) => results(ui, panel, o, plan.kappa_tau),
        ShownPlan::Stale(o) => {
            ui.scope(|ui| {
                ui.disable();
                results(ui, panel, o, plan.kappa_tau);
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectory(duration: f64, lower_bound: Option<f64>) -> Trajectory {
        let b = vec![1.0, 4.0, f64::NAN];
        Trajectory {
            s: vec![0.0, 0.5, 1.0],
            t: vec![0.0, 0.2, 0.4],
            b,
            q: JointTable::from_rows(&[[0.0, 0.0], [0.1, 0.2], [0.2, 0.4]]).expect("rows"),
            qd: JointTable::from_rows(&[[0.0, 1.0], [0.5, 2.0], [0.0, 3.0]]).expect("rows"),
            qdd: JointTable::zeros(2, 2),
            tau: JointTable::from_rows(&[[1.0, -1.0], [2.0, -2.0]]).expect("rows"),
            duration,
            energy: 0.3,
            lower_bound,
            t_star: None,
            iterations: 17,
        }
    }

    #[test]
    fn series_follow_the_grid_and_drop_non_finite_points() {
        let t = trajectory(0.4, None);
        assert_eq!(b_series(&t), vec![[0.0, 1.0], [0.5, 4.0]], "NaN dropped");
        assert_eq!(torque_series(&t, 1), vec![[0.1, -1.0], [0.30000000000000004, -2.0]], "τ at midpoints");
        assert_eq!(velocity_series(&t, 1), vec![[0.0, 1.0], [0.2, 2.0], [0.4, 3.0]]);
        assert!(velocity_series(&t, 7).is_empty(), "a joint out of range gives nothing");
        let curves = joint_curves(&t, PlotKind::Torque);
        assert_eq!(curves.iter().map(|c| c.0.as_str()).collect::<Vec<_>>(), ["τ1", "τ2"]);
    }

    #[test]
    fn ladder_overlays_skip_failed_rungs() {
        let ladder = vec![(0.01, Ok(trajectory(0.4, None))), (0.04, Err("infeasible".to_owned()))];
        let curves = ladder_curves(&ladder, PlotKind::Velocity, 0);
        assert_eq!(curves.len(), 1);
        assert_eq!(curves[0].0, "κ_τ = 0.01");
    }

    #[test]
    fn unified_outputs_mark_the_selected_kappa_and_state_the_bound() {
        let outcome = PlanOutcome {
            ladder: vec![(0.01, Ok(trajectory(1.0, Some(0.98)))), (0.631, Ok(trajectory(1.2, Some(1.0)))), (2.51, Err("no".into()))],
            ..PlanOutcome::default()
        };
        let rows = output_rows(&outcome, 0.631);
        assert_eq!(rows.len(), 3);
        assert!(rows[1].selected && !rows[0].selected);
        let f = rows[1].result.as_ref().expect("solved");
        assert_eq!(f.gap_text(), "at most 20.00 % above time-optimal");
        // With T*, the exact figure replaces the loose bound.
        let exact = Figures::of(&Trajectory { t_star: Some(1.1), ..trajectory(1.2, Some(1.0)) });
        assert_eq!(exact.gap_text(), "9.09 % slower than the time-optimal 1.100 s");
        let optimal = Figures::of(&Trajectory { t_star: Some(1.2), ..trajectory(1.2, Some(1.2)) });
        assert_eq!(optimal.gap_text(), "time-optimal (1.200 s)");
        assert_eq!(f.iterations, 17);
        assert_eq!(rows[2].result, Err("no".into()));
        // Without a ladder (and no trajectory), the table is empty, not a panic.
        assert!(output_rows(&PlanOutcome::default(), 0.631).is_empty());
        assert_eq!(Figures::of(&trajectory(1.0, None)).gap_text(), "no certified bound");
    }
}
