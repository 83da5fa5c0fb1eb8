//! `rpar edit`: the interactive editor window.

use std::path::PathBuf;
use std::sync::Arc;

use bevy::diagnostic::FrameCount;
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy::window::WindowResolution;
use bevy_egui::EguiPlugin;
use rpar_sdk::{Registry, Selection};

use crate::ar_view::ArViewPlugin;
use crate::cues::CuesPlugin;
use crate::interaction::{InteractionPlugin, TrackerPolling};
use crate::overlay_view::OverlayViewPlugin;
use crate::panels::PanelsPlugin;
use crate::plan_view::PlanViewPlugin;
use crate::planning_panels::PlanningPanelsPlugin;
use crate::providers::ProvidersPlugin;
use crate::replan::ReplanPlugin;
use crate::robot_view::RobotViewPlugin;
use crate::session::SessionPlugin;
use crate::viewport::ViewportPlugin;

/// Options of the editor window.
#[derive(Clone, Debug, Default)]
pub struct EditOptions {
    /// Write a PNG of the window after `screenshot_frame` frames, then exit.
    pub screenshot: Option<PathBuf>,
    /// Frame at which the screenshot is taken.
    pub screenshot_frame: u32,
    /// Window size (physical pixels).
    pub size: (u32, u32),
    /// Task or session file to open.
    pub task: Option<PathBuf>,
    /// Autosave folder (default: [`rpar_pipeline::session::autosave_dir`]).
    pub autosave_dir: Option<PathBuf>,
    /// Hide every panel (a clean viewport, e.g. for AR screenshots).
    pub hide_panels: bool,
    /// Journal the session crash-safely and replay its journal on open
    /// (`rpar edit`; off for study trials).
    pub journal: bool,
    /// The cell file of the session (`--cell`, or the task's `cell`): the
    /// cell setup panel stores its results there.
    pub cell: Option<PathBuf>,
}

/// The camera egui draws with: the whole window, after the 3-D view, only UI.
fn spawn_ui_camera(mut commands: Commands, mut settings: ResMut<bevy_egui::EguiGlobalSettings>) {
    settings.auto_create_primary_context = false;
    // Keys typed into a panel's field (a file name, a gain) are the
    // field's, not the probe's or the mode's (W/S/A/D, Enter, Space).
    settings.enable_absorb_bevy_input_system = true;
    commands.spawn((
        bevy_egui::PrimaryEguiContext,
        Camera2d,
        bevy::camera::visibility::RenderLayers::none(),
        Camera {
            order: 1,
            output_mode: bevy::camera::CameraOutputMode::Write {
                blend_state: Some(bevy::render::render_resource::BlendState::ALPHA_BLENDING),
                clear_color: ClearColorConfig::None,
            },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
    ));
}

/// Runs the editor until the window closes. Returns the app's exit status.
pub fn run(registry: Arc<Registry>, selection: Selection, options: EditOptions) -> AppExit {
    build_app(registry, selection, options).run()
}

/// The editor app, ready to run (a caller may add to it first, e.g. a
/// study session).
pub fn build_app(registry: Arc<Registry>, selection: Selection, options: EditOptions) -> App {
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: format!("rpar {}", env!("CARGO_PKG_VERSION")),
            resolution: WindowResolution::new(options.size.0, options.size.1),
            ..default()
        }),
        ..default()
    }))
    .insert_resource(ClearColor(Color::srgb(0.11, 0.12, 0.14)))
    // A camera tracker takes tens of ms per stereo pair: never on the frame.
    .insert_resource(TrackerPolling::Background { hz: 30 })
    .add_plugins(EguiPlugin::default())
    // egui draws on a camera of its own over the whole window, so the 3-D
    // view's viewport can be the part the bars leave (see `status_bar`).
    .add_systems(Startup, spawn_ui_camera)
    .add_plugins(ProvidersPlugin {
        registry: registry.clone(),
        selection,
    })
    .add_plugins(SessionPlugin {
        registry,
        task: options.task.clone(),
        autosave_dir: options.autosave_dir.clone().unwrap_or_else(rpar_pipeline::session::autosave_dir),
        journal: options.journal,
        blank: true,
    })
    .add_plugins((ViewportPlugin, ArViewPlugin, RobotViewPlugin, OverlayViewPlugin, InteractionPlugin, ReplanPlugin, PlanViewPlugin, CuesPlugin));
    if options.hide_panels {
        // egui still runs its pass (its textures must be consumed), empty.
        app.add_systems(bevy_egui::EguiPrimaryContextPass, empty_egui_pass);
    } else {
        app.add_plugins((PanelsPlugin, PlanningPanelsPlugin, crate::cell_setup::CellSetupPlugin { cell_file: options.cell.clone() }))
            .add_plugins(crate::status_bar::StatusBarPlugin)
            .insert_resource(crate::dock::layout_file().map(crate::dock::Dock::persisted).unwrap_or_default())
            .add_systems(bevy_egui::EguiPrimaryContextPass, crate::cell_setup::cell_setup_panel.run_if(crate::panels::panel_shown(rpar_study::Panel::CellSetup)).in_set(crate::panels::PanelsSet))
            .add_systems(Update, crate::cell_setup::draw_measured_base);
    }
    app.add_systems(Update, screenshot_key);
    if let Some(path) = options.screenshot {
        app.insert_resource(ScreenshotRequest {
            path,
            frame: options.screenshot_frame,
            taken: false,
        })
        .add_systems(Last, take_screenshot);
    }
    app
}

/// F12 writes the window to `rpar-screenshot-N.png` (the first free N) in
/// `$RPAR_SCREENSHOT_DIR`, else the working folder.
fn screenshot_key(mut commands: Commands, keys: Res<ButtonInput<KeyCode>>, es: Option<ResMut<crate::session::EditorSession>>) {
    if !keys.just_pressed(KeyCode::F12) {
        return;
    }
    let dir = std::env::var_os("RPAR_SCREENSHOT_DIR").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
    let Some(path) = (1..10_000).map(|n| dir.join(format!("rpar-screenshot-{n}.png"))).find(|p| !p.exists()) else {
        return;
    };
    info!("writing screenshot to {}", path.display());
    if let Some(mut es) = es {
        es.status = Some(format!("screenshot: {}", path.display()));
    }
    commands.spawn(Screenshot::primary_window()).observe(save_to_disk(path));
}

fn empty_egui_pass(mut contexts: bevy_egui::EguiContexts) -> Result {
    let ctx = contexts.ctx_mut()?;
    bevy_egui::egui::Area::new(bevy_egui::egui::Id::new("rpar-empty")).show(ctx, |_| {});
    Ok(())
}

#[derive(Resource)]
struct ScreenshotRequest {
    path: PathBuf,
    frame: u32,
    taken: bool,
}

/// Frames to wait for the asynchronous read-back before giving up.
const SCREENSHOT_TIMEOUT_FRAMES: u32 = 600;

/// What decides whether the first camera image is still to come.
type CameraState<'w> = (
    Res<'w, crate::providers::Providers>,
    Res<'w, crate::interaction::ProbeState>,
    Res<'w, crate::interaction::TrackerFeed>,
    Res<'w, crate::viewport::ViewMode>,
);

fn take_screenshot(
    mut commands: Commands,
    frames: Res<FrameCount>,
    mut request: ResMut<ScreenshotRequest>,
    mut exit: MessageWriter<AppExit>,
    camera: Option<CameraState>,
) {
    // A camera tracker's first image may take a few frames: wait for it
    // (bounded by the timeout below) so the picture shows the AR view.
    let camera_pending = camera.is_some_and(|(providers, probe, feed, mode)| {
        let not_polled_yet = providers.tracker.is_some() && probe.status.is_none();
        let ar_coming = feed.view.is_some() && feed.registration.is_some() && *mode != crate::viewport::ViewMode::Ar;
        not_polled_yet || ar_coming
    });
    if !request.taken && frames.0 >= request.frame && !camera_pending {
        request.taken = true;
        info!("writing screenshot to {}", request.path.display());
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(request.path.clone()))
            .observe(|_: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                exit.write(AppExit::Success);
            });
    }
    if frames.0 >= request.frame + SCREENSHOT_TIMEOUT_FRAMES {
        error!("screenshot was not captured within {SCREENSHOT_TIMEOUT_FRAMES} frames");
        exit.write(AppExit::error());
    }
}
