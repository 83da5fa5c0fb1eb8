//! The robot model panel (Fig. 6.1, §3.3.2, Table 6-1/6-2): the links of
//! the active robot with their D-H parameters, mass, centre of mass,
//! inertia, motor (rotor inertia, gear ratio), friction and joint limits,
//! and a modification mode that saves a new `robot.ron` or a URDF.
//!
//! The SDK's [`RobotModel`](rpar_sdk::RobotModel) exposes limits and
//! friction only, so the full description is re-read from the robot-serial
//! file the active provider was created from (the preset's `robot.ron`, or
//! the `path` option of `robot/serial-chain`). A modified model is written
//! to a file; it is not swapped into the live session.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use rpar_robot_serial::SerialRobot;
use rpar_robot_serial::chain::JointKind;
use rpar_robot_serial::dh::{DhJoint, DhRobotFile};
use rpar_robot_serial::resolve_robot_spec;
use rpar_sdk::{ProviderKind, RobotModel};

use crate::providers::Providers;
use crate::session::EditorSession;

/// What the panel knows of the active robot.
#[derive(Clone, Debug, PartialEq)]
pub enum Description {
    /// A D-H `robot.ron`: the full table.
    Dh {
        /// The file.
        file: PathBuf,
        /// Its content.
        robot: Box<DhRobotFile>,
    },
    /// A URDF: only the SDK's limits and friction are shown.
    Urdf {
        /// The file.
        file: PathBuf,
    },
}

/// The panel's state.
#[derive(Resource, Debug)]
pub struct RobotPanel {
    /// (provider id + path option) the description was loaded for, and it.
    pub loaded: Option<(String, Result<Description, String>)>,
    /// The model being modified (modification mode), if any.
    pub edit: Option<DhRobotFile>,
    /// Where "Save as robot.ron" writes.
    pub ron_path: String,
    /// Where "Export URDF" writes.
    pub urdf_path: String,
    /// The last save/export result.
    pub message: Option<Result<String, String>>,
    /// The robot.ron last saved, offered to plan the session with.
    pub saved: Option<std::path::PathBuf>,
    /// "Use in this session" was pressed: the file to switch to.
    pub use_request: Option<std::path::PathBuf>,
}

impl Default for RobotPanel {
    fn default() -> Self {
        Self { loaded: None, edit: None, ron_path: "robot-modified.ron".into(), urdf_path: "robot-modified.urdf".into(), message: None, saved: None, use_request: None }
    }
}

/// The robot-serial file the provider `robot_id` (with its `options`) was
/// created from.
pub fn description_file(robot_id: &str, options: &BTreeMap<String, String>, assets_root: &Path) -> Result<PathBuf, String> {
    let spec = match robot_id {
        "robot/scorbot-er7" => "scorbot-er7".to_owned(),
        "robot/serial-chain" => options.get("path").cloned().ok_or("robot/serial-chain without a `path` option")?,
        other => return Err(format!("{other} is not a robot-serial model: only its limits and friction are known (below)")),
    };
    resolve_robot_spec(&spec, assets_root).map_err(|e| e.to_string())
}

/// Reads the description at `file` (`.urdf`: not a D-H table).
pub fn load_description(file: &Path) -> Result<Description, String> {
    if file.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf")) {
        return Ok(Description::Urdf { file: file.to_owned() });
    }
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let robot = DhRobotFile::from_ron(&text, &file.display().to_string()).map_err(|e| e.to_string())?;
    Ok(Description::Dh { file: file.to_owned(), robot: Box::new(robot) })
}

fn check_joint(i: usize, j: &DhJoint) -> Result<(), String> {
    let at = |what: &str| format!("joint {} ({}): {what}", i + 1, j.name);
    let d = &j.dynamics;
    let l = &j.limits;
    let values = [j.theta_deg, j.d_mm, j.a_mm, j.alpha_deg, l.range_deg_or_mm.0, l.range_deg_or_mm.1, l.velocity_max_si, l.effort_max_si, d.mass_kg];
    if !values.iter().chain(&d.com_mm).chain(&d.inertia_kgm2).all(|v| v.is_finite()) {
        return Err(at("every value must be a finite number"));
    }
    if d.mass_kg < 0.0 {
        return Err(at(&format!("mass {} kg must be >= 0", d.mass_kg)));
    }
    if !(d.gear_ratio.is_finite() && d.gear_ratio > 0.0) {
        return Err(at(&format!("gear ratio {} must be > 0", d.gear_ratio)));
    }
    if !(d.motor_inertia_kgm2.is_finite() && d.motor_inertia_kgm2 >= 0.0) {
        return Err(at(&format!("rotor inertia {} kg·m² must be >= 0", d.motor_inertia_kgm2)));
    }
    if !(d.viscous_si >= 0.0 && d.coulomb_si >= 0.0) {
        return Err(at("friction coefficients must be >= 0"));
    }
    if l.range_deg_or_mm.0 >= l.range_deg_or_mm.1 {
        return Err(at(&format!("range {} … {} is empty", l.range_deg_or_mm.0, l.range_deg_or_mm.1)));
    }
    if l.velocity_max_si <= 0.0 || l.effort_max_si <= 0.0 {
        return Err(at("velocity and torque bounds must be > 0"));
    }
    Ok(())
}

/// Whether `robot` is a model robot-serial accepts (the panel's checks,
/// then the plugin's own: limits, symmetric PSD inertia, chain).
pub fn validate_description(robot: &DhRobotFile) -> Result<SerialRobot, String> {
    if robot.name.trim().is_empty() {
        return Err("the model needs a name".into());
    }
    for (i, j) in robot.joints.iter().enumerate() {
        check_joint(i, j)?;
    }
    SerialRobot::from_dh(robot.clone()).map_err(|e| e.to_string())
}

/// Validates `robot` and writes it as `robot.ron` to `path`.
pub fn save_description(robot: &DhRobotFile, path: &Path) -> Result<String, String> {
    let model = validate_description(robot)?;
    model.save_ron(path).map_err(|e| e.to_string())?;
    Ok(format!("saved {}; open a task using it to plan with it", path.display()))
}

/// Validates `robot` and writes it as URDF to `path`.
pub fn export_urdf(robot: &DhRobotFile, path: &Path) -> Result<String, String> {
    let model = validate_description(robot)?;
    std::fs::write(path, model.to_urdf()).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(format!("exported {}", path.display()))
}

/// A value: a drag value in modification mode, else a label.
fn value(ui: &mut egui::Ui, v: &mut f64, editing: bool, speed: f64, unit: &str) -> bool {
    if editing {
        ui.add(egui::DragValue::new(v).speed(speed).max_decimals(6).suffix(unit.to_owned())).changed()
    } else {
        ui.label(format!("{v}{unit}"));
        false
    }
}

fn row(ui: &mut egui::Ui, name: &str, values: &mut [(&mut f64, f64, &str)], editing: bool) -> bool {
    ui.label(name);
    let mut changed = false;
    ui.horizontal(|ui| {
        for (v, speed, unit) in values.iter_mut() {
            changed |= value(ui, v, editing, *speed, unit);
        }
    });
    ui.end_row();
    changed
}

fn joint_grid(ui: &mut egui::Ui, i: usize, j: &mut DhJoint, editing: bool) -> bool {
    let angle = if j.kind == JointKind::Revolute { "°" } else { " mm" };
    let d = &mut j.dynamics;
    let l = &mut j.limits;
    let mut c = false;
    egui::Grid::new(("robot-joint", i)).striped(true).show(ui, |ui| {
        c |= row(ui, "D-H θ, d, a, α", &mut [(&mut j.theta_deg, 0.5, "°"), (&mut j.d_mm, 1.0, " mm"), (&mut j.a_mm, 1.0, " mm"), (&mut j.alpha_deg, 0.5, "°")], editing);
        c |= row(ui, "range", &mut [(&mut l.range_deg_or_mm.0, 1.0, angle), (&mut l.range_deg_or_mm.1, 1.0, angle)], editing);
        c |= row(ui, "v max, τ max", &mut [(&mut l.velocity_max_si, 0.01, ""), (&mut l.effort_max_si, 0.1, "")], editing);
        if let Some(tmin) = &mut l.effort_min_si {
            c |= row(ui, "τ min", &mut [(tmin, 0.1, "")], editing);
        }
        c |= row(ui, "mass", &mut [(&mut d.mass_kg, 0.01, " kg")], editing);
        let [cx, cy, cz] = &mut d.com_mm;
        c |= row(ui, "COM", &mut [(cx, 1.0, " mm"), (cy, 1.0, " mm"), (cz, 1.0, " mm")], editing);
        let [ixx, iyy, izz, ixy, ixz, iyz] = &mut d.inertia_kgm2;
        c |= row(ui, "Ixx, Iyy, Izz (kg·m²)", &mut [(ixx, 0.001, ""), (iyy, 0.001, ""), (izz, 0.001, "")], editing);
        c |= row(ui, "Ixy, Ixz, Iyz (kg·m²)", &mut [(ixy, 0.001, ""), (ixz, 0.001, ""), (iyz, 0.001, "")], editing);
        c |= row(ui, "motor I_m (kg·m²), gear r", &mut [(&mut d.motor_inertia_kgm2, 1e-6, ""), (&mut d.gear_ratio, 1.0, "")], editing);
        ui.label("reflected I_m·r²");
        ui.label(format!("{:.6} kg·m²", d.motor_inertia_kgm2 * d.gear_ratio * d.gear_ratio));
        ui.end_row();
        c |= row(ui, "friction viscous, Coulomb", &mut [(&mut d.viscous_si, 0.01, ""), (&mut d.coulomb_si, 0.1, "")], editing);
    });
    c
}

fn sdk_limits(ui: &mut egui::Ui, robot: &dyn RobotModel) {
    egui::Grid::new("robot-sdk-limits").striped(true).show(ui, |ui| {
        for h in ["joint", "range", "v max", "τ min … max", "Coulomb, viscous"] {
            ui.strong(h);
        }
        ui.end_row();
        for (i, l) in robot.limits().joints().iter().enumerate() {
            ui.label(format!("{}", i + 1));
            ui.label(format!("{:.3} … {:.3}", l.position_min, l.position_max));
            ui.label(format!("{:.3}", l.velocity_max));
            ui.label(format!("{:.2} … {:.2}", l.torque_min, l.torque_max));
            let f = robot.friction().get(i);
            ui.label(f.map(|f| format!("{:.3}, {:.3}", f.coulomb, f.viscous)).unwrap_or_default());
            ui.end_row();
        }
    });
}

fn file_actions(ui: &mut egui::Ui, panel: &mut RobotPanel, model: &DhRobotFile, valid: bool) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut panel.ron_path).desired_width(220.0));
        if ui.add_enabled(valid, egui::Button::new("Save as robot.ron")).clicked() {
            let path = Path::new(panel.ron_path.trim()).to_path_buf();
            let result = save_description(model, &path);
            panel.saved = result.is_ok().then(|| std::path::absolute(&path).unwrap_or(path));
            panel.message = Some(result);
        }
        if let Some(saved) = panel.saved.clone()
            && ui.button("Use in this session").on_hover_text("re-open the session with this model (robot/serial-chain); the events are replayed on it").clicked()
        {
            panel.use_request = Some(saved);
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut panel.urdf_path).desired_width(220.0));
        if ui.add_enabled(valid, egui::Button::new("Export URDF")).clicked() {
            panel.message = Some(export_urdf(model, Path::new(panel.urdf_path.trim())));
        }
    });
}

/// Creation mode (Fig. 6.1): a new link appended after the last, a copy of
/// it renamed, so the chain stays valid and the user edits from there.
pub fn add_link(model: &mut DhRobotFile) {
    if let Some(last) = model.joints.last().cloned() {
        let mut j = last;
        j.name = format!("joint{}", model.joints.len() + 1);
        model.joints.push(j);
    }
}

/// Removes the last link; a chain keeps at least one.
pub fn remove_last_link(model: &mut DhRobotFile) -> bool {
    if model.joints.len() > 1 {
        model.joints.pop();
        true
    } else {
        false
    }
}

/// A new one-link robot to build up link by link, from `template`'s first
/// joint (units and limits of a real motor as a start).
pub fn new_robot(template: &DhRobotFile) -> DhRobotFile {
    let mut r = template.clone();
    r.name = "new-robot".into();
    r.joints.truncate(1);
    r
}

/// The provider and options that plan with a saved robot.ron.
pub fn use_robot_request(path: &Path) -> (String, std::collections::BTreeMap<String, String>) {
    ("robot/serial-chain".to_owned(), [("path".to_owned(), path.display().to_string())].into_iter().collect())
}

fn dh_view(ui: &mut egui::Ui, panel: &mut RobotPanel, file: &Path, loaded: &DhRobotFile) {
    ui.label(format!("{} — {} joints, from {}", loaded.name, loaded.joints.len(), file.display()));
    ui.horizontal(|ui| {
        if panel.edit.is_none() {
            if ui.button("Modify").clicked() {
                panel.edit = Some(loaded.clone());
            }
            if ui.button("New robot").clicked() {
                panel.edit = Some(new_robot(loaded));
            }
        } else {
            if ui.button("Discard changes").clicked() {
                panel.edit = None;
            }
            if let Some(m) = &mut panel.edit {
                if ui.button("Add link").clicked() {
                    add_link(m);
                }
                if ui.add_enabled(m.joints.len() > 1, egui::Button::new("Remove last link")).clicked() {
                    remove_last_link(m);
                }
            }
        }
    });
    let editing = panel.edit.is_some();
    let mut model = panel.edit.clone().unwrap_or_else(|| loaded.clone());
    egui::ScrollArea::vertical().max_height(360.0).show(ui, |ui| {
        for (i, j) in model.joints.iter_mut().enumerate() {
            let kind = if j.kind == JointKind::Revolute { "revolute" } else { "prismatic" };
            egui::CollapsingHeader::new(format!("{} {} ({kind})", i + 1, j.name)).id_salt(("robot-link", i)).show(ui, |ui| {
                joint_grid(ui, i, j, editing);
            });
        }
    });
    let validation = validate_description(&model).map(|_| ());
    if let Err(e) = &validation {
        ui.colored_label(egui::Color32::LIGHT_RED, format!("invalid: {e}"));
    } else if editing {
        ui.colored_label(egui::Color32::LIGHT_GREEN, "valid — save it, then \"Use in this session\" to plan with it");
    }
    file_actions(ui, panel, &model, validation.is_ok());
    if editing {
        panel.edit = Some(model);
    }
}

/// The robot model window.
pub fn robot_panel(mut contexts: EguiContexts, mut panel: ResMut<RobotPanel>, providers: Res<Providers>, mut es: ResMut<EditorSession>) -> Result {
    if let Some(path) = panel.use_request.take() {
        es.robot_request = Some(use_robot_request(&path));
    }
    let ctx = contexts.ctx_mut()?;
    let Some(robot) = providers.robot() else {
        return Ok(());
    };
    let id = providers.id(ProviderKind::Robot).map(|i| i.to_string()).unwrap_or_default();
    let options = es.session.as_ref().map(|s| s.task.robot_options.clone()).unwrap_or_default();
    let key = format!("{id} {}", options.get("path").cloned().unwrap_or_default());
    if panel.loaded.as_ref().is_none_or(|(k, _)| *k != key) {
        let desc = description_file(&id, &options, &crate::assets::assets_root()).and_then(|f| load_description(&f));
        panel.loaded = Some((key, desc));
        panel.edit = None;
    }
    let r = ctx.content_rect();
    egui::Window::new("Robot model").default_open(false).default_pos([r.center().x - 150.0, r.bottom() - 60.0]).default_width(480.0).show(ctx, |ui| {
        ui.label(format!("{} ({id}), {} DOF", robot.name(), robot.dof()));
        let loaded = panel.loaded.as_ref().map(|(_, d)| d.clone());
        match loaded {
            Some(Ok(Description::Dh { file, robot: dh })) => dh_view(ui, &mut panel, &file, &dh),
            Some(Ok(Description::Urdf { file })) => {
                ui.weak(format!("URDF model ({}): no D-H table; limits and friction:", file.display()));
                sdk_limits(ui, robot.as_ref());
            }
            Some(Err(e)) => {
                ui.weak(e);
                sdk_limits(ui, robot.as_ref());
            }
            None => {}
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

#[cfg(test)]
mod tests {
    use super::*;

    fn preset() -> DhRobotFile {
        let file = description_file("robot/scorbot-er7", &BTreeMap::new(), &crate::assets::assets_root()).expect("preset file");
        match load_description(&file).expect("loads") {
            Description::Dh { robot, .. } => *robot,
            other => panic!("expected a D-H table, got {other:?}"),
        }
    }

    #[test]
    fn the_active_robot_is_found_through_its_provider_id() {
        let root = crate::assets::assets_root();
        let robot = preset();
        assert_eq!(robot.joints.len(), 5);
        let mut options = BTreeMap::new();
        assert!(description_file("robot/serial-chain", &options, &root).is_err());
        options.insert("path".to_owned(), "scorbot-er7".to_owned());
        assert!(description_file("robot/serial-chain", &options, &root).is_ok_and(|p| p.ends_with("robot.ron")));
        assert!(description_file("robot/other", &options, &root).is_err_and(|e| e.contains("not a robot-serial model")));
    }

    #[test]
    fn links_are_created_and_removed_and_the_chain_stays_valid() {
        let mut r = new_robot(&preset());
        assert_eq!(r.joints.len(), 1);
        assert!(validate_description(&r).is_ok(), "{:?}", validate_description(&r).err());
        add_link(&mut r);
        add_link(&mut r);
        assert_eq!(r.joints.len(), 3);
        assert_eq!(r.joints[2].name, "joint3");
        assert!(validate_description(&r).is_ok());
        assert!(remove_last_link(&mut r) && remove_last_link(&mut r));
        assert!(!remove_last_link(&mut r), "a chain keeps one link");
        assert_eq!(r.joints.len(), 1);
    }

    #[test]
    fn invalid_values_are_errors_not_panics() {
        let ok = preset();
        assert!(validate_description(&ok).is_ok());
        type Breakage = (&'static str, fn(&mut DhRobotFile));
        let broken: [Breakage; 6] = [
            ("mass", |r| r.joints[1].dynamics.mass_kg = -1.0),
            ("gear ratio", |r| r.joints[0].dynamics.gear_ratio = 0.0),
            ("finite", |r| r.joints[2].a_mm = f64::NAN),
            ("empty", |r| r.joints[3].limits.range_deg_or_mm = (10.0, -10.0)),
            ("> 0", |r| r.joints[4].limits.effort_max_si = 0.0),
            ("inertia", |r| r.joints[1].dynamics.inertia_kgm2 = [-1.0, 0.1, 0.1, 0.0, 0.0, 0.0]),
        ];
        for (what, f) in broken {
            let mut r = ok.clone();
            f(&mut r);
            let e = validate_description(&r).err().unwrap_or_else(|| panic!("{what}: accepted"));
            assert!(e.contains(what), "{what}: {e}");
        }
    }

    #[test]
    fn a_modified_model_saves_as_robot_ron_and_exports_as_urdf() {
        let dir = std::env::temp_dir().join(format!("rpar-robot-panel-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let mut r = preset();
        r.joints[1].dynamics.mass_kg = 7.5;
        let ron = dir.join("robot.ron");
        let msg = save_description(&r, &ron).expect("saved");
        assert!(msg.contains("open a task using it"));
        match load_description(&ron).expect("reloads") {
            Description::Dh { robot, .. } => assert_eq!(robot.joints[1].dynamics.mass_kg, 7.5),
            other => panic!("{other:?}"),
        }
        let urdf = dir.join("robot.urdf");
        export_urdf(&r, &urdf).expect("exported");
        assert!(SerialRobot::load_urdf(&urdf).is_ok_and(|m| m.dof() == 5));
        r.joints[0].dynamics.gear_ratio = -2.0;
        let bad = dir.join("bad.ron");
        assert!(save_description(&r, &bad).is_err() && !bad.exists(), "an invalid model is not written");
        assert!(save_description(&preset(), &dir.join("no/such/dir/robot.ron")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
