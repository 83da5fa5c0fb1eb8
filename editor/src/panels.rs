//! egui panels: the plugin list (active provider of each kind, load
//! errors), the active mode's workflow, tracker status, and the key help.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use rpar_sdk::{ProviderKind, TrackerStatus};
use rpar_study::Panel;

use rpar_sdk::ProbeAction;

use crate::interaction::{KEY_BINDINGS, ManualProbe, ModeFeedback, PendingActions, PendingParameters, ProbeState, WorkflowStep};

use crate::providers::{ProviderRegistry, Providers};

/// The editor's panels.
pub struct PanelsPlugin;

impl Plugin for PanelsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<HelpVisible>()
            .init_resource::<crate::dock::Dock>()
            .add_systems(Update, toggle_help)
            .add_systems(
                EguiPrimaryContextPass,
                (plugin_panel.run_if(panel_shown(Panel::Plugins)), workflow_panel.run_if(panel_shown(Panel::Workflow)), help_overlay).in_set(PanelsSet),
            );
    }
}

/// The egui pass systems that draw windows (after the status bar, so they
/// stay clear of it).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PanelsSet;

/// The panels a restricted session shows (`None`: every panel), e.g. a
/// user-study profile's.
#[derive(Resource, Default, Debug, Clone)]
pub struct ShownPanels(pub Option<Vec<Panel>>);

/// Run condition: `panel` is shown.
pub fn panel_shown(panel: Panel) -> impl Fn(Option<Res<ShownPanels>>) -> bool + Clone {
    move |shown: Option<Res<ShownPanels>>| crate::study::shows(shown.as_deref(), panel)
}

/// Whether the key-binding help is shown (F1 toggles it).
#[derive(Resource, Default)]
pub struct HelpVisible(pub bool);

fn toggle_help(keys: Res<ButtonInput<KeyCode>>, mut help: ResMut<HelpVisible>) {
    if keys.just_pressed(KeyCode::F1) {
        help.0 = !help.0;
    }
}

/// How the virtual probe is driven (F1 and the workflow panel's hint).
const VIRTUAL_PROBE_KEYS: &str = "W/S A/D Q/E move the tip along x, y, z of B; Shift + left drag moves it in the view, Shift + right drag turns it, Shift + wheel: depth; Home puts it back";

/// Every binding, for the F1 window (tested: nothing bound is left out).
pub fn help_lines() -> Vec<String> {
    let mut lines: Vec<String> = [
        "F1: show/hide this help",
        "Left drag: orbit, right/middle drag: pan, wheel: zoom (3-D view)",
        "V: AR camera view / orbit view",
        "T: simulated trace whole / growing with the playback (Fig. 4.10)",
        "Ctrl+S: save the session",
        "F12: save a screenshot (rpar-screenshot-N.png in $RPAR_SCREENSHOT_DIR, else the working folder)",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    lines.insert(4, format!("Virtual probe: {VIRTUAL_PROBE_KEYS}"));
    lines.extend(KEY_BINDINGS.iter().map(|(_, _, _, text)| (*text).to_owned()));
    lines.push("Panels: drag the column's left edge to resize it, click a section's title to fold it".to_owned());
    lines
}

fn help_overlay(mut contexts: EguiContexts, help: Res<HelpVisible>) -> Result {
    if !help.0 {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("Keys").anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0]).show(ctx, |ui| {
        for line in help_lines() {
            ui.label(line);
        }
    });
    Ok(())
}

/// The key of `action` as the help names it ("Space", "Ctrl+Z"), if bound.
pub fn key_of(action: ProbeAction) -> Option<&'static str> {
    KEY_BINDINGS.iter().find(|b| b.2 == action).and_then(|b| b.3.split(':').next())
}

/// A mode's step hint with the key of each action it names: "Primary at the
/// pick point" → "Primary [Space] at the pick point".
pub fn hint_with_keys(hint: &str) -> String {
    let mut out = String::with_capacity(hint.len() + 32);
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        out.push_str(word);
        if let Some(key) = action_named(word).and_then(key_of) {
            out.push_str(&format!(" [{key}]"));
        }
        word.clear();
    };
    for c in hint.chars() {
        if c.is_alphanumeric() {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

fn action_named(word: &str) -> Option<ProbeAction> {
    use ProbeAction::*;
    [Primary, Secondary, Release, Confirm, Cancel, Delete, Insert, Undo, Redo, NextStep, PreviousStep].into_iter().find(|a| a.to_string() == word)
}

/// The buttons of the workflow panel: every probe action, labelled with its key.
const ACTION_BUTTONS: [(ProbeAction, &str); 8] = [
    (ProbeAction::Primary, "Primary"),
    (ProbeAction::Release, "Release"),
    (ProbeAction::Secondary, "Secondary"),
    (ProbeAction::Delete, "Delete"),
    (ProbeAction::Insert, "Insert"),
    (ProbeAction::Cancel, "Cancel"),
    (ProbeAction::PreviousStep, "◀ Previous step"),
    (ProbeAction::NextStep, "Next step ▶"),
];

/// What the workflow panel shows, gathered from the session's resources.
#[derive(Debug, Clone, Default)]
pub struct WorkflowView {
    /// The mode's steps (title, hint); empty without a mode.
    pub steps: Vec<rpar_sdk::mode::StepInfo>,
    /// The current step.
    pub current: usize,
    /// The mode's parameters.
    pub parameters: Vec<rpar_sdk::mode::Parameter>,
    /// The mode's last refusal.
    pub last_error: Option<String>,
    /// The probe line ("probe tip (…) mm", "probe lost …").
    pub probe: String,
    /// Extra guidance (e.g. how to drive the virtual probe), if any.
    pub guidance: Option<String>,
}

/// The workflow panel's contents: the steps with the current one's hint
/// (its keys named), a button per probe action, the parameters, the last
/// refusal and the probe line. Buttons queue actions as their keys do.
pub fn workflow_contents(ui: &mut egui::Ui, view: &WorkflowView, actions: &mut Vec<ProbeAction>, pending: &mut PendingParameters) {
    if view.steps.is_empty() {
        ui.weak("no interaction mode active");
    }
    for (i, s) in view.steps.iter().enumerate() {
        if i == view.current {
            ui.strong(format!("▶ {}. {}", i + 1, s.title));
            ui.label(format!("next: {}", hint_with_keys(&s.hint)));
        } else {
            ui.label(format!("  {}. {}", i + 1, s.title));
        }
    }
    if !view.steps.is_empty() {
        ui.horizontal_wrapped(|ui| {
            for (action, label) in ACTION_BUTTONS {
                let text = match key_of(action) {
                    Some(k) => format!("{label} [{k}]"),
                    None => label.to_owned(),
                };
                if ui.button(text).clicked() {
                    actions.push(action);
                }
            }
        });
    }
    if !view.parameters.is_empty() {
        egui::CollapsingHeader::new("parameters").default_open(false).show(ui, |ui| parameter_editors(ui, &view.parameters, pending));
    }
    if let Some(e) = &view.last_error {
        ui.colored_label(egui::Color32::LIGHT_RED, e);
    }
    ui.separator();
    ui.label(&view.probe);
    if let Some(g) = &view.guidance {
        ui.weak(g);
    }
    ui.weak("F1: every key");
}

/// The probe line of the workflow panel.
pub fn probe_line(probe: &ProbeState) -> String {
    match (&probe.status, &probe.pose) {
        (None, _) => "no tracker".to_owned(),
        (Some(TrackerStatus::Failed(why)), _) => format!("tracker failed: {why}"),
        (Some(TrackerStatus::Lost { since_s }), _) => format!("probe lost {since_s:.1} s ago"),
        (Some(_), Some(p)) if p.stale => "probe pose stale".to_owned(),
        (Some(_), Some(p)) => {
            let t = p.tip.translation();
            // The measurement's own 1σ, when the tracker estimates it.
            let sigma = probe.tip_sigma_m.map(|s| format!(" ± {:.1}", s * 1e3)).unwrap_or_default();
            format!("probe tip ({:.0}, {:.0}, {:.0}){sigma} mm, confidence {:.2}", t.x * 1e3, t.y * 1e3, t.z * 1e3, p.confidence)
        }
        (Some(_), None) => "waiting for the probe".to_owned(),
    }
}

/// How to drive the probe, for the tracker in use: the virtual probe's
/// keys, or — when the camera tracker fails or loses the probe — the way to
/// work without a camera.
pub fn probe_guidance(manual: bool, status: Option<&TrackerStatus>) -> Option<String> {
    if manual {
        return Some(format!("virtual probe: {VIRTUAL_PROBE_KEYS}"));
    }
    match status {
        None | Some(TrackerStatus::Failed(_)) | Some(TrackerStatus::Lost { .. }) => {
            Some("no camera? `rpar edit --virtual-probe` drives the probe with the mouse and keys".to_owned())
        }
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn workflow_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut pending: ResMut<PendingParameters>,
    mut actions: ResMut<PendingActions>,
    providers: Res<Providers>,
    step: Res<State<WorkflowStep>>,
    feedback: Res<ModeFeedback>,
    probe: Res<ProbeState>,
    manual: Res<ManualProbe>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let (steps, parameters) = match &providers.mode {
        Some(mode) => {
            let m = mode.lock().unwrap_or_else(|e| e.into_inner());
            (m.steps(), m.parameters())
        }
        None => (Vec::new(), Vec::new()),
    };
    let view = WorkflowView {
        steps,
        current: step.get().0,
        parameters,
        last_error: feedback.last_error.clone(),
        probe: probe_line(&probe),
        guidance: probe_guidance(manual.0, probe.status.as_ref()),
    };
    dock.section(ctx, "Workflow", |ui| workflow_contents(ui, &view, &mut actions.0, &mut pending));
    Ok(())
}

/// One editor per mode parameter; a change is queued for the mode (which
/// may refuse it: the error shows under the workflow).
fn parameter_editors(ui: &mut egui::Ui, parameters: &[rpar_sdk::mode::Parameter], pending: &mut PendingParameters) {
    use rpar_sdk::mode::ParamValue;
    egui::Grid::new("mode-parameters").show(ui, |ui| {
        for p in parameters {
            ui.label(&p.label);
            let changed = match p.value.clone() {
                ParamValue::Float(mut v) => ui.add(egui::DragValue::new(&mut v).speed(0.5)).changed().then_some(ParamValue::Float(v)),
                ParamValue::Int(mut v) => ui.add(egui::DragValue::new(&mut v)).changed().then_some(ParamValue::Int(v)),
                ParamValue::Bool(mut v) => ui.checkbox(&mut v, "").changed().then_some(ParamValue::Bool(v)),
                ParamValue::Choice(v) => {
                    ui.label(v);
                    None
                }
            };
            if let Some(value) = changed {
                pending.0.push((p.name.clone(), value));
            }
            ui.end_row();
        }
    });
}

fn plugin_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    registry: Res<ProviderRegistry>,
    providers: Res<Providers>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    dock.section(ctx, "Plugins", |ui| {
            egui::Grid::new("providers").striped(true).show(ui, |ui| {
                for kind in ProviderKind::ALL {
                    ui.strong(kind.prefix());
                    let listed: Vec<_> = registry.0.providers(kind).collect();
                    if listed.is_empty() {
                        ui.weak("(none registered)");
                    } else {
                        let ids: Vec<String> = listed
                            .iter()
                            .map(|i| {
                                let mark = if providers.id(kind) == Some(&i.id) { "* " } else { "  " };
                                let origin = match &i.origin {
                                    rpar_sdk::Origin::Dynamic { path } => format!("  [{}]", path.file_name().unwrap_or_default().to_string_lossy()),
                                    _ => String::new(),
                                };
                                format!("{mark}{} {}{origin}", i.id, i.version)
                            })
                            .collect();
                        ui.label(ids.join("\n"));
                    }
                    ui.end_row();
                }
            });
            for e in registry.0.load_errors() {
                ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
            }
            if let Some(e) = &providers.error {
                ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
            }
        });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hints_name_the_key_of_each_action_they_mention() {
        assert_eq!(hint_with_keys("Primary at the pick point, then at the place point"), "Primary [Space] at the pick point, then at the place point");
        assert_eq!(
            hint_with_keys("Delete/Insert at the highlighted point or gap; Primary moves it"),
            "Delete [Delete]/Insert [Insert] at the highlighted point or gap; Primary [Space] moves it"
        );
        assert_eq!(hint_with_keys("The path is optimised; NextStep to simulate"), "The path is optimised; NextStep [PageDown] to simulate");
        assert_eq!(hint_with_keys("Secondary redefines"), "Secondary [X] redefines");
        assert_eq!(hint_with_keys("Primarily nothing"), "Primarily nothing", "whole words only");
        assert_eq!(hint_with_keys(""), "");
    }

    #[test]
    fn the_help_lists_every_binding_and_every_action_has_a_key_or_a_button() {
        let lines = help_lines();
        for (_, _, action, text) in KEY_BINDINGS {
            assert!(lines.iter().any(|l| l == text), "{action} missing from F1");
            assert!(key_of(action).is_some());
        }
        for needle in ["F1", "V:", "T:", "Ctrl+S", "W/S A/D Q/E", "Shift + left drag", "Home", "F12"] {
            assert!(lines.iter().any(|l| l.contains(needle)), "{needle} missing from F1");
        }
        // Every probe action reaches the mode from the panel too.
        for (action, _) in ACTION_BUTTONS {
            assert!(key_of(action).is_some(), "{action} has a button but no key");
        }
    }

    #[test]
    fn the_probe_line_states_the_tip_sigma_when_the_tracker_measures_one() {
        use rpar_sdk::{Frame, Pose, TrackedPose};
        let pose = TrackedPose {
            stamp: 1.0,
            tip: Pose::new(Frame::Base, Frame::Tip, nalgebra::Isometry3::translation(0.4, -0.05, 0.3)),
            confidence: 0.93,
            stale: false,
        };
        let mut probe = ProbeState { pose: Some(pose), status: Some(TrackerStatus::Tracking), tip_sigma_m: Some(0.00124) };
        assert_eq!(probe_line(&probe), "probe tip (400, -50, 300) ± 1.2 mm, confidence 0.93");
        probe.tip_sigma_m = None;
        assert_eq!(probe_line(&probe), "probe tip (400, -50, 300) mm, confidence 0.93");
    }

    #[test]
    fn without_a_camera_the_panel_says_how_to_work() {
        assert!(probe_guidance(true, Some(&TrackerStatus::Tracking)).is_some_and(|g| g.contains("W/S A/D Q/E")));
        let no_camera = probe_guidance(false, Some(&TrackerStatus::Failed("no device".into()))).expect("a hint");
        assert!(no_camera.contains("--virtual-probe"));
        assert!(probe_guidance(false, Some(&TrackerStatus::Lost { since_s: 2.0 })).is_some());
        assert_eq!(probe_guidance(false, Some(&TrackerStatus::Tracking)), None, "a tracked camera probe needs no hint");
    }
}
