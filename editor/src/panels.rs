//! egui panels: the plugin list (active provider of each kind, load
//! errors), the active mode's workflow, tracker status, and the key help.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use rpar_sdk::{ProviderKind, TrackerStatus};
use rpar_study::Panel;

use crate::interaction::{KEY_BINDINGS, ModeFeedback, PendingParameters, ProbeState, WorkflowStep};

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

fn help_overlay(mut contexts: EguiContexts, help: Res<HelpVisible>) -> Result {
    if !help.0 {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    egui::Window::new("Keys").anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0]).show(ctx, |ui| {
        ui.label("F1: show/hide this help");
        ui.label("Left drag: orbit, right/middle drag: pan, wheel: zoom");
        ui.label("V: AR camera view / orbit view");
        ui.label("T: simulated trace whole / growing with the playback (Fig. 4.10)");
        ui.label("Virtual probe: W/S A/D Q/E move along x, y, z of B; Shift + left drag moves, Shift + right drag turns, Shift + wheel: depth");
        ui.label("Ctrl+S: save the session");
        for (_, _, _, text) in KEY_BINDINGS {
            ui.label(text);
        }
    });
    Ok(())
}

fn workflow_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut pending: ResMut<PendingParameters>,
    providers: Res<Providers>,
    step: Res<State<WorkflowStep>>,
    feedback: Res<ModeFeedback>,
    probe: Res<ProbeState>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    dock.section(ctx, "Workflow", |ui| {
            match &providers.mode {
                Some(mode) => {
                    let (steps, parameters) = {
                        let m = mode.lock().unwrap_or_else(|e| e.into_inner());
                        (m.steps(), m.parameters())
                    };
                    for (i, s) in steps.iter().enumerate() {
                        if i == step.get().0 {
                            ui.strong(format!("▶ {}", s.title));
                            ui.weak(&s.hint);
                        } else {
                            ui.label(format!("  {}", s.title));
                        }
                    }
                    if !parameters.is_empty() {
                        egui::CollapsingHeader::new("parameters").default_open(false).show(ui, |ui| parameter_editors(ui, &parameters, &mut pending));
                    }
                }
                None => {
                    ui.weak("no interaction mode active");
                }
            }
            if let Some(e) = &feedback.last_error {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            ui.separator();
            let tracker = match (&probe.status, &probe.pose) {
                (None, _) => "no tracker".to_owned(),
                (Some(TrackerStatus::Failed(why)), _) => format!("tracker failed: {why}"),
                (Some(TrackerStatus::Lost { since_s }), _) => format!("probe lost {since_s:.1} s ago"),
                (Some(_), Some(p)) if p.stale => "probe pose stale".to_owned(),
                (Some(_), Some(p)) => {
                    let t = p.tip.translation();
                    format!("probe tip ({:.0}, {:.0}, {:.0}) mm, confidence {:.2}", t.x * 1e3, t.y * 1e3, t.z * 1e3, p.confidence)
                }
                (Some(_), None) => "waiting for the probe".to_owned(),
            };
            ui.label(tracker);
            ui.weak("F1: keys");
        });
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
