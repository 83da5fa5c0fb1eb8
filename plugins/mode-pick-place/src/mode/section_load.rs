//! A mode built from the task file's section (`InteractionMode::load_task_section`).

use rpar_sdk::mode::SectionError;
use rpar_sdk::RobotModel;
use rpar_mode_kit::{Cfv, Collider};

use super::*;

impl PickPlaceMode {
    /// Builds a mode from a parsed section; the current mode is not touched.
    pub(super) fn build_from_section(&self, sec: &PickPlaceSection, robot: &dyn RobotModel) -> Result<Self, SectionError> {
        let field_err = |field: &str, message: String| SectionError { position: None, field: Some(field.to_owned()), message };
        let mut m = PickPlaceMode::new();
        m.ops = sec.operations.clone();
        let c = &sec.cylinder;
        if !(c.radius_mm > 0.0 && c.height_mm > 0.0 && c.origin_offset_mm.is_finite()) {
            return Err(field_err("cylinder", "radius_mm and height_mm must be > 0".into()));
        }
        m.cylinder = BoundingCylinder::new(c.radius_mm * 1e-3, c.height_mm * 1e-3, c.origin_offset_mm * 1e-3, c.rings, c.around);
        if let Some(seed) = &sec.ik_seed_deg {
            if seed.len() != robot.dof() {
                return Err(field_err("ik_seed_deg", format!("has {} values, the robot has {} joints", seed.len(), robot.dof())));
            }
            m.seed = Some(seed.iter().map(|d| d.to_radians()).collect());
        }
        let (r0, centres) = sec.cfv.spheres();
        if centres.is_empty() {
            return Err(field_err("cfv", "the CFV is empty (no sphere centres)".into()));
        }
        m.r0 = r0;
        m.cfv = Some(Arc::new(Cfv::new(centres, r0).map_err(|e| field_err("cfv", e.to_string()))?));
        let mut obstacles = Vec::new();
        m.obstacle_meshes = sec.obstacles.iter().map(|o| {
            let (v, t) = o.mesh();
            (o.name.clone(), v, t)
        }).collect();
        for (k, o) in sec.obstacles.iter().enumerate() {
            let (shape, local) = rpar_mode_kit::collision::to_parry(k, &o.link_shape())
                .map_err(|e| field_err(&format!("obstacles[{k}]"), e.to_string()))?;
            obstacles.push((shape, o.pose() * rpar_mode_kit::convert::isometry(&local)));
        }
        let col = Collider::new(robot.dof(), &robot.collision_geometry(), obstacles, &sec.excluded_pairs)
            .map_err(|e| field_err("robot", e.to_string()))?;
        m.collider = Some(Arc::new(col));
        let start = point_mm(sec.start_mm);
        let goal = point_mm(sec.goal_mm);
        m.validate_point(robot, &start, "start").map_err(|e| field_err("start_mm", e.to_string()))?;
        m.validate_point(robot, &goal, "goal").map_err(|e| field_err("goal_mm", e.to_string()))?;
        let mut cps = Vec::new();
        for (i, &p) in sec.control_points_mm.iter().enumerate() {
            let p = point_mm(p);
            m.validate_point(robot, &p, &format!("control point {i}"))
                .map_err(|e| field_err(&format!("control_points_mm[{i}]"), e.to_string()))?;
            cps.push(p);
        }
        m.edit = Edit { start: Some(start), goal: Some(goal), control_points: cps };
        m.step = if m.edit.control_points.is_empty() { CREATE } else { MODIFY };
        Ok(m)
    }

}
