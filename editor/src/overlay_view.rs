//! Renders any mode's [`Overlay`] — the mode never draws (DESIGN §3).
//!
//! Spheres and meshes become entities, rebuilt per item only when the item
//! changes; a large sphere set (the CFV, up to 10⁵ spheres) becomes one mesh,
//! the surface of the spheres' union ([`crate::cfv_surface`]), small ones one
//! entity per sphere sharing a mesh and a material, points one small sphere
//! entity each; polylines are drawn with gizmos every frame.

use std::collections::HashMap;

use bevy::asset::RenderAssetUsages;
use bevy::mesh::PrimitiveTopology;
use bevy::prelude::*;
use rpar_sdk::{Overlay, OverlayItem, Rgba, Shape};

use crate::cfv_surface::{SURFACE_MIN_SPHERES, union_surface};
use crate::frames;

/// Renders the [`ActiveOverlay`].
pub struct OverlayViewPlugin;

impl Plugin for OverlayViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<ActiveOverlay>()
            .init_resource::<SpawnedItems>()
            .add_systems(Update, sync_overlay_entities);
        if app.is_plugin_added::<bevy::gizmos::GizmoPlugin>() {
            app.add_systems(Update, draw_overlay_lines);
        }
    }
}

/// The overlay to show. Whoever changes it (the active mode's system)
/// replaces `overlay`; change detection triggers the rebuild.
#[derive(Resource, Default, Debug, Clone)]
pub struct ActiveOverlay {
    /// The items.
    pub overlay: Overlay,
}

/// Marks an entity drawn for overlay item `id`.
#[derive(Component, Debug, Clone, PartialEq, Eq)]
pub struct OverlayEntity {
    /// The item's id.
    pub id: String,
}

/// What was spawned for each item, so unchanged items are left alone.
#[derive(Resource, Default)]
struct SpawnedItems {
    items: HashMap<String, (OverlayItem, Vec<Entity>)>,
}

fn color(c: Rgba, highlight: bool) -> Color {
    let [r, g, b, a] = c.0;
    if highlight {
        // Highlighted items are drawn opaque and lighter.
        Color::linear_rgba(r * 0.5 + 0.5, g * 0.5 + 0.5, b * 0.5 + 0.5, 1.0)
    } else {
        Color::linear_rgba(r, g, b, a)
    }
}

fn material_for(item: &OverlayItem) -> StandardMaterial {
    let base_color = color(item.style.color, item.highlight);
    StandardMaterial {
        base_color,
        alpha_mode: if base_color.alpha() < 1.0 {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        },
        perceptual_roughness: 0.8,
        ..default()
    }
}

fn sync_overlay_entities(
    mut commands: Commands,
    overlay: Res<ActiveOverlay>,
    mut spawned: ResMut<SpawnedItems>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    if !overlay.is_changed() {
        return;
    }
    let wanted: HashMap<&str, &OverlayItem> =
        overlay.overlay.items.iter().map(|i| (i.id.as_str(), i)).collect();
    // Drop items that are gone or changed.
    spawned.items.retain(|id, (old, entities)| {
        let keep = wanted.get(id.as_str()).is_some_and(|new| *new == old);
        if !keep {
            for e in entities.drain(..) {
                commands.entity(e).despawn();
            }
        }
        keep
    });
    for item in &overlay.overlay.items {
        if spawned.items.contains_key(&item.id) {
            continue;
        }
        let entities = match &item.shape {
            Shape::Spheres { centres, radius } if centres.len() > SURFACE_MIN_SPHERES => match sphere_union_mesh(centres, *radius) {
                Some(mesh) => vec![
                    commands
                        .spawn((
                            Mesh3d(meshes.add(mesh)),
                            MeshMaterial3d(materials.add(StandardMaterial { double_sided: true, cull_mode: None, ..material_for(item) })),
                            Transform::default(),
                            OverlayEntity { id: item.id.clone() },
                        ))
                        .id(),
                ],
                None => {
                    warn!("overlay item {}: invalid spheres, not drawn", item.id);
                    Vec::new()
                }
            },
            Shape::Spheres { centres, radius } if radius.is_finite() && *radius > 0.0 => {
                let mesh = meshes.add(Sphere::new(*radius as f32).mesh().ico(1).unwrap_or_else(|_| Sphere::new(*radius as f32).into()));
                let material = materials.add(material_for(item));
                centres
                    .iter()
                    .filter(|c| c.iter().all(|v| v.is_finite()))
                    .map(|c| {
                        commands
                            .spawn((
                                Mesh3d(mesh.clone()),
                                MeshMaterial3d(material.clone()),
                                Transform::from_translation(frames::point(c)),
                                OverlayEntity { id: item.id.clone() },
                            ))
                            .id()
                    })
                    .collect()
            }
            Shape::Mesh { vertices, triangles } => match overlay_mesh(vertices, triangles) {
                Some(mesh) => vec![
                    commands
                        .spawn((
                            Mesh3d(meshes.add(mesh)),
                            MeshMaterial3d(materials.add(StandardMaterial {
                                double_sided: true,
                                cull_mode: None,
                                ..material_for(item)
                            })),
                            Transform::default(),
                            OverlayEntity { id: item.id.clone() },
                        ))
                        .id(),
                ],
                None => {
                    warn!("overlay item {}: invalid mesh, not drawn", item.id);
                    Vec::new()
                }
            },
            // Points (control points, start and goal, the selection) are
            // entities too: small opaque spheres sharing one mesh.
            Shape::Points(points) => {
                let r = if item.highlight { 0.012 } else { 0.008 };
                let mesh = meshes.add(Sphere::new(r).mesh().ico(2).unwrap_or_else(|_| Sphere::new(r).into()));
                let mut m = material_for(item);
                m.base_color = m.base_color.with_alpha(1.0);
                m.alpha_mode = AlphaMode::Opaque;
                let material = materials.add(m);
                points
                    .iter()
                    .filter(|c| c.iter().all(|v| v.is_finite()))
                    .map(|c| {
                        commands
                            .spawn((Mesh3d(mesh.clone()), MeshMaterial3d(material.clone()), Transform::from_translation(frames::point(c)), OverlayEntity { id: item.id.clone() }))
                            .id()
                    })
                    .collect()
            }
            // Drawn by gizmos; nothing to spawn.
            _ => Vec::new(),
        };
        spawned.items.insert(item.id.clone(), (item.clone(), entities));
    }
}

/// The surface of the union of the spheres (see [`crate::cfv_surface`]) as
/// a smooth-shaded mesh in world coordinates.
fn sphere_union_mesh(centres: &[nalgebra::Point3<f64>], radius: f64) -> Option<Mesh> {
    let surface = union_surface(centres, radius, radius / 2.5)?;
    if surface.triangles.is_empty() {
        return None;
    }
    let positions: Vec<[f32; 3]> = surface.positions.iter().map(|p| frames::point(p).to_array()).collect();
    let normals: Vec<[f32; 3]> = surface.normals.iter().map(|n| frames::vector(n).to_array()).collect();
    let indices: Vec<u32> = surface.triangles.iter().flatten().copied().collect();
    Some(
        Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
            .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
            .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
            .with_inserted_indices(bevy::mesh::Indices::U32(indices)),
    )
}

/// A double-sided flat mesh in world coordinates; `None` for bad indices or no triangles.
fn overlay_mesh(vertices: &[nalgebra::Point3<f64>], triangles: &[[u32; 3]]) -> Option<Mesh> {
    let mut positions = Vec::with_capacity(triangles.len() * 3);
    let mut normals = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices.get(i as usize).map(frames::point));
        let (a, b, c) = (a?, b?, c?);
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return None;
        }
        let n = (b - a).cross(c - a).normalize_or_zero();
        positions.extend([a, b, c]);
        normals.extend([n, n, n]);
    }
    (!positions.is_empty()).then(|| {
        Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
            .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
            .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
    })
}

fn draw_overlay_lines(mut gizmos: Gizmos, overlay: Res<ActiveOverlay>) {
    for item in &overlay.overlay.items {
        let c = color(item.style.color, item.highlight);
        match &item.shape {
            Shape::Polyline(points) => {
                gizmos.linestrip(points.iter().map(frames::point), c);
            }
            // Highlighted points get a ring on top of their sphere entity.
            Shape::Points(points) if item.highlight => {
                for p in points {
                    gizmos.sphere(Isometry3d::from_translation(frames::point(p)), 0.016, c);
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use rpar_sdk::Style;

    fn spheres(id: &str, n: usize, radius: f64) -> OverlayItem {
        OverlayItem {
            id: id.into(),
            shape: Shape::Spheres {
                centres: (0..n).map(|i| Point3::new(i as f64 * 0.01, 0.0, 0.2)).collect(),
                radius,
            },
            style: Style {
                color: Rgba::VOLUME,
                width: 1.0,
            },
            highlight: false,
            tooltip: None,
        }
    }

    fn app() -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .init_resource::<Assets<Mesh>>()
            .init_resource::<Assets<StandardMaterial>>()
            .add_plugins(OverlayViewPlugin);
        app
    }

    fn count(app: &mut App, id: &str) -> usize {
        let world = app.world_mut();
        let mut q = world.query::<&OverlayEntity>();
        q.iter(world).filter(|e| e.id == id).count()
    }

    #[test]
    fn items_are_spawned_once_and_rebuilt_only_when_changed() {
        let mut app = app();
        app.world_mut().resource_mut::<ActiveOverlay>().overlay.items =
            vec![spheres("cfv", 1000, 0.02), spheres("probe", 1, 0.03)];
        app.update();
        assert_eq!(count(&mut app, "cfv"), 1, "a large sphere set is one surface mesh");
        assert_eq!(count(&mut app, "probe"), 1);
        let first_cfv: Vec<Entity> = {
            let world = app.world_mut();
            let mut q = world.query::<(Entity, &OverlayEntity)>();
            q.iter(world).filter(|(_, o)| o.id == "cfv").map(|(e, _)| e).collect()
        };

        // Move only the probe: the CFV's entities survive untouched.
        app.world_mut().resource_mut::<ActiveOverlay>().overlay.items =
            vec![spheres("cfv", 1000, 0.02), spheres("probe", 1, 0.05)];
        app.update();
        let world = app.world_mut();
        for e in &first_cfv {
            assert!(world.get_entity(*e).is_ok(), "CFV entity was rebuilt");
        }
        assert_eq!(count(&mut app, "probe"), 1);

        // Remove the CFV: its entities go.
        app.world_mut().resource_mut::<ActiveOverlay>().overlay.items = vec![spheres("probe", 1, 0.05)];
        app.update();
        assert_eq!(count(&mut app, "cfv"), 0);
        assert_eq!(count(&mut app, "probe"), 1);
    }

    #[test]
    fn invalid_geometry_is_skipped() {
        let mut app = app();
        let mut bad_mesh = spheres("mesh", 0, 1.0);
        bad_mesh.shape = Shape::Mesh {
            vertices: vec![Point3::origin()],
            triangles: vec![[0, 1, 2]],
        };
        app.world_mut().resource_mut::<ActiveOverlay>().overlay.items =
            vec![spheres("zero-radius", 10, 0.0), bad_mesh];
        app.update();
        assert_eq!(count(&mut app, "zero-radius"), 0);
        assert_eq!(count(&mut app, "mesh"), 0);
    }
}
