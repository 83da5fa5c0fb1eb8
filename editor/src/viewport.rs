//! The 3-D viewport: orbit camera, light, ground grid and base axes.

use std::f32::consts::FRAC_PI_2;

use bevy::color::palettes::css;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;

use crate::frames;

/// Camera, light, grid, axes.
pub struct ViewportPlugin;

impl Plugin for ViewportPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<OrbitCamera>()
            .init_resource::<ViewMode>()
            .add_systems(Startup, spawn_scene)
            .add_systems(
                Update,
                (
                    orbit_camera
                        .run_if(not(bevy_egui::input::egui_wants_any_pointer_input))
                        .run_if(resource_equals(ViewMode::Orbit))
                        .run_if(not(shift_held)),
                    draw_grid_and_axes,
                ),
            );
    }
}

/// How the viewport camera is placed: the orbit camera, or at the tracker
/// camera's registration with its intrinsics over its image (AR, see
/// [`crate::ar_view`]).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewMode {
    /// Mouse-driven orbit camera.
    #[default]
    Orbit,
    /// The tracker's camera.
    Ar,
}

/// Orbit-camera state: a focus point, yaw, pitch and distance.
#[derive(Resource, Debug, Clone, Copy)]
pub struct OrbitCamera {
    /// Point looked at (world coordinates).
    pub focus: Vec3,
    /// Rotation about the world's up axis (rad).
    pub yaw: f32,
    /// Elevation (rad), kept inside ±89°.
    pub pitch: f32,
    /// Distance from the focus (m).
    pub distance: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            focus: Vec3::new(0.0, 0.35, 0.0),
            yaw: 0.7,
            pitch: 0.45,
            distance: 2.2,
        }
    }
}

impl OrbitCamera {
    /// The camera transform for this state.
    pub fn transform(&self) -> Transform {
        let rotation = Quat::from_euler(EulerRot::YXZ, self.yaw, -self.pitch, 0.0);
        let eye = self.focus + rotation * Vec3::new(0.0, 0.0, self.distance);
        Transform::from_translation(eye).looking_at(self.focus, Vec3::Y)
    }
}

/// Marks the editor's 3-D camera.
#[derive(Component)]
pub struct ViewportCamera;

fn spawn_scene(mut commands: Commands, orbit: Res<OrbitCamera>) {
    commands.spawn((Camera3d::default(), orbit.transform(), ViewportCamera));
    commands.spawn((
        DirectionalLight {
            illuminance: 8_000.0,
            shadow_maps_enabled: false,
            ..default()
        },
        Transform::from_xyz(2.0, 4.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

fn orbit_camera(
    mut orbit: ResMut<OrbitCamera>,
    mut camera: Query<&mut Transform, With<ViewportCamera>>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
) {
    let delta = motion.delta;
    if buttons.pressed(MouseButton::Left) {
        orbit.yaw -= delta.x * 0.005;
        orbit.pitch = (orbit.pitch + delta.y * 0.005).clamp(-FRAC_PI_2 + 0.02, FRAC_PI_2 - 0.02);
    }
    if buttons.pressed(MouseButton::Right) || buttons.pressed(MouseButton::Middle) {
        let t = orbit.transform();
        let pan = (-t.right() * delta.x + t.up() * delta.y) * orbit.distance * 0.0015;
        orbit.focus += pan;
    }
    if scroll.delta.y != 0.0 {
        orbit.distance = (orbit.distance * (1.0 - 0.1 * scroll.delta.y.clamp(-5.0, 5.0))).clamp(0.1, 50.0);
    }
    for mut t in &mut camera {
        *t = orbit.transform();
    }
}

/// Shift + mouse drives the virtual probe, not the camera.
fn shift_held(keys: Option<Res<ButtonInput<KeyCode>>>) -> bool {
    keys.is_some_and(|k| k.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]))
}

fn draw_grid_and_axes(mut gizmos: Gizmos) {
    // 2 m × 2 m floor (the table plane z = 0 of B), 10 cm cells.
    gizmos.grid(
        Quat::from_rotation_x(FRAC_PI_2),
        UVec2::splat(20),
        Vec2::splat(0.1),
        LinearRgba::gray(0.45),
    );
    let o = Vec3::ZERO;
    gizmos.arrow(o, frames::vector(&nalgebra::Vector3::x()) * 0.25, css::RED);
    gizmos.arrow(o, frames::vector(&nalgebra::Vector3::y()) * 0.25, css::LIME);
    gizmos.arrow(o, frames::vector(&nalgebra::Vector3::z()) * 0.25, css::BLUE);
}
