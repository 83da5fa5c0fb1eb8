//! The session panel: save / save as, undo / redo of the mode's edits, the
//! status line (saved, opened, autosaved, unsaved changes) and the window
//! offered when a file did not open (with its newest autosave).

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

use super::{PanelAction, PanelActions};
use crate::session::{EditorSession, LoadFailure};

/// The panel's own state.
#[derive(Resource, Debug, Default)]
pub struct SessionPanel {
    /// The "save as" file name being typed.
    pub save_as: String,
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
pub fn session_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut panel: ResMut<SessionPanel>,
    es: Res<EditorSession>,
    time: Res<Time>,
    mut actions: ResMut<PanelActions>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Some(f) = &es.load_failure {
        load_failure_window(ctx, f, &mut actions);
    }
    dock.section(ctx, "Session", |ui| {
        let path = es.session.as_ref().map(|s| s.path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "(never saved)".into()));
        let open = path.is_some();
        ui.label(format!("file: {}", path.unwrap_or_else(|| "no session open".into())));
        ui.horizontal(|ui| {
            if ui.add_enabled(open, egui::Button::new("Save")).on_hover_text("Ctrl+S").clicked() {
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
            ui.add(egui::TextEdit::singleline(&mut panel.save_as).hint_text("path/to/session.ron").desired_width(260.0));
            let name = panel.save_as.trim();
            if ui.add_enabled(open && !name.is_empty(), egui::Button::new("Save as")).clicked() {
                actions.0.push(PanelAction::Save(Some(PathBuf::from(name))));
            }
        });
        let now = time.elapsed_secs_f64();
        let line = status_line(es.status.as_deref(), es.dirty, es.last_autosave.as_ref().map(|(p, t)| (p.as_path(), *t)), now);
        if es.dirty {
            ui.colored_label(egui::Color32::from_rgb(230, 180, 60), line);
        } else {
            ui.weak(line);
        }
    });
    Ok(())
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
