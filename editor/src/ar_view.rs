//! The AR viewport (thesis §3.3.4): with a camera tracker that is
//! registered to the robot, the left camera image is the background and the
//! 3-D camera sits at `T_C_B` with the camera's pinhole intrinsics, so the
//! virtual robot overlays the real one. `V` toggles AR and the orbit view.

use std::f32::consts::PI;

use bevy::asset::RenderAssetUsages;
use bevy::camera::{CameraProjection, SubCameraView, Viewport};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::math::Vec3A;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use bevy::window::PrimaryWindow;
use nalgebra::Isometry3;
use rpar_sdk::PinholeIntrinsics;

use crate::frames;
use crate::interaction::TrackerFeed;
use crate::viewport::{OrbitCamera, ViewMode, ViewportCamera};

/// Distance of the background image plane from the camera (m).
const BACKGROUND_DEPTH: f32 = 30.0;
/// Near plane of the pinhole projection (m).
const NEAR: f32 = 0.02;

/// AR background and camera.
pub struct ArViewPlugin;

impl Plugin for ArViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<ArCamera>().init_gizmo_group::<ArMarkerGizmos>().add_systems(Startup, configure_marker_gizmos).add_systems(
            Update,
            (poll_camera_view, toggle_view, apply_view).chain(),
        );
        if app.is_plugin_added::<bevy::gizmos::GizmoPlugin>() {
            app.add_systems(Update, draw_base_marker);
        }
    }
}

/// What the tracker's camera gives the AR view.
#[derive(Resource, Debug, Clone, Default)]
pub struct ArCamera {
    /// Pinhole intrinsics of the background image.
    pub intrinsics: Option<PinholeIntrinsics>,
    /// Image size (px).
    pub size: (u32, u32),
    /// The registration `T_C_B`.
    pub t_c_b: Option<Isometry3<f64>>,
    /// Sequence number of the image shown.
    pub sequence: Option<u64>,
    image: Option<Handle<Image>>,
    background: Option<Entity>,
}

impl ArCamera {
    /// Whether AR can be shown (an image, intrinsics and a registration).
    pub fn available(&self) -> bool {
        self.intrinsics.is_some() && self.t_c_b.is_some() && self.sequence.is_some()
    }
}

/// Gizmos drawn over everything: the base marker of the AR view.
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct ArMarkerGizmos;

/// Colour of the marker drawn at the robot base origin in AR (unique in the scene).
pub const BASE_MARKER_COLOUR: Srgba = Srgba::rgb(1.0, 0.0, 0.5);

/// A pinhole camera as a Bevy projection (reverse-Z, infinite far plane,
/// as Bevy's own perspective): pixel (u, v) of OpenCV (origin at the centre
/// of the top-left pixel) maps to the same place of an image-sized viewport.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeProjection {
    /// The intrinsics.
    pub k: PinholeIntrinsics,
    /// Image width and height (px).
    pub size: Vec2,
    /// Near plane (m).
    pub near: f32,
}

impl PinholeProjection {
    fn edges(&self) -> (f32, f32, f32, f32) {
        // Image edges in normalised view coordinates (x right, y up).
        let (fx, fy, cx, cy) = (self.k.fx as f32, self.k.fy as f32, self.k.cx as f32 + 0.5, self.k.cy as f32 + 0.5);
        (-cx / fx, (self.size.x - cx) / fx, (cy - self.size.y) / fy, cy / fy)
    }
}

impl CameraProjection for PinholeProjection {
    fn get_clip_from_view(&self) -> Mat4 {
        let (w, h) = (self.size.x, self.size.y);
        let (fx, fy) = (self.k.fx as f32, self.k.fy as f32);
        let a = 1.0 - 2.0 * (self.k.cx as f32 + 0.5) / w;
        let b = -(1.0 - 2.0 * (self.k.cy as f32 + 0.5) / h);
        Mat4::from_cols(
            Vec4::new(2.0 * fx / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 2.0 * fy / h, 0.0, 0.0),
            Vec4::new(a, b, 0.0, -1.0),
            Vec4::new(0.0, 0.0, self.near, 0.0),
        )
    }

    fn get_clip_from_view_for_sub(&self, _sub_view: &SubCameraView) -> Mat4 {
        self.get_clip_from_view()
    }

    fn update(&mut self, _width: f32, _height: f32) {
        // The viewport keeps the image's aspect ratio (see `apply_view`).
    }

    fn far(&self) -> f32 {
        f32::INFINITY
    }

    fn get_frustum_corners(&self, z_near: f32, z_far: f32) -> [Vec3A; 8] {
        let (l, r, b, t) = self.edges();
        let (n, f) = (z_near.abs(), z_far.abs());
        [
            Vec3A::new(r * n, b * n, z_near),
            Vec3A::new(r * n, t * n, z_near),
            Vec3A::new(l * n, t * n, z_near),
            Vec3A::new(l * n, b * n, z_near),
            Vec3A::new(r * f, b * f, z_far),
            Vec3A::new(r * f, t * f, z_far),
            Vec3A::new(l * f, t * f, z_far),
            Vec3A::new(l * f, b * f, z_far),
        ]
    }
}

/// The world transform of the camera at `T_C_B`: C is x right, y down,
/// z forward; a Bevy camera looks along −z with y up (a half turn about x).
pub fn camera_transform(t_c_b: &Isometry3<f64>) -> Transform {
    frames::transform(&t_c_b.inverse()) * Transform::from_rotation(Quat::from_rotation_x(PI))
}

/// The largest viewport of the image's aspect ratio centred in the window.
pub fn letterbox(window: UVec2, image: (u32, u32)) -> (UVec2, UVec2) {
    let (w, h) = (image.0.max(1) as f32, image.1.max(1) as f32);
    let scale = (window.x as f32 / w).min(window.y as f32 / h);
    let size = UVec2::new(((w * scale).round() as u32).clamp(1, window.x.max(1)), ((h * scale).round() as u32).clamp(1, window.y.max(1)));
    ((window - size) / 2, size)
}

fn configure_marker_gizmos(mut store: ResMut<GizmoConfigStore>) {
    let (config, _) = store.config_mut::<ArMarkerGizmos>();
    config.depth_bias = -1.0;
    config.line.width = 3.0;
}

fn poll_camera_view(
    mut commands: Commands,
    feed: Res<TrackerFeed>,
    mut ar: ResMut<ArCamera>,
    mut images: ResMut<Assets<Image>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    camera: Query<Entity, With<ViewportCamera>>,
) {
    ar.t_c_b = feed.registration.as_ref().filter(|p| p.parent == rpar_sdk::Frame::Camera).map(|p| p.iso);
    let view = feed.view.clone();
    let Some(view) = view else {
        return;
    };
    if ar.sequence == Some(view.sequence) {
        return;
    }
    let pixels = (view.width as usize) * (view.height as usize);
    if view.grey.len() != pixels || pixels == 0 {
        warn_once!("camera image of {} bytes for {}×{} px ignored", view.grey.len(), view.width, view.height);
        return;
    }
    let rgba: Vec<u8> = view.grey.iter().flat_map(|&g| [g, g, g, 255]).collect();
    let size_changed = ar.size != (view.width, view.height) || ar.intrinsics != Some(view.intrinsics);
    ar.sequence = Some(view.sequence);
    ar.size = (view.width, view.height);
    ar.intrinsics = Some(view.intrinsics);
    // Same size: the new pixels go into the existing texture.
    let mut pixels = Some(rgba);
    if !size_changed
        && let Some(h) = &ar.image
        && let Some(mut image) = images.get_mut(h)
    {
        image.data = pixels.take();
    }
    if let Some(rgba) = pixels {
        let extent = Extent3d { width: view.width, height: view.height, depth_or_array_layers: 1 };
        let image = Image::new(extent, TextureDimension::D2, rgba, TextureFormat::Rgba8UnormSrgb, RenderAssetUsages::default());
        ar.image = Some(images.add(image));
    }
    if !size_changed {
        return;
    }
    // The background: a quad at depth D covering exactly the image.
    let Ok(cam) = camera.single() else {
        return;
    };
    if let Some(old) = ar.background.take() {
        commands.entity(old).despawn();
    }
    let proj = PinholeProjection { k: view.intrinsics, size: Vec2::new(view.width as f32, view.height as f32), near: NEAR };
    let (l, r, b, t) = proj.edges();
    let d = BACKGROUND_DEPTH;
    let quad = Rectangle::new((r - l) * d, (t - b) * d);
    let centre = Vec3::new(0.5 * (l + r) * d, 0.5 * (b + t) * d, -d);
    let material = materials.add(StandardMaterial { base_color_texture: ar.image.clone(), unlit: true, ..default() });
    let bg = commands.spawn((Mesh3d(meshes.add(quad)), MeshMaterial3d(material), Transform::from_translation(centre), Visibility::Hidden, ArBackground)).id();
    commands.entity(cam).add_child(bg);
    ar.background = Some(bg);
}

/// Marks the background quad.
#[derive(Component)]
pub struct ArBackground;

fn toggle_view(keys: Option<Res<ButtonInput<KeyCode>>>, ar: Res<ArCamera>, mut mode: ResMut<ViewMode>, mut decided: Local<bool>) {
    // Start in AR as soon as it is available.
    if !*decided && ar.available() {
        *decided = true;
        *mode = ViewMode::Ar;
    }
    if keys.is_some_and(|k| k.just_pressed(KeyCode::KeyV)) {
        *mode = match *mode {
            ViewMode::Orbit if ar.available() => ViewMode::Ar,
            _ => ViewMode::Orbit,
        };
    }
    if *mode == ViewMode::Ar && !ar.available() {
        *mode = ViewMode::Orbit;
    }
}

#[allow(clippy::type_complexity)]
fn apply_view(
    mode: Res<ViewMode>,
    ar: Res<ArCamera>,
    orbit: Res<OrbitCamera>,
    window: Query<&Window, With<PrimaryWindow>>,
    mut camera: Query<(&mut Camera, &mut Projection, &mut Transform, &mut Tonemapping), With<ViewportCamera>>,
    mut background: Query<&mut Visibility, With<ArBackground>>,
    free: Option<Res<crate::status_bar::FreeArea>>,
) {
    let Ok((mut cam, mut projection, mut transform, mut tonemapping)) = camera.single_mut() else {
        return;
    };
    // The part of the window the egui bars leave (the whole window without them).
    let free = free.and_then(|f| f.0);
    let ar_on = *mode == ViewMode::Ar;
    for mut v in &mut background {
        let want = if ar_on { Visibility::Inherited } else { Visibility::Hidden };
        if *v != want {
            *v = want;
        }
    }
    match (ar_on, ar.intrinsics, ar.t_c_b) {
        (true, Some(k), Some(t_c_b)) => {
            let proj = PinholeProjection { k, size: Vec2::new(ar.size.0 as f32, ar.size.1 as f32), near: NEAR };
            let is_same = matches!(&*projection, Projection::Custom(c) if c.get::<PinholeProjection>() == Some(&proj));
            if !is_same {
                *projection = Projection::custom(proj);
                // The background pixels are shown as they are.
                *tonemapping = Tonemapping::None;
            }
            let t = camera_transform(&t_c_b);
            if *transform != t {
                *transform = t;
            }
            if let Ok(w) = window.single() {
                let (origin, avail) = free.unwrap_or((UVec2::ZERO, w.physical_size()));
                let (pos, size) = letterbox(avail, ar.size);
                set_viewport(&mut cam, Some((origin + pos, size)));
            }
        }
        _ => {
            if matches!(&*projection, Projection::Custom(_)) {
                *projection = Projection::Perspective(PerspectiveProjection::default());
                *tonemapping = Tonemapping::default();
                *transform = orbit.transform();
            }
            set_viewport(&mut cam, free);
        }
    }
}

/// Sets the camera's viewport to `rect` (position, size in physical pixels;
/// `None`: the whole target), touching the camera only when it changes.
fn set_viewport(cam: &mut Camera, rect: Option<(UVec2, UVec2)>) {
    let now = cam.viewport.as_ref().map(|v| (v.physical_position, v.physical_size));
    if now != rect {
        cam.viewport = rect.map(|(pos, size)| Viewport { physical_position: pos, physical_size: size, ..default() });
    }
}

fn draw_base_marker(mode: Res<ViewMode>, mut gizmos: Gizmos<ArMarkerGizmos>) {
    if *mode != ViewMode::Ar {
        return;
    }
    // A cross of ±15 mm along x and y of B at the base origin.
    let (x, y) = (frames::vector(&nalgebra::Vector3::x()) * 0.015, frames::vector(&nalgebra::Vector3::y()) * 0.015);
    gizmos.line(-x, x, BASE_MARKER_COLOUR);
    gizmos.line(-y, y, BASE_MARKER_COLOUR);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> PinholeIntrinsics {
        PinholeIntrinsics { fx: 800.0, fy: 790.0, cx: 530.0, cy: 370.0 }
    }

    /// The projection matrix maps a point of C to its OpenCV pixel.
    #[test]
    fn pinhole_projection_reproduces_opencv_pixels() {
        let proj = PinholeProjection { k: k(), size: Vec2::new(1024.0, 768.0), near: NEAR };
        let m = proj.get_clip_from_view();
        for p_c in [nalgebra::Point3::new(0.1, -0.05, 1.2), nalgebra::Point3::new(-0.3, 0.2, 2.0), nalgebra::Point3::new(0.0, 0.0, 0.5)] {
            let (u, v) = k().project(&p_c).unwrap();
            // Bevy view space: x right, y up, z backwards.
            let view = Vec4::new(p_c.x as f32, -p_c.y as f32, -p_c.z as f32, 1.0);
            let clip = m * view;
            let ndc = clip.truncate() / clip.w;
            let (px, py) = ((ndc.x + 1.0) * 0.5 * 1024.0 - 0.5, (1.0 - ndc.y) * 0.5 * 768.0 - 0.5);
            assert!((px - u as f32).abs() < 1e-3 && (py - v as f32).abs() < 1e-3, "({px}, {py}) vs ({u}, {v})");
            assert!(ndc.z > 0.0 && ndc.z <= 1.0, "reverse-Z depth in (0, 1]: {}", ndc.z);
        }
    }

    /// A point of B seen through the camera transform lands where K·T_C_B puts it.
    #[test]
    fn camera_transform_agrees_with_the_registration() {
        let t_c_b = Isometry3::new(nalgebra::Vector3::new(0.05, 0.3, 1.2), nalgebra::Vector3::new(-2.0, 0.2, 0.1));
        let cam = camera_transform(&t_c_b);
        let proj = PinholeProjection { k: k(), size: Vec2::new(1024.0, 768.0), near: NEAR };
        let p_b = nalgebra::Point3::new(0.2, -0.1, 0.3);
        let (u, v) = k().project(&(t_c_b * p_b)).unwrap();
        let world = frames::point(&p_b);
        let view = cam.to_matrix().inverse() * world.extend(1.0);
        let clip = proj.get_clip_from_view() * view;
        let ndc = clip.truncate() / clip.w;
        let (px, py) = ((ndc.x + 1.0) * 512.0 - 0.5, (1.0 - ndc.y) * 384.0 - 0.5);
        assert!((px - u as f32).abs() < 1e-2 && (py - v as f32).abs() < 1e-2, "({px}, {py}) vs ({u}, {v})");
    }

    #[test]
    fn letterbox_keeps_the_aspect_ratio() {
        assert_eq!(letterbox(UVec2::new(1024, 768), (1024, 768)), (UVec2::ZERO, UVec2::new(1024, 768)));
        assert_eq!(letterbox(UVec2::new(1280, 768), (1024, 768)), (UVec2::new(128, 0), UVec2::new(1024, 768)));
        let (pos, size) = letterbox(UVec2::new(1280, 800), (1024, 768));
        assert_eq!(size, UVec2::new(1067, 800));
        assert_eq!(pos, UVec2::new(106, 0));
    }
}
