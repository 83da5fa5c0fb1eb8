//! Visual cues beyond the mode's overlay: the probe, the 2-D workspace fan
//! on the table at the probe's height (§3.3.5, Fig. 3.7) and, on hover, the
//! reason a red path stretch failed its check (§4.3).

use bevy::color::palettes::css;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use rpar_sdk::robot::WorkspaceFan;

use crate::frames;
use crate::interaction::ProbeState;
use crate::plan_view::current_outcome;
use crate::providers::Providers;
use crate::replan::PlanState;
use crate::viewport::ViewportCamera;

/// Height of the fan when no probe is tracked (m).
const DEFAULT_FAN_HEIGHT: f64 = 0.3;

/// Cursor distance (px) within which a path sample is "hovered".
const HOVER_PX: f32 = 8.0;

/// Workspace fan and path-issue tooltips (needs gizmos and egui).
pub struct CuesPlugin;

impl Plugin for CuesPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<FanCache>().add_systems(Update, ((update_fan, draw_fan).chain(), draw_probe)).add_systems(EguiPrimaryContextPass, path_issue_tooltip);
    }
}

/// The fan at the probe's height, recomputed when the height changes by a centimetre.
#[derive(Resource, Debug, Default)]
pub struct FanCache {
    /// Height (cm) the fan was computed for.
    pub height_cm: Option<i64>,
    /// The fan, if the robot knows it.
    pub fan: Option<WorkspaceFan>,
}

fn update_fan(providers: Res<Providers>, probe: Res<ProbeState>, mut cache: ResMut<FanCache>) {
    let Some(robot) = providers.robot() else {
        return;
    };
    let z = probe.pose.as_ref().filter(|p| p.tip.parent == rpar_sdk::Frame::Base).map_or(DEFAULT_FAN_HEIGHT, |p| p.tip_position().z);
    let cm = (z * 100.0).round() as i64;
    if cache.height_cm != Some(cm) {
        cache.height_cm = Some(cm);
        cache.fan = robot.workspace_fan(cm as f64 / 100.0);
    }
}

/// The fan's outline on the table plane z = 0 of B.
pub fn fan_outline(fan: &WorkspaceFan, segments: usize) -> Vec<nalgebra::Point3<f64>> {
    let arc = |r: f64, reverse: bool| {
        (0..=segments).map(move |k| {
            let k = if reverse { segments - k } else { k };
            let a = fan.angle_min + (fan.angle_max - fan.angle_min) * k as f64 / segments as f64;
            nalgebra::Point3::new(r * a.cos(), r * a.sin(), 0.0)
        })
    };
    let mut points: Vec<_> = arc(fan.r_max, false).chain(arc(fan.r_min, true)).collect();
    if let Some(first) = points.first().copied() {
        points.push(first);
    }
    points
}

fn draw_fan(cache: Res<FanCache>, mut gizmos: Gizmos) {
    if let Some(fan) = &cache.fan {
        gizmos.linestrip(fan_outline(fan, 48).iter().map(frames::point), css::GOLD.with_alpha(0.8));
    }
}

/// The probe: its tip and a 10 cm shaft along its z axis (§3.2.1), grey
/// while the pose is stale (held, not measured).
fn draw_probe(probe: Res<ProbeState>, mut gizmos: Gizmos) {
    let Some(pose) = probe.pose.as_ref().filter(|p| p.tip.parent == rpar_sdk::Frame::Base) else {
        return;
    };
    let colour = if pose.stale { css::GRAY } else { css::ORANGE_RED };
    let tip = pose.tip_position();
    let back = tip - pose.tip.iso.rotation * nalgebra::Vector3::z() * 0.1;
    gizmos.sphere(Isometry3d::from_translation(frames::point(&tip)), 0.006, colour);
    gizmos.line(frames::point(&tip), frames::point(&back), colour);
}

fn path_issue_tooltip(
    mut contexts: EguiContexts,
    state: Res<PlanState>,
    window: Query<&Window, With<PrimaryWindow>>,
    camera: Query<(&Camera, &GlobalTransform), With<ViewportCamera>>,
) -> Result {
    let Some(replan) = current_outcome(&state).and_then(|o| o.replan.clone()) else {
        return Ok(());
    };
    if replan.samples.issues.is_empty() {
        return Ok(());
    }
    let (Ok(window), Ok((cam, transform))) = (window.single(), camera.single()) else {
        return Ok(());
    };
    let Some(cursor) = window.cursor_position() else {
        return Ok(());
    };
    // The nearest sample on screen that lies on a failed stretch.
    let hovered = replan
        .samples
        .poses
        .iter()
        .zip(&replan.samples.s)
        .filter_map(|(p, &s)| {
            let issue = replan.samples.issues.iter().find(|i| i.covers(s))?;
            let px = cam.world_to_viewport(transform, frames::vector(&p.translation())).ok()?;
            let d = px.distance(cursor);
            (d <= HOVER_PX).then_some((d, s, issue))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, s, issue)) = hovered else {
        return Ok(());
    };
    let ctx = contexts.ctx_mut()?;
    egui::Area::new(egui::Id::new("path-issue")).fixed_pos([cursor.x + 14.0, cursor.y + 10.0]).show(ctx, |ui| {
        egui::Frame::popup(ui.style()).show(ui, |ui| {
            ui.colored_label(egui::Color32::LIGHT_RED, rpar_pipeline::plan::reason_text(&issue.reason));
            ui.weak(format!("s = {s:.3} (stretch {:.3} … {:.3})", issue.s_start, issue.s_end));
        });
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fan_outline_is_closed_on_the_table_between_its_radii() {
        let fan = WorkspaceFan { z: 0.3, r_min: 0.2, r_max: 0.6, angle_min: -2.0, angle_max: 2.0 };
        let o = fan_outline(&fan, 10);
        assert_eq!(o.first(), o.last());
        for p in &o {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            assert!(p.z == 0.0 && (0.2 - 1e-12..=0.6 + 1e-12).contains(&r));
        }
        assert_eq!(o.len(), 2 * 11 + 1);
    }
}
