//! The active robot in the viewport: one mesh entity per link shape of the
//! model's collision geometry, posed every frame from forward kinematics,
//! plus a kinematic skeleton drawn with gizmos.

use std::f32::consts::FRAC_PI_2;

use bevy::asset::RenderAssetUsages;
use bevy::color::palettes::css;
use bevy::mesh::PrimitiveTopology;
use bevy::prelude::*;
use rpar_sdk::robot::LinkShape;

use crate::frames;
use crate::providers::Providers;

/// Draws the active robot model.
pub struct RobotViewPlugin;

impl Plugin for RobotViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<RobotConfiguration>()
            .init_resource::<LinkHighlight>()
            .add_systems(Update, (spawn_link_meshes, pose_links, colour_links).chain());
        if app.is_plugin_added::<bevy::gizmos::GizmoPlugin>() {
            app.add_systems(Update, draw_skeleton.after(pose_links));
        }
    }
}

/// The joint configuration the robot is drawn in (rad or m, one per joint).
/// Empty until a robot is active; then zero clamped into the joint ranges.
#[derive(Resource, Debug, Clone, Default)]
pub struct RobotConfiguration(pub Vec<f64>);

/// The link drawn highlighted (the link of largest m_u during playback,
/// §4.5.2) and its m_u; red when m_u > 1.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct LinkHighlight(pub Option<(usize, f64)>);

/// The robot's colour.
const LINK_COLOUR: Color = Color::srgb(0.93, 0.55, 0.15);

/// A mesh attached to robot link `link` (0 = base) at `offset` in the link frame.
#[derive(Component, Debug, Clone)]
pub struct RobotLink {
    /// 0 for the base, i for link i.
    pub link: usize,
    /// Shape pose in the link frame, Bevy's primitive axis already turned onto the SDK's.
    pub offset: Transform,
}

/// (Re)builds the link meshes whenever the active robot changes (a session
/// opened, a modified model applied).
fn spawn_link_meshes(
    mut commands: Commands,
    providers: Res<Providers>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    existing: Query<Entity, With<RobotLink>>,
    mut shown: Local<Option<usize>>,
    mut config: ResMut<RobotConfiguration>,
) {
    let current = providers.robot.as_ref().map(|r| std::sync::Arc::as_ptr(r) as *const () as usize);
    if *shown == current {
        return;
    }
    *shown = current;
    for e in &existing {
        commands.entity(e).despawn();
    }
    let Some(robot) = providers.robot() else {
        return;
    };
    config.0.clear();
    for warning in robot.describe().warnings {
        warn!("robot {}: {warning}", robot.name());
    }
    // The display shapes (a URDF's <visual> meshes); collision checks use
    // the collision shapes, which may be coarser.
    for geometry in robot.visual_geometry() {
        let Some((mesh, axis_fix)) = shape_mesh(&geometry.shape) else {
            warn!("link {}: shape cannot be drawn", geometry.link);
            continue;
        };
        let offset = frames::local_transform(&geometry.offset) * axis_fix;
        // One material per shape, so a single link can be highlighted.
        let material = materials.add(StandardMaterial { base_color: LINK_COLOUR, perceptual_roughness: 0.6, ..default() });
        commands.spawn((
            Mesh3d(meshes.add(mesh)),
            MeshMaterial3d(material),
            RobotLink {
                link: geometry.link,
                offset,
            },
            Transform::default(),
        ));
    }
}

/// A Bevy mesh for an SDK shape, and the local rotation that turns Bevy's
/// primitive axis (y) onto the SDK's (z) where they differ.
fn shape_mesh(shape: &LinkShape) -> Option<(Mesh, Transform)> {
    let y_to_z = Transform::from_rotation(Quat::from_rotation_x(FRAC_PI_2));
    let finite = |v: f64| v.is_finite() && v > 0.0;
    Some(match shape {
        LinkShape::Cuboid { half_extents: h } if h.iter().all(|v| finite(*v)) => (
            Cuboid::new(2.0 * h.x as f32, 2.0 * h.y as f32, 2.0 * h.z as f32).into(),
            Transform::IDENTITY,
        ),
        LinkShape::Cylinder {
            radius,
            half_height,
        } if finite(*radius) && finite(*half_height) => (
            Cylinder::new(*radius as f32, 2.0 * *half_height as f32).into(),
            y_to_z,
        ),
        LinkShape::Capsule {
            radius,
            half_height,
        } if finite(*radius) && half_height.is_finite() && *half_height >= 0.0 => (
            Capsule3d::new(*radius as f32, 2.0 * *half_height as f32).into(),
            y_to_z,
        ),
        LinkShape::Sphere { radius } if finite(*radius) => {
            (Sphere::new(*radius as f32).into(), Transform::IDENTITY)
        }
        LinkShape::Mesh {
            vertices,
            triangles,
        } => (triangle_mesh(vertices, triangles)?, Transform::IDENTITY),
        _ => return None,
    })
}

/// A flat-shaded mesh: three vertices per triangle with the face normal.
/// `None` if an index is out of range or the mesh is empty.
fn triangle_mesh(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Option<Mesh> {
    let mut positions = Vec::with_capacity(triangles.len() * 3);
    let mut normals = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices.get(i as usize).map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)));
        let (a, b, c) = (a?, b?, c?);
        let n = (b - a).cross(c - a).normalize_or_zero();
        positions.extend([a, b, c]);
        normals.extend([n, n, n]);
    }
    if positions.is_empty() {
        return None;
    }
    Some(
        Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
            .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
            .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals),
    )
}

fn initial_configuration(robot: &dyn rpar_sdk::RobotModel) -> Vec<f64> {
    robot
        .limits()
        .joints()
        .iter()
        .map(|l| 0.0_f64.clamp(l.position_min, l.position_max))
        .collect()
}

fn pose_links(
    providers: Res<Providers>,
    mut config: ResMut<RobotConfiguration>,
    mut links: Query<(&RobotLink, &mut Transform)>,
) {
    let Some(robot) = providers.robot() else {
        return;
    };
    if config.0.len() != robot.dof() {
        config.0 = initial_configuration(robot.as_ref());
    }
    let Ok(poses) = robot.fk(&config.0) else {
        return;
    };
    for (link, mut transform) in &mut links {
        let frame = match link.link {
            0 => Transform::from_rotation(frames::world_from_base()),
            i => match poses.links.get(i - 1) {
                Some(pose) => frames::transform(pose),
                None => continue,
            },
        };
        *transform = frame * link.offset;
    }
}

fn colour_links(
    highlight: Res<LinkHighlight>,
    links: Query<(&RobotLink, &MeshMaterial3d<StandardMaterial>)>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    if !highlight.is_changed() {
        return;
    }
    for (link, material) in &links {
        let colour = match highlight.0 {
            Some((l, mu)) if l == link.link && mu > 1.0 => Color::srgb(0.95, 0.1, 0.1),
            Some((l, _)) if l == link.link => Color::srgb(1.0, 0.85, 0.2),
            _ => LINK_COLOUR,
        };
        if let Some(mut m) = materials.get_mut(&material.0) {
            m.base_color = colour;
        }
    }
}

/// A line from each joint frame to the next, axes at the flange and the end-effector.
fn draw_skeleton(mut gizmos: Gizmos, providers: Res<Providers>, config: Res<RobotConfiguration>) {
    let Some(robot) = providers.robot() else {
        return;
    };
    let Ok(poses) = robot.fk(&config.0) else {
        return;
    };
    let mut previous = Vec3::ZERO;
    for link in &poses.links {
        let p = frames::vector(&link.translation.vector);
        gizmos.line(previous, p, css::WHITE);
        gizmos.sphere(Isometry3d::from_translation(p), 0.012, css::WHITE);
        previous = p;
    }
    gizmos.line(previous, frames::vector(&poses.flange.translation.vector), css::WHITE);
    gizmos.axes(frames::transform(&poses.flange), 0.08);
    gizmos.axes(frames::transform(&poses.end_effector), 0.05);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_shapes_are_not_drawn() {
        let bad = [
            LinkShape::Sphere { radius: f64::NAN },
            LinkShape::Cylinder {
                radius: -1.0,
                half_height: 0.1,
            },
            LinkShape::Mesh {
                vertices: vec![[0.0; 3]],
                triangles: vec![[0, 1, 2]],
            },
            LinkShape::Mesh {
                vertices: vec![],
                triangles: vec![],
            },
        ];
        for shape in &bad {
            assert!(shape_mesh(shape).is_none(), "{shape:?} accepted");
        }
    }

    #[test]
    fn triangle_meshes_get_face_normals() {
        let mesh = triangle_mesh(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]])
            .expect("valid mesh");
        assert_eq!(mesh.count_vertices(), 3);
        let normals = mesh.attribute(Mesh::ATTRIBUTE_NORMAL).and_then(|a| a.as_float3()).expect("normals");
        assert_eq!(normals[0], [0.0, 0.0, 1.0]);
    }
}
