//! The cell setup panel: the commissioning steps of the active tracker
//! (`Tracker::setup_steps`: calibrate the probe's markers, the tip, register
//! the robot base) run on the tracker's own frames with live feedback, the
//! base axes drawn where a new registration puts them, and the results
//! stored in the cell file (`rpar_sdk::cell`) — the one `rpar edit --cell`
//! (or the task's `cell`) opened, or a new one.

use std::path::PathBuf;

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use rpar_sdk::cell::{Cell, CellFiducial};
use rpar_sdk::setup::{SetupOutcome, SetupProgress, SetupStep, SetupStepKind};
use rpar_sdk::{Pose, ProviderKind, Tracker};

use crate::providers::Providers;

/// Pairs each step reads by default (≈ 1–3 s of a 30 Hz camera).
const DEFAULT_FRAMES: [(SetupStepKind, usize); 3] = [(SetupStepKind::CalibrateProbe, 90), (SetupStepKind::CalibrateTip, 60), (SetupStepKind::Register, 30)];

/// The panel's state: the cell, the fiducial being edited, the step's
/// progress and the results not yet stored.
#[derive(Resource, Debug, Clone)]
pub struct CellSetup {
    /// The cell file results are stored in (created on save when missing).
    pub cell_file: PathBuf,
    /// The tracker id and options of the session (a new cell starts from them).
    pub tracker: rpar_sdk::registry::SelectedProvider,
    /// The fiducial of the registration step.
    pub fiducial: CellFiducial,
    /// Pairs each step reads.
    pub frames: Vec<(SetupStepKind, usize)>,
    /// The step started here, as the tracker last reported it.
    pub progress: Option<SetupProgress>,
    /// The run whose result was taken into [`Self::pending`] (or reported failed).
    finished_run: Option<u64>,
    /// Finished steps' results not yet stored in the cell.
    pub pending: Vec<(SetupStepKind, SetupOutcome)>,
    /// The last registration a step measured (the base axes are drawn there).
    pub measured_registration: Option<Pose>,
    /// What the last action said.
    pub message: Option<Result<String, String>>,
}

impl CellSetup {
    /// The panel for `cell_file` (read for its fiducial when it exists) and
    /// the session's tracker selection.
    pub fn new(cell_file: PathBuf, tracker: rpar_sdk::registry::SelectedProvider) -> Self {
        let fiducial = Cell::load(&cell_file).ok().and_then(|c| c.fiducial).unwrap_or(CellFiducial { id: 20, side_mm: 150.0, xyz_mm: (300.0, 0.0, 0.0), rpy_deg: (0.0, 0.0, 0.0) });
        Self { cell_file, tracker, fiducial, frames: DEFAULT_FRAMES.to_vec(), progress: None, finished_run: None, pending: Vec::new(), measured_registration: None, message: None }
    }

    fn frames_for(&self, kind: SetupStepKind) -> usize {
        self.frames.iter().find(|(k, _)| *k == kind).map_or(30, |(_, n)| *n)
    }

    /// Starts step `kind` on `tracker`.
    pub fn start(&mut self, tracker: &mut dyn Tracker, kind: SetupStepKind) -> Result<(), String> {
        let frames = self.frames_for(kind);
        let step = match kind {
            SetupStepKind::CalibrateProbe => SetupStep::CalibrateProbe { frames },
            SetupStepKind::CalibrateTip => SetupStep::CalibrateTip { frames },
            SetupStepKind::Register => SetupStep::Register { fiducial: self.fiducial.clone(), frames },
        };
        let started = tracker.begin_setup(step).map_err(|e| e.to_string());
        self.message = Some(started.clone().map(|()| format!("{}: {}", kind.label(), kind.instruction())));
        self.progress = tracker.setup_progress();
        started
    }

    /// Cancels the running step.
    pub fn cancel(&mut self, tracker: &mut dyn Tracker) {
        tracker.cancel_setup();
        self.progress = None;
        self.message = Some(Ok("cancelled; the tracker keeps its calibration".into()));
    }

    /// Takes the tracker's progress (as the poller last read it): only that
    /// of the run started here; its result joins [`Self::pending`] once.
    pub fn refresh(&mut self, now: Option<SetupProgress>) {
        let Some(started) = self.progress.as_ref().map(|p| p.run) else { return };
        let Some(p) = now.filter(|p| p.run == started) else { return };
        if self.finished_run != Some(p.run) {
            match &p.outcome {
                Some(Ok(o)) => {
                    // A later result of a step replaces its earlier one; the newest
                    // cube model (markers or tip) includes what came before it.
                    let writes_cube = o.files.iter().any(|f| f.option == "cube");
                    self.pending.retain(|(k, old)| *k != p.step && !(writes_cube && old.files.iter().any(|f| f.option == "cube")));
                    if let Some(r) = &o.registration {
                        self.measured_registration = Some(r.clone());
                    }
                    self.pending.push((p.step, o.clone()));
                    self.finished_run = Some(p.run);
                    self.message = Some(Ok(format!("{}: done — save to store it in {}", p.step.label(), self.cell_file.display())));
                }
                Some(Err(e)) => {
                    self.finished_run = Some(p.run);
                    self.message = Some(Err(format!("{}: {e}", p.step.label())));
                }
                None => {}
            }
        }
        self.progress = Some(p);
    }

    /// Writes the pending results beside the cell file, points the cell's
    /// tracker options at them and saves the cell (created from the
    /// session's tracker when missing). Nothing pending is an error.
    pub fn save(&mut self) -> Result<String, String> {
        if self.pending.is_empty() {
            return Err("nothing to store: run a step first".into());
        }
        let mut cell = if self.cell_file.exists() {
            Cell::load(&self.cell_file).map_err(|e| e.to_string())?
        } else {
            let mut c = Cell::new(&self.tracker.id);
            c.tracker.config = self.tracker.config.clone();
            c.tracker.config.options.remove(rpar_sdk::cell::ASSETS_ROOT_OPTION);
            c
        };
        let dir = rpar_sdk::cell::folder_of(&self.cell_file).to_owned();
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut written = Vec::new();
        for (kind, outcome) in &self.pending {
            for f in &outcome.files {
                let path = dir.join(&f.file_name);
                std::fs::write(&path, &f.contents).map_err(|e| format!("{}: {e}", path.display()))?;
                cell.set_tracker_option(&f.option, &f.file_name);
                written.push(f.file_name.clone());
            }
            if *kind == SetupStepKind::Register {
                cell.fiducial = Some(self.fiducial.clone());
            }
        }
        cell.save(&self.cell_file).map_err(|e| e.to_string())?;
        self.pending.clear();
        let msg = format!("stored {} in {}", written.join(", "), self.cell_file.display());
        self.message = Some(Ok(msg.clone()));
        Ok(msg)
    }
}

/// The panel's resource (from the session's cell and tracker) and its systems.
pub struct CellSetupPlugin {
    /// The cell file of the session (`rpar edit --cell`, the task's), if any.
    pub cell_file: Option<PathBuf>,
}

/// Where a new cell is stored when the session has none.
fn default_cell_file() -> PathBuf {
    std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(".")).join("rpar-cell/cell.ron")
}

impl Plugin for CellSetupPlugin {
    fn build(&self, app: &mut App) {
        let cell_file = self.cell_file.clone().unwrap_or_else(default_cell_file);
        let tracker = app.world().get_resource::<crate::providers::SessionSelection>().and_then(|s| s.0.get(ProviderKind::Tracker).cloned()).unwrap_or_else(|| {
            let id = app.world().get_resource::<Providers>().and_then(|p| p.id(ProviderKind::Tracker)).map(|i| i.to_string()).unwrap_or_default();
            rpar_sdk::registry::SelectedProvider { id, config: Default::default() }
        });
        app.insert_resource(CellSetup::new(cell_file, tracker)).init_resource::<crate::dock::Dock>().add_systems(Update, refresh_setup);
    }
}

/// The progress comes with each poll (the background poller holds the
/// tracker's lock most of the time), not from locking the tracker here.
fn refresh_setup(feed: Res<crate::interaction::TrackerFeed>, mut setup: ResMut<CellSetup>) {
    if feed.is_changed() {
        setup.refresh(feed.setup.clone());
    }
}

/// The base axes (x red, y green, z blue, 150 mm) where the measured
/// registration puts the base: drawn in the base frame, so in the AR view
/// they land on the camera image where the new `T_C_B` places the robot base.
pub fn draw_measured_base(setup: Res<CellSetup>, mut gizmos: Gizmos) {
    if setup.measured_registration.is_none() {
        return;
    }
    for (axis, colour) in [(nalgebra::Vector3::x(), Color::srgb(1.0, 0.2, 0.2)), (nalgebra::Vector3::y(), Color::srgb(0.2, 1.0, 0.2)), (nalgebra::Vector3::z(), Color::srgb(0.3, 0.5, 1.0))] {
        gizmos.line(Vec3::ZERO, crate::frames::vector(&(axis * 0.15)), colour);
    }
}

/// The "Cell setup" window.
pub fn cell_setup_panel(mut contexts: EguiContexts,
    mut dock: ResMut<crate::dock::Dock>, providers: Res<Providers>, mut setup: ResMut<CellSetup>) -> Result {
    let ctx = contexts.ctx_mut()?;
    dock.section(ctx, "Cell setup", |ui| {
        ui.label(format!("cell file: {}{}", setup.cell_file.display(), if setup.cell_file.exists() { "" } else { " (created on save)" }));
        let Some(tracker) = providers.tracker.clone() else {
            ui.weak("no tracker active");
            return;
        };
        let steps = tracker.lock().map(|t| t.setup_steps()).unwrap_or_default();
        if steps.is_empty() {
            ui.weak("the active tracker has no setup steps");
            return;
        }
        ui.label("1. stereo calibration: rpar calibrate --left-dir L --right-dir R --out stereo.yaml --cell <this cell> (ChArUco board pairs)");
        let running = setup.progress.as_ref().is_some_and(|p| p.outcome.is_none());
        for (n, kind) in steps.iter().enumerate() {
            ui.separator();
            ui.strong(format!("{}. {}", n + 2, kind.label()));
            ui.weak(kind.instruction());
            if *kind == SetupStepKind::Register {
                egui::Grid::new("fiducial").show(ui, |ui| {
                    let f = &mut setup.fiducial;
                    ui.label("fiducial id");
                    ui.add(egui::DragValue::new(&mut f.id).range(0..=999));
                    ui.label("side (mm)");
                    ui.add(egui::DragValue::new(&mut f.side_mm).range(10.0..=1000.0));
                    ui.end_row();
                    ui.label("centre in B (mm)");
                    ui.add(egui::DragValue::new(&mut f.xyz_mm.0));
                    ui.add(egui::DragValue::new(&mut f.xyz_mm.1));
                    ui.add(egui::DragValue::new(&mut f.xyz_mm.2));
                    ui.end_row();
                    ui.label("roll, pitch, yaw (°)");
                    ui.add(egui::DragValue::new(&mut f.rpy_deg.0).range(-180.0..=180.0));
                    ui.add(egui::DragValue::new(&mut f.rpy_deg.1).range(-180.0..=180.0));
                    ui.add(egui::DragValue::new(&mut f.rpy_deg.2).range(-180.0..=180.0));
                    ui.end_row();
                });
            }
            ui.horizontal(|ui| {
                if ui.add_enabled(!running, egui::Button::new("Start")).clicked()
                    && let Ok(mut t) = tracker.lock()
                {
                    let _ = setup.start(&mut **t, *kind);
                }
                if let Some(p) = setup.progress.as_ref().filter(|p| p.step == *kind) {
                    ui.add(egui::ProgressBar::new(p.fraction() as f32).desired_width(160.0).text(format!("{} / {}", p.frames_read, p.frames_needed)));
                    if p.outcome.is_none() && ui.button("Cancel").clicked() && let Ok(mut t) = tracker.lock() {
                        setup.cancel(&mut **t);
                    }
                }
            });
            if let Some(p) = setup.progress.as_ref().filter(|p| p.step == *kind) {
                ui.label(&p.live);
                if let Some(Ok(o)) = &p.outcome {
                    ui.monospace(o.summary.trim_end());
                }
            }
        }
        ui.separator();
        let pending = setup.pending.len();
        if ui.add_enabled(pending > 0, egui::Button::new(format!("Save to the cell ({pending} result{})", if pending == 1 { "" } else { "s" }))).clicked() {
            let _ = setup.save();
        }
        match &setup.message {
            Some(Ok(m)) => {
                ui.colored_label(egui::Color32::LIGHT_GREEN, m);
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            None => {}
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::sync::Arc;

    use super::*;
    use rpar_sdk::Selection;

    fn assets() -> PathBuf {
        crate::assets::assets_root()
    }

    /// The demo cell (absolute paths) with a fiducial on a 30° wedge facing
    /// the camera, drawn by the synthetic cameras.
    fn wedge_cell(dir: &Path) -> PathBuf {
        let mut cell = Cell::load(&assets().join("cells/demo/cell.ron")).expect("demo cell");
        let tracking = std::path::absolute(assets().join("tracking")).expect("abs");
        cell.set_tracker_option("replay", &tracking.join("demo-probe-case1.json").display().to_string());
        cell.set_tracker_option("registration", &tracking.join("registration-demo.json").display().to_string());
        cell.set_tracker_option("synthetic_fiducial", "20,150,300,120,40,0,30,-8");
        cell.fiducial = None;
        let file = dir.join("cell.ron");
        cell.save(&file).expect("save");
        file
    }

    fn session(dir: &Path, cell_file: &Path) -> App {
        let registry = crate::builtins::builtin_registry(&assets());
        let tracker = Cell::load(cell_file).and_then(|c| c.tracker_for(cell_file, &registry)).expect("the cell's tracker");
        let selection = Selection::default().select(&tracker.id, tracker.config).expect("select");
        let task = assets().join("tasks/case1-pick-and-place.ron");
        let mut app = crate::headless::headless_app_with_selection(Arc::new(registry), selection, &task, &dir.join("autosave"));
        app.add_plugins(CellSetupPlugin { cell_file: Some(cell_file.to_owned()) });
        app
    }

    fn start(app: &mut App, kind: SetupStepKind) -> Result<(), String> {
        let tracker = app.world().resource::<Providers>().tracker.clone().expect("a tracker");
        let mut t = tracker.lock().expect("lock");
        app.world_mut().resource_mut::<CellSetup>().start(&mut **t, kind)
    }

    /// Issue 21: the setup panel's steps in a headless session with the
    /// cell's real tracker: registration with live feedback, the new
    /// registration used at once, stored in the cell; a step that cannot
    /// succeed on this motion says why; nothing to save is refused.
    #[test]
    fn the_setup_steps_register_the_base_and_store_it_in_the_cell() {
        let dir = std::env::temp_dir().join(format!("rpar-cell-setup-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let cell_file = wedge_cell(&dir);
        let mut app = session(&dir, &cell_file);
        assert!(app.world_mut().resource_mut::<CellSetup>().save().is_err_and(|e| e.contains("nothing to store")));
        {
            let mut setup = app.world_mut().resource_mut::<CellSetup>();
            setup.fiducial = CellFiducial { id: 20, side_mm: 150.0, xyz_mm: (300.0, 120.0, 40.0), rpy_deg: (0.0, 30.0, -8.0) };
            setup.frames = vec![(SetupStepKind::Register, 12), (SetupStepKind::CalibrateTip, 15)];
        }
        start(&mut app, SetupStepKind::Register).expect("start");
        let mut live = Vec::new();
        for _ in 0..20 {
            app.update();
            if let Some(p) = &app.world().resource::<CellSetup>().progress {
                live.push(p.live.clone());
            }
        }
        assert!(live.iter().any(|l| l.contains("base spread")), "live feedback: {live:?}");
        let setup = app.world().resource::<CellSetup>().clone();
        let measured = setup.measured_registration.clone().expect("a registration was measured");
        assert_eq!(setup.pending.len(), 1, "{:?}", setup.message);
        let demo = rpar_tracker_markercube::registration::Registration::load(&assets().join("tracking/registration-demo.json")).expect("demo");
        let dt = (measured.iso.translation.vector - demo.t_c_b.iso.translation.vector).norm();
        assert!(dt < 0.001, "registration {:.3} mm off", dt * 1e3);
        // The AR view's feed already has the new registration.
        assert_eq!(app.world().resource::<crate::interaction::TrackerFeed>().registration.as_ref().map(|r| r.iso), Some(measured.iso));
        // The tip step on a probe that is not pivoting: refused with a reason, nothing pending from it.
        start(&mut app, SetupStepKind::CalibrateTip).expect("start");
        for _ in 0..20 {
            app.update();
        }
        let setup = app.world().resource::<CellSetup>().clone();
        assert!(setup.message.as_ref().is_some_and(|m| m.as_ref().is_err_and(|e| e.contains("pivot calibration") && e.contains("tilt the probe"))), "{:?}", setup.message);
        assert_eq!(setup.pending.len(), 1, "a failed step adds nothing to store");
        assert!(setup.pending.iter().any(|(k, _)| *k == SetupStepKind::Register));
        // Save: registration.json beside the cell, the cell pointing at it, the fiducial stored.
        let msg = app.world_mut().resource_mut::<CellSetup>().save().expect("save");
        assert!(msg.contains("registration.json"), "{msg}");
        let cell = Cell::load(&cell_file).expect("cell");
        assert_eq!(cell.tracker.config.get("registration"), Some("registration.json"));
        assert_eq!(cell.fiducial.as_ref().map(|f| f.rpy_deg), Some((0.0, 30.0, -8.0)));
        // A new session on the saved cell starts with the measured registration.
        let registry = crate::builtins::builtin_registry(&assets());
        let sel = cell.tracker_for(&cell_file, &registry).expect("tracker");
        let t = registry.create::<rpar_sdk::registry::TrackerKind>(&sel.id, &sel.config).expect("tracker from the saved cell");
        let stored = t.registration().expect("registration");
        assert!((stored.iso.translation.vector - measured.iso.translation.vector).norm() < 1e-9);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
