//! The status bar along the bottom of the window: the tracker (tracking /
//! stale / lost, its pose rate), the plan (computing / current / stale, its
//! time, the gap to the time-optimal duration), the active providers and the
//! session file with its unsaved state. The 3-D and AR views use the window
//! above it and left of the docked panels ([`crate::dock`]; `FreeArea`), so
//! neither ever covers them.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use rpar_sdk::{ProviderKind, TrackerStatus};

use crate::interaction::ProbeState;
use crate::providers::Providers;
use crate::replan::PlanState;
use crate::session::EditorSession;

/// The status bar and the free area it leaves.
pub struct StatusBarPlugin;

impl Plugin for StatusBarPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<FreeArea>().init_resource::<crate::planning_panels::PanelActions>().add_systems(EguiPrimaryContextPass, status_bar.before(crate::panels::PanelsSet));
    }
}

/// Height of the bar (points).
const BAR_HEIGHT: f32 = 24.0;

/// The part of the window the egui bars leave for the 3-D view, in physical
/// pixels (`None`: the whole window).
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct FreeArea(pub Option<(UVec2, UVec2)>);

/// The bar's four fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StatusFields {
    /// Tracker state and rate.
    pub tracker: String,
    /// Plan state, time and gap.
    pub plan: String,
    /// Active providers.
    pub providers: String,
    /// Session file and unsaved state.
    pub session: String,
}

/// What the plan is doing, for [`status_fields`].
#[derive(Debug, Clone, PartialEq)]
pub enum PlanStatus {
    /// Nothing requested yet.
    None,
    /// A job runs (what it reported); the shown result (if any) is older
    /// than the request.
    Computing(Option<rpar_pipeline::ProgressState>),
    /// The newest request's job was cancelled; the shown result is older.
    Cancelled,
    /// The shown result belongs to the newest request.
    Current {
        /// Wall time of the job (ms).
        ms: f64,
        /// The exact gap to the time-optimal duration, when the optimiser reported T*.
        gap: Option<String>,
        /// The plan failed: why.
        failed: Option<String>,
    },
    /// The shown result is older than the newest request and no job runs.
    Stale,
}

/// The bar's text from plain data (tested without a window); `providers`
/// are the active providers' names.
pub fn status_fields(tracker: Option<&TrackerStatus>, stale: bool, hz: f64, plan: &PlanStatus, providers: &[String], session: Option<&str>, dirty: bool) -> StatusFields {
    let tracker = match tracker {
        None => "tracker: none".to_owned(),
        Some(TrackerStatus::Idle) => "tracker: starting".to_owned(),
        Some(TrackerStatus::Tracking) if stale => format!("tracker: stale ({hz:.0} Hz)"),
        Some(TrackerStatus::Tracking) => format!("tracker: tracking, {hz:.0} Hz"),
        Some(TrackerStatus::Lost { since_s }) => format!("tracker: lost for {since_s:.1} s"),
        Some(TrackerStatus::Failed(why)) => format!("tracker: failed: {why}"),
    };
    let plan = match plan {
        PlanStatus::None => "plan: none yet".to_owned(),
        PlanStatus::Computing(None) => "plan: computing…".to_owned(),
        PlanStatus::Computing(Some(p)) => format!("plan: computing… {p}"),
        PlanStatus::Cancelled => "plan: re-plan cancelled (the last result is shown)".to_owned(),
        PlanStatus::Stale => "plan: stale (edit pending)".to_owned(),
        PlanStatus::Current { ms, failed: Some(why), .. } => format!("plan: failed in {ms:.0} ms: {why}"),
        PlanStatus::Current { ms, gap: Some(g), .. } => format!("plan: current, {ms:.0} ms, {g}"),
        PlanStatus::Current { ms, gap: None, .. } => format!("plan: current, {ms:.0} ms"),
    };
    let providers = if providers.is_empty() { "providers: none".to_owned() } else { providers.join(" · ") };
    let session = match session {
        Some(file) => format!("{file}{}", if dirty { " — unsaved changes" } else { "" }),
        None if dirty => "new session — unsaved changes".to_owned(),
        None => "no session file".to_owned(),
    };
    StatusFields { tracker, plan, providers, session }
}

/// The plan as the panels show it ([`crate::planning_panels::shown_plan`]),
/// and whether a job is running.
fn plan_status(state: &PlanState) -> PlanStatus {
    use crate::planning_panels::ShownPlan;
    match crate::planning_panels::shown_plan(state) {
        ShownPlan::Current(o) => {
            let gap = o.trajectory().filter(|t| t.t_star.is_some()).map(|t| crate::planning_panels::Figures::of(t).gap_text());
            PlanStatus::Current { ms: o.compute_ms, gap, failed: None }
        }
        ShownPlan::Failed { message, stale: false } => PlanStatus::Current { ms: 0.0, gap: None, failed: Some(message.to_owned()) },
        _ if state.is_running() => PlanStatus::Computing(state.progress()),
        _ if state.was_cancelled() => PlanStatus::Cancelled,
        ShownPlan::Stale(_) | ShownPlan::Failed { stale: true, .. } => PlanStatus::Stale,
        ShownPlan::Nothing => PlanStatus::None,
    }
}

#[allow(clippy::too_many_arguments)] // a Bevy system's resources
fn status_bar(
    mut contexts: EguiContexts,
    probe: Res<ProbeState>,
    feed: Res<crate::interaction::TrackerFeed>,
    state: Res<PlanState>,
    mut actions: ResMut<crate::planning_panels::PanelActions>,
    providers: Res<Providers>,
    es: Res<EditorSession>,
    mut free: ResMut<FreeArea>,
    dock: Option<ResMut<crate::dock::Dock>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let ids: Vec<String> = ProviderKind::ALL.iter().filter_map(|k| providers.id(*k)).map(|i| i.name().to_owned()).collect();
    let file = es.session.as_ref().map(|s| s.path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| format!("{} (never saved)", if s.task.name.is_empty() { "untitled" } else { &s.task.name })));
    let f = status_fields(probe.status.as_ref(), probe.pose.as_ref().is_some_and(|p| p.stale), feed.rate_hz, &plan_status(&state), &ids, file.as_deref(), es.dirty);
    // A bar across the bottom of the window; the 3-D view gets the rest.
    let mut root = egui::Ui::new(ctx.clone(), "status-root".into(), egui::UiBuilder::new().layer_id(egui::LayerId::background()).max_rect(ctx.viewport_rect()));
    egui::Panel::bottom("status-bar").exact_size(BAR_HEIGHT).resizable(false).show(&mut root, |ui| {
        ui.horizontal_centered(|ui| {
            ui.label(&f.tracker);
            ui.separator();
            ui.label(&f.plan);
            if state.is_running() {
                crate::planning_panels::job_progress(ui, &state, &mut actions, true);
            }
            ui.separator();
            ui.label(&f.session);
            ui.separator();
            ui.weak(&f.providers);
        });
    });
    // The docked panels at the right, above the bar.
    if let Some(mut dock) = dock {
        dock.layout(&mut root);
    }
    let rect = root.available_rect_before_wrap();
    let ppp = ctx.pixels_per_point();
    let pos = UVec2::new((rect.min.x * ppp).round().max(0.0) as u32, (rect.min.y * ppp).round().max(0.0) as u32);
    let size = UVec2::new((rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32);
    let area = FreeArea(Some((pos, size)));
    if *free != area {
        *free = area;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fields_say_what_runs_and_what_is_stale() {
        let ids = vec!["scorbot-er7".to_owned(), "virtual".to_owned()];
        let current = PlanStatus::Current { ms: 12.4, gap: Some("10.23 % slower than the time-optimal 2.256 s".into()), failed: None };
        let f = status_fields(Some(&TrackerStatus::Tracking), false, 29.6, &current, &ids, Some("demo.ron"), true);
        assert_eq!(f.tracker, "tracker: tracking, 30 Hz");
        assert_eq!(f.plan, "plan: current, 12 ms, 10.23 % slower than the time-optimal 2.256 s");
        assert_eq!(f.providers, "scorbot-er7 · virtual");
        assert_eq!(f.session, "demo.ron — unsaved changes");
        let f = status_fields(Some(&TrackerStatus::Lost { since_s: 1.25 }), true, 0.0, &PlanStatus::Stale, &[], None, false);
        assert_eq!((f.tracker.as_str(), f.plan.as_str(), f.providers.as_str(), f.session.as_str()), ("tracker: lost for 1.2 s", "plan: stale (edit pending)", "providers: none", "no session file"));
        assert_eq!(status_fields(Some(&TrackerStatus::Tracking), true, 3.0, &PlanStatus::Computing(None), &[], None, true).tracker, "tracker: stale (3 Hz)");
        assert_eq!(status_fields(None, false, 0.0, &PlanStatus::Computing(None), &[], None, true).plan, "plan: computing…");
        let ladder = rpar_pipeline::ProgressState { what: "κ_τ ladder".into(), done: 3, total: 5 };
        assert_eq!(status_fields(None, false, 0.0, &PlanStatus::Computing(Some(ladder)), &[], None, true).plan, "plan: computing… κ_τ ladder 3/5");
        assert_eq!(status_fields(None, false, 0.0, &PlanStatus::Cancelled, &[], None, true).plan, "plan: re-plan cancelled (the last result is shown)");
        let failed = PlanStatus::Current { ms: 3.0, gap: None, failed: Some("no path".into()) };
        assert_eq!(status_fields(Some(&TrackerStatus::Failed("camera gone".into())), false, 0.0, &failed, &[], None, false).tracker, "tracker: failed: camera gone");
    }
}
