//! What the mode shows: start and goal, the CFV, control points and the
//! highlighted selection, obstacles (an overlay; the mode never draws).

use nalgebra::Point3;
use rpar_sdk::Overlay;
use rpar_sdk::overlay::{OverlayItem, Rgba, Shape, Style};

use super::*;

impl PickPlaceMode {
    /// What the mode shows ([`InteractionMode::overlay`]).
    pub(super) fn overlay_items(&self) -> Overlay {
        let mut items = Vec::new();
        let style = |color, width| Style { color, width };
        if let Some(cfv) = &self.cfv {
            items.push(OverlayItem {
                id: "cfv".into(),
                shape: Shape::Spheres { centres: cfv.centres().to_vec(), radius: cfv.radius() },
                style: style(Rgba::VOLUME, 1.0),
                highlight: false,
                tooltip: Some(format!("CFV: {} spheres, r0 = {:.1} mm", cfv.len(), cfv.radius() * 1e3)),
            });
        }
        let mut rec: Vec<Point3<f64>> = self.recorded.clone();
        rec.extend(self.stroke.iter().flatten().copied());
        if !rec.is_empty() {
            items.push(OverlayItem {
                id: "demonstration".into(),
                shape: Shape::Spheres { centres: rec, radius: self.r0 },
                style: style(Rgba::VOLUME, 1.0),
                highlight: self.stroke.is_some(),
                tooltip: None,
            });
        }
        for (k, (name, vertices, triangles)) in self.obstacle_meshes.iter().enumerate() {
            items.push(OverlayItem {
                id: format!("obstacle-{k}"),
                shape: Shape::Mesh { vertices: vertices.clone(), triangles: triangles.clone() },
                style: style(Rgba([0.55, 0.55, 0.6, 0.85]), 1.0),
                highlight: false,
                tooltip: Some(format!("obstacle {k}: {name}")),
            });
        }
        let ends: Vec<Point3<f64>> = self.edit.start.iter().chain(self.edit.goal.iter()).copied().collect();
        if !ends.is_empty() {
            items.push(OverlayItem { id: "start-goal".into(), shape: Shape::Points(ends), style: style(Rgba::GREEN, 12.0), highlight: false, tooltip: Some("start, goal".into()) });
        }
        if !self.edit.control_points.is_empty() {
            items.push(OverlayItem {
                id: "control-points".into(),
                shape: Shape::Points(self.edit.control_points.clone()),
                style: style(Rgba([1.0, 1.0, 1.0, 1.0]), 10.0),
                highlight: false,
                tooltip: None,
            });
        }
        if self.step == MODIFY {
            let all = self.all_points();
            match self.selection() {
                Some(Selection::Point(i)) => items.push(OverlayItem {
                    id: "selection".into(),
                    shape: Shape::Points(vec![self.edit.control_points[i]]),
                    style: style(Rgba::YELLOW, 16.0),
                    highlight: true,
                    tooltip: Some(format!("control point {i}: Delete, or Primary to move")),
                }),
                Some(Selection::Gap(g)) if g + 1 < all.len() => items.push(OverlayItem {
                    id: "selection".into(),
                    shape: Shape::Polyline(vec![all[g], all[g + 1]]),
                    style: style(Rgba::YELLOW, 4.0),
                    highlight: true,
                    tooltip: Some(format!("gap {g}: Insert a control point here")),
                }),
                _ => {}
            }
        }
        Overlay { items }
    }
}
