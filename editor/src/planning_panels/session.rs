//! The session panel: save / save as task, undo / redo of the mode's edits,
//! "New task" (mode, robot, optional template), the status line (saved,
//! opened, autosaved, unsaved changes) and the window offered when a file
//! did not open (with its newest autosave).

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

use super::{PanelAction, PanelActions};
use crate::session::{EditorSession, LoadFailure, NewTask};

/// The panel's own state.
#[derive(Resource, Debug, Default)]
pub struct SessionPanel {
    /// The "save as" file name being typed.
    pub save_as: String,
    /// The "New task" form: mode id (empty: the active one).
    pub new_mode: String,
    /// Robot id (empty: the active one).
    pub new_robot: String,
    /// Template task file (`None`: blank).
    pub new_template: Option<PathBuf>,
}

/// What the "New task" form offers: registered modes and robots (ids), the
/// shipped task files as templates, and the active mode and robot.
#[derive(Debug, Clone, Default)]
pub struct NewTaskChoices {
    /// Mode ids.
    pub modes: Vec<String>,
    /// Robot ids.
    pub robots: Vec<String>,
    /// Template files.
    pub templates: Vec<PathBuf>,
    /// The active mode id.
    pub active_mode: Option<String>,
    /// The active robot id.
    pub active_robot: Option<String>,
}

impl NewTaskChoices {
    /// From the registry, the active providers and the shipped tasks folder.
    pub fn gather(registry: &rpar_sdk::Registry, providers: &crate::providers::Providers, tasks_dir: &Path) -> Self {
        use rpar_sdk::ProviderKind;
        let ids = |k| registry.providers(k).map(|i| i.id.to_string()).collect::<Vec<_>>();
        let mut templates: Vec<PathBuf> = std::fs::read_dir(tasks_dir)
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "ron")).collect())
            .unwrap_or_default();
        templates.sort();
        Self {
            modes: ids(ProviderKind::Mode),
            robots: ids(ProviderKind::Robot),
            templates,
            active_mode: providers.id(ProviderKind::Mode).map(|i| i.to_string()),
            active_robot: providers.id(ProviderKind::Robot).map(|i| i.to_string()),
        }
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string())
}

fn id_combo(ui: &mut egui::Ui, salt: &str, value: &mut String, active: Option<&String>, ids: &[String]) {
    if value.is_empty()
        && let Some(a) = active
    {
        value.clone_from(a);
    }
    egui::ComboBox::from_id_salt(salt).selected_text(value.as_str()).width(200.0).show_ui(ui, |ui| {
        for id in ids {
            ui.selectable_value(value, id.clone(), id);
        }
    });
}

/// The "New task" form; queues [`PanelAction::NewTask`] on Create.
fn new_task_form(ui: &mut egui::Ui, panel: &mut SessionPanel, choices: &NewTaskChoices, actions: &mut PanelActions) {
    let templated = panel.new_template.is_some();
    egui::Grid::new("new-task").show(ui, |ui| {
        ui.label("template");
        let shown = panel.new_template.as_deref().map(file_name).unwrap_or_else(|| "none (blank page)".into());
        egui::ComboBox::from_id_salt("new-task-template").selected_text(shown).width(200.0).show_ui(ui, |ui| {
            ui.selectable_value(&mut panel.new_template, None, "none (blank page)");
            for t in &choices.templates {
                ui.selectable_value(&mut panel.new_template, Some(t.clone()), file_name(t));
            }
        });
        ui.end_row();
        ui.add_enabled_ui(!templated, |ui| ui.label("mode"));
        ui.add_enabled_ui(!templated, |ui| id_combo(ui, "new-task-mode", &mut panel.new_mode, choices.active_mode.as_ref(), &choices.modes));
        ui.end_row();
        ui.add_enabled_ui(!templated, |ui| ui.label("robot"));
        ui.add_enabled_ui(!templated, |ui| id_combo(ui, "new-task-robot", &mut panel.new_robot, choices.active_robot.as_ref(), &choices.robots));
        ui.end_row();
    });
    if templated {
        ui.weak("the template's mode, robot, volumes and settings; no events");
    }
    let ready = templated || !(panel.new_mode.is_empty() || panel.new_robot.is_empty());
    if ui.add_enabled(ready, egui::Button::new("Create")).on_hover_text("start this task in place of the session (save first to keep it)").clicked() {
        actions.0.push(PanelAction::NewTask(NewTask { mode: panel.new_mode.clone(), robot: panel.new_robot.clone(), template: panel.new_template.clone() }));
    }
}

/// "12 s ago", "3 min ago".
fn ago(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s < 90.0 { format!("{s:.0} s ago") } else { format!("{:.0} min ago", s / 60.0) }
}

/// The status line: the last save/open message, unsaved changes, the last autosave.
pub fn status_line(status: Option<&str>, dirty: bool, last_autosave: Option<(&Path, f64)>, now: f64) -> String {
    let mut parts: Vec<String> = Vec::new();
    if let Some(s) = status {
        parts.push(s.to_owned());
    }
    parts.push(if dirty { "unsaved changes".to_owned() } else { "no unsaved changes".to_owned() });
    match last_autosave {
        Some((p, _)) if p.as_os_str().is_empty() => parts.push("autosave failed (see the log)".to_owned()),
        Some((p, t)) => parts.push(format!("autosaved {} to {}", ago(now - t), p.display())),
        None => {}
    }
    parts.join(" · ")
}

/// The buttons of the "could not open" window: (label, action).
pub fn load_failure_choices(failure: &LoadFailure) -> Vec<(String, PanelAction)> {
    let mut out = Vec::new();
    if let Some(a) = &failure.autosave {
        out.push((format!("Open the last autosave ({})", a.display()), PanelAction::Open(a.clone())));
    }
    out.push(("Continue".to_owned(), PanelAction::DismissLoadFailure));
    out
}

fn load_failure_window(ctx: &egui::Context, failure: &LoadFailure, actions: &mut PanelActions) {
    egui::Modal::new(egui::Id::new("load-failure")).show(ctx, |ui| {
        ui.set_max_width(520.0);
        ui.heading(format!("Could not open {}", failure.path.display()));
        ui.colored_label(egui::Color32::LIGHT_RED, &failure.message);
        ui.separator();
        ui.horizontal_wrapped(|ui| {
            for (label, action) in load_failure_choices(failure) {
                if ui.button(label).clicked() {
                    // Opening the autosave also closes this window (on success).
                    actions.0.push(action);
                }
            }
        });
    });
}

/// The session window, and the "could not open" window when needed.
#[allow(clippy::too_many_arguments)] // a Bevy system's resources
pub fn session_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut panel: ResMut<SessionPanel>,
    es: Res<EditorSession>,
    time: Res<Time>,
    registry: Res<crate::providers::ProviderRegistry>,
    providers: Res<crate::providers::Providers>,
    mut actions: ResMut<PanelActions>,
    mut choices: Local<Option<NewTaskChoices>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Some(f) = &es.load_failure {
        load_failure_window(ctx, f, &mut actions);
    }
    // Gathered once; the active providers follow the session.
    let choices = choices.get_or_insert_with(|| NewTaskChoices::gather(&registry.0, &providers, &crate::assets::assets_root().join("tasks")));
    choices.active_mode = providers.id(rpar_sdk::ProviderKind::Mode).map(|i| i.to_string());
    choices.active_robot = providers.id(rpar_sdk::ProviderKind::Robot).map(|i| i.to_string());
    let now = time.elapsed_secs_f64();
    dock.section(ctx, "Session", |ui| session_contents(ui, &mut panel, &es, now, choices, &mut actions));
    Ok(())
}

/// The session panel's contents (drawn by [`session_panel`]; tested alone).
pub(crate) fn session_contents(ui: &mut egui::Ui, panel: &mut SessionPanel, es: &EditorSession, now: f64, choices: &NewTaskChoices, actions: &mut PanelActions) {
    let path = es.session.as_ref().map(|s| s.path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "(never saved)".into()));
    let open = path.is_some();
    ui.label(format!("file: {}", path.unwrap_or_else(|| "no session open".into())));
    ui.horizontal(|ui| {
        let saved_before = es.session.as_ref().is_some_and(|s| s.path.is_some());
        if ui.add_enabled(saved_before, egui::Button::new("Save")).on_hover_text("Ctrl+S").clicked() {
            actions.0.push(PanelAction::Save(None));
        }
        if ui.add_enabled(open, egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
            actions.0.push(PanelAction::Undo);
        }
        if ui.add_enabled(open, egui::Button::new("Redo")).on_hover_text("Ctrl+Y").clicked() {
            actions.0.push(PanelAction::Redo);
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut panel.save_as).hint_text("path/to/task.ron").desired_width(220.0));
        let name = panel.save_as.trim();
        if ui
            .add_enabled(open && !name.is_empty(), egui::Button::new("Save as task"))
            .on_hover_text("write the task with everything done so far: `rpar plan` runs it, `rpar edit` opens it")
            .clicked()
        {
            actions.0.push(PanelAction::Save(Some(PathBuf::from(name))));
        }
    });
    egui::CollapsingHeader::new("New task").id_salt("new-task-header").default_open(!open).show(ui, |ui| new_task_form(ui, panel, choices, actions));
    let line = status_line(es.status.as_deref(), es.dirty, es.last_autosave.as_ref().map(|(p, t)| (p.as_path(), *t)), now);
    if es.dirty {
        ui.colored_label(egui::Color32::from_rgb(230, 180, 60), line);
    } else {
        ui.weak(line);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_line_says_what_happened_and_what_is_unsaved() {
        assert_eq!(status_line(None, false, None, 0.0), "no unsaved changes");
        let line = status_line(Some("saved a.ron"), true, Some((Path::new("/tmp/auto.ron"), 10.0)), 22.4);
        assert_eq!(line, "saved a.ron · unsaved changes · autosaved 12 s ago to /tmp/auto.ron");
        assert!(status_line(None, true, Some((Path::new("x"), 0.0)), 600.0).contains("10 min ago"));
        assert!(status_line(None, true, Some((Path::new(""), 0.0)), 1.0).contains("autosave failed"));
    }

    #[test]
    fn a_failed_open_offers_the_autosave_when_there_is_one() {
        let mut f = LoadFailure { path: "task.ron".into(), message: "1:3: expected ','".into(), autosave: None };
        let choices = load_failure_choices(&f);
        assert_eq!(choices, vec![("Continue".to_owned(), PanelAction::DismissLoadFailure)]);
        f.autosave = Some("/auto/task.ron".into());
        let choices = load_failure_choices(&f);
        assert_eq!(choices[0], ("Open the last autosave (/auto/task.ron)".to_owned(), PanelAction::Open("/auto/task.ron".into())));
        assert_eq!(choices.len(), 2);
    }
}
