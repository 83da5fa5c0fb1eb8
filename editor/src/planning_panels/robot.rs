//! The robot model panel (Fig. 6.1, §3.3.2, Table 6-1/6-2): the links of
//! the active robot with every parameter the model exposes
//! ([`RobotModel::parameters`]: D-H table, mass, centre of mass, inertia,
//! motor, friction, limits for the serial-chain models), a modification and
//! a creation mode, and saving the model in the formats it writes
//! ([`RobotModel::save_description`]). A saved model can be applied to the
//! live session (the robot provider that loads description files, the
//! events replayed on it). A model without editable parameters shows its
//! [`RobotModel::describe`] table.

use std::collections::BTreeMap;
use std::path::Path;

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use rpar_sdk::mode::ParamValue;
use rpar_sdk::{ProviderKind, Registry, RobotModel, RobotParameters};

use crate::providers::{ProviderRegistry, Providers};
use crate::session::EditorSession;

/// The panel's state.
#[derive(Resource, Debug)]
pub struct RobotPanel {
    /// The robot the parameters were read for (its provider id and options), and them.
    pub loaded: Option<(String, Option<RobotParameters>)>,
    /// The parameters being modified (modification / creation mode), if any.
    pub edit: Option<RobotParameters>,
    /// Where "Save" writes (the extension picks the format).
    pub save_path: String,
    /// The last save result.
    pub message: Option<Result<String, String>>,
    /// The description last saved, offered to plan the session with.
    pub saved: Option<std::path::PathBuf>,
    /// "Use in this session" was pressed: the file to switch to.
    pub use_request: Option<std::path::PathBuf>,
}

impl Default for RobotPanel {
    fn default() -> Self {
        Self { loaded: None, edit: None, save_path: "robot-modified.ron".into(), message: None, saved: None, use_request: None }
    }
}

/// Whether `edited` makes a valid model of `robot`'s kind (the model's own checks).
pub fn validate(robot: &dyn RobotModel, edited: &RobotParameters) -> Result<Box<dyn RobotModel>, String> {
    robot.with_parameters(edited).map_err(|e| e.to_string())
}

/// Validates `edited` and writes it to `path` in the format its extension names.
pub fn save(robot: &dyn RobotModel, edited: &RobotParameters, path: &Path) -> Result<String, String> {
    let model = validate(robot, edited)?;
    model.save_description(path).map_err(|e| e.to_string())?;
    Ok(format!("saved {}", path.display()))
}

/// Creation mode (Fig. 6.1): a new one-link robot to build up link by link,
/// from `template`'s first link (units and limits of a real motor as a start).
pub fn new_robot(template: &RobotParameters) -> RobotParameters {
    let mut r = template.clone();
    r.name = "new-robot".into();
    r.file = None;
    r.links.truncate(1);
    r
}

/// The robot provider and options that plan with a saved description file:
/// the first registered robot provider that loads files (option `path`).
pub fn use_robot_request(registry: &Registry, path: &Path) -> Option<(String, BTreeMap<String, String>)> {
    let loader = registry.providers(ProviderKind::Robot).find(|i| i.reads_option("path"))?;
    Some((loader.id.to_string(), [("path".to_owned(), path.display().to_string())].into_iter().collect()))
}

fn field(ui: &mut egui::Ui, value: &mut ParamValue, editing: bool) {
    match value {
        ParamValue::Float(v) if editing => {
            let speed = (v.abs() * 0.01).clamp(1e-4, 1.0);
            ui.add(egui::DragValue::new(v).speed(speed).max_decimals(6));
        }
        ParamValue::Int(i) if editing => {
            ui.add(egui::DragValue::new(i));
        }
        ParamValue::Bool(b) if editing => {
            ui.checkbox(b, "");
        }
        ParamValue::Float(v) => {
            ui.label(format!("{v}"));
        }
        ParamValue::Int(i) => {
            ui.label(format!("{i}"));
        }
        ParamValue::Bool(b) => {
            ui.label(format!("{b}"));
        }
        ParamValue::Choice(c) => {
            ui.label(c.as_str());
        }
    }
}

fn parameter_grid(ui: &mut egui::Ui, salt: impl std::hash::Hash + std::fmt::Debug, fields: &mut [rpar_sdk::mode::Parameter], editing: bool) {
    egui::Grid::new(salt).striped(true).show(ui, |ui| {
        for p in fields.iter_mut() {
            ui.label(&p.label);
            field(ui, &mut p.value, editing);
            ui.end_row();
        }
    });
}

fn description_table(ui: &mut egui::Ui, robot: &dyn RobotModel) {
    let d = robot.describe();
    egui::Grid::new("robot-description").striped(true).show(ui, |ui| {
        for h in ["joint", "kind", "range", "v max", "τ min … max", "Coulomb, viscous"] {
            ui.strong(h);
        }
        ui.end_row();
        for j in &d.joints {
            ui.label(&j.name);
            ui.label(&j.kind);
            ui.label(format!("{:.3} … {:.3}", j.range[0], j.range[1]));
            ui.label(format!("{:.3}", j.velocity_max));
            ui.label(format!("{:.2} … {:.2}", j.torque[0], j.torque[1]));
            ui.label(format!("{:.3}, {:.3}", j.coulomb, j.viscous));
            ui.end_row();
        }
    });
}

fn mode_buttons(ui: &mut egui::Ui, panel: &mut RobotPanel, loaded: &RobotParameters) {
    ui.horizontal(|ui| match &mut panel.edit {
        None => {
            if ui.button("Modify").clicked() {
                panel.edit = Some(loaded.clone());
            }
            if loaded.resizable && ui.button("New robot").clicked() {
                panel.edit = Some(new_robot(loaded));
            }
        }
        Some(m) => {
            if ui.button("Discard changes").clicked() {
                panel.edit = None;
                return;
            }
            if m.resizable {
                if ui.button("Add link").clicked() {
                    m.add_link();
                }
                if ui.add_enabled(m.links.len() > 1, egui::Button::new("Remove last link")).clicked() {
                    m.remove_last_link();
                }
            }
        }
    });
}

fn file_actions(ui: &mut egui::Ui, panel: &mut RobotPanel, robot: &dyn RobotModel, model: &RobotParameters, valid: bool, registry: &Registry) {
    let formats = robot.description_formats();
    if formats.is_empty() {
        return;
    }
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut panel.save_path).desired_width(220.0));
        let hint = format!("the extension picks the format: {}", formats.join(", "));
        if ui.add_enabled(valid, egui::Button::new("Save")).on_hover_text(hint).clicked() {
            let path = Path::new(panel.save_path.trim()).to_path_buf();
            let result = save(robot, model, &path);
            panel.saved = result.is_ok().then(|| std::path::absolute(&path).unwrap_or(path));
            panel.message = Some(result);
        }
        if let Some(saved) = panel.saved.clone()
            && use_robot_request(registry, &saved).is_some()
            && ui.button("Use in this session").on_hover_text("re-open the session with this model; the events are replayed on it").clicked()
        {
            panel.use_request = Some(saved);
        }
    });
}

fn parameters_view(ui: &mut egui::Ui, panel: &mut RobotPanel, robot: &dyn RobotModel, loaded: &RobotParameters, registry: &Registry) {
    let from = loaded.file.as_ref().map(|f| format!(", from {}", f.display())).unwrap_or_default();
    ui.label(format!("{} — {} links{from}", loaded.name, loaded.links.len()));
    mode_buttons(ui, panel, loaded);
    let editing = panel.edit.is_some();
    let mut model = panel.edit.clone().unwrap_or_else(|| loaded.clone());
    egui::ScrollArea::vertical().max_height(360.0).show(ui, |ui| {
        if !model.model.is_empty() {
            egui::CollapsingHeader::new("model").id_salt("robot-model-fields").show(ui, |ui| parameter_grid(ui, "robot-model-grid", &mut model.model, editing));
        }
        for (i, link) in model.links.iter_mut().enumerate() {
            egui::CollapsingHeader::new(link.title.as_str()).id_salt(("robot-link", i)).show(ui, |ui| {
                parameter_grid(ui, ("robot-link-grid", i), &mut link.fields, editing);
            });
        }
    });
    let validation = validate(robot, &model).map(|_| ());
    match &validation {
        Err(e) => {
            ui.colored_label(egui::Color32::LIGHT_RED, format!("invalid: {e}"));
        }
        Ok(()) if editing => {
            ui.colored_label(egui::Color32::LIGHT_GREEN, "valid — save it, then \"Use in this session\" to plan with it");
        }
        Ok(()) => {}
    }
    file_actions(ui, panel, robot, &model, validation.is_ok(), registry);
    if editing {
        panel.edit = Some(model);
    }
}

/// The robot model window.
pub fn robot_panel(
    mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>,
    mut panel: ResMut<RobotPanel>,
    providers: Res<Providers>,
    registry: Res<ProviderRegistry>,
    mut es: ResMut<EditorSession>,
) -> Result {
    if let Some(path) = panel.use_request.take() {
        match use_robot_request(&registry.0, &path) {
            Some(request) => es.robot_request = Some(request),
            None => panel.message = Some(Err("no robot provider loads description files".into())),
        }
    }
    let ctx = contexts.ctx_mut()?;
    let Some(robot) = providers.robot() else {
        return Ok(());
    };
    let id = providers.id(ProviderKind::Robot).map(|i| i.to_string()).unwrap_or_default();
    let options = es.session.as_ref().map(|s| s.task.robot_options.clone()).unwrap_or_default();
    let key = format!("{id} {options:?}");
    if panel.loaded.as_ref().is_none_or(|(k, _)| *k != key) {
        panel.loaded = Some((key, robot.parameters()));
        panel.edit = None;
    }
    dock.section(ctx, "Robot model", |ui| {
        ui.label(format!("{} ({id}), {} DOF", robot.name(), robot.dof()));
        match panel.loaded.as_ref().and_then(|(_, p)| p.clone()) {
            Some(params) => parameters_view(ui, &mut panel, robot.as_ref(), &params, &registry.0),
            None => {
                ui.weak("this model has no editable parameters; its joints:");
                description_table(ui, robot.as_ref());
            }
        }
        match &panel.message {
            Some(Ok(m)) => {
                ui.colored_label(egui::Color32::LIGHT_GREEN, m);
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, format!("not written: {e}"));
            }
            None => {}
        }
    });
    Ok(())
}

#[cfg(all(test, feature = "robot-serial"))]
mod tests {
    use super::*;
    use rpar_sdk::registry::RobotKind;
    use rpar_sdk::ProviderConfig;

    fn registry() -> Registry {
        crate::builtins::builtin_registry(&crate::assets::assets_root())
    }

    fn preset() -> Box<dyn RobotModel> {
        registry().create::<RobotKind>("robot/scorbot-er7", &ProviderConfig::default()).expect("preset")
    }

    fn set(p: &mut RobotParameters, link: usize, name: &str, v: f64) {
        *p.link_field_mut(link, name).unwrap_or_else(|| panic!("field {name}")) = ParamValue::Float(v);
    }

    #[test]
    fn the_active_robot_exposes_its_table_through_the_sdk() {
        let robot = preset();
        let p = robot.parameters().expect("a D-H model is editable");
        assert_eq!(p.links.len(), 5);
        assert!(p.file.as_ref().is_some_and(|f| f.ends_with("robot.ron")));
        assert!(p.links[1].fields.iter().any(|f| f.label == "mass (kg)"));
        let (id, options) = use_robot_request(&registry(), Path::new("x.ron")).expect("a loader");
        assert_eq!(options.get("path").map(String::as_str), Some("x.ron"));
        assert!(registry().info(&id).is_some_and(|i| i.reads_option("path")));
    }

    #[test]
    fn links_are_created_and_removed_and_the_chain_stays_valid() {
        let robot = preset();
        let mut r = new_robot(&robot.parameters().expect("editable"));
        assert_eq!(r.links.len(), 1);
        assert!(validate(robot.as_ref(), &r).is_ok(), "{:?}", validate(robot.as_ref(), &r).err());
        assert!(r.add_link() && r.add_link());
        assert_eq!(r.links.len(), 3);
        assert_eq!(r.links[2].name, "joint3");
        assert_eq!(validate(robot.as_ref(), &r).expect("valid").dof(), 3);
        assert!(r.remove_last_link() && r.remove_last_link());
        assert!(!r.remove_last_link(), "a chain keeps one link");
        assert_eq!(r.links.len(), 1);
    }

    #[test]
    fn invalid_values_are_errors_not_panics() {
        let robot = preset();
        let ok = robot.parameters().expect("editable");
        assert!(validate(robot.as_ref(), &ok).is_ok());
        let broken: [(&str, usize, &str, f64); 6] = [
            ("mass", 1, "mass_kg", -1.0),
            ("gear ratio", 0, "gear_ratio", 0.0),
            ("finite", 2, "a_mm", f64::NAN),
            ("empty", 3, "range_min", 500.0),
            ("> 0", 4, "effort_max", 0.0),
            ("inertia", 1, "ixx", -1.0),
        ];
        for (what, link, name, v) in broken {
            let mut r = ok.clone();
            set(&mut r, link, name, v);
            let e = validate(robot.as_ref(), &r).err().unwrap_or_else(|| panic!("{what}: accepted"));
            assert!(e.contains(what), "{what}: {e}");
        }
    }

    #[test]
    fn a_modified_model_saves_as_robot_ron_and_as_urdf() {
        let dir = std::env::temp_dir().join(format!("rpar-robot-panel-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let robot = preset();
        let mut r = robot.parameters().expect("editable");
        set(&mut r, 1, "mass_kg", 7.5);
        let ron = dir.join("robot.ron");
        save(robot.as_ref(), &r, &ron).expect("saved");
        let reg = registry();
        let (id, options) = use_robot_request(&reg, &ron).expect("a loader");
        let reloaded = reg.create::<RobotKind>(&id, &ProviderConfig { options }).expect("reloads");
        let mass = reloaded.parameters().and_then(|p| p.links[1].fields.iter().find(|f| f.name == "mass_kg").map(|f| f.value.clone()));
        assert_eq!(mass, Some(ParamValue::Float(7.5)));
        let urdf = dir.join("robot.urdf");
        save(robot.as_ref(), &r, &urdf).expect("exported");
        let from_urdf = reg.create::<RobotKind>(&id, &ProviderConfig::default().with("path", &urdf.display().to_string())).expect("URDF loads");
        assert_eq!(from_urdf.dof(), 5);
        assert!(from_urdf.parameters().is_none(), "a URDF model shows its description, not a D-H table");
        set(&mut r, 0, "gear_ratio", -2.0);
        let bad = dir.join("bad.ron");
        assert!(save(robot.as_ref(), &r, &bad).is_err() && !bad.exists(), "an invalid model is not written");
        let r = robot.parameters().expect("editable");
        assert!(save(robot.as_ref(), &r, &dir.join("no/such/dir/robot.ron")).is_err());
        assert!(save(robot.as_ref(), &r, &dir.join("robot.txt")).is_err_and(|e| e.contains(".ron")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
