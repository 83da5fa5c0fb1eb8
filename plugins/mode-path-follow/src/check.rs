//! Swept end-effector check (§5.3.4, Fig. 6.9): the tool as a capsule along
//! each ruling, against the CFV and obstacles; offending parameter ranges and
//! the control points around them.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use rpar_mode_kit::Cfv;
use crate::control_point::ControlPoint;
use crate::ruled_surface::RuledSurface;

pub use rpar_mode_kit::Obstacle;

/// The swept EE model: a capsule of `tool_radius` from the tool tip along the
/// ruling for the ruling length ν, tested at points `spacing` apart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepModel {
    /// Capsule radius (m).
    pub tool_radius: f64,
    /// Distance between test points along a ruling (m).
    pub spacing: f64,
    /// Length of the ruling from the tip that must lie inside the CFV (m);
    /// `None`: all of ν.
    pub cfv_length: Option<f64>,
}

impl Default for SweepModel {
    fn default() -> Self {
        Self { tool_radius: 0.012, spacing: 0.012, cfv_length: None }
    }
}

/// Why a ruling failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SweepReason {
    /// The swept EE leaves the CFV.
    OutsideVolume,
    /// The swept EE hits obstacle `index`.
    Obstacle(usize),
}

/// A run of consecutive failing rulings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepIssue {
    /// First failing ruling index j.
    pub j_start: usize,
    /// Last failing ruling index j.
    pub j_end: usize,
    /// Normalised arc length of the first failing ruling.
    pub a_start: f64,
    /// Normalised arc length of the last failing ruling.
    pub a_end: f64,
    /// Why.
    pub reason: SweepReason,
    /// Control points (k) bracketing the range: the last one at or before
    /// `a_start` and the first one at or after `a_end`.
    pub control_points: Vec<usize>,
}

impl SweepIssue {
    /// A sentence for the overlay tooltip or the report.
    pub fn message(&self) -> String {
        let what = match self.reason {
            SweepReason::OutsideVolume => "leaves the CFV".to_owned(),
            SweepReason::Obstacle(i) => format!("hits obstacle {i}"),
        };
        format!(
            "the end-effector {what} for a ∈ [{:.3}, {:.3}] (rulings {}–{}); adjust control points {:?}",
            self.a_start, self.a_end, self.j_start, self.j_end, self.control_points
        )
    }
}

/// Checks one ruling; `None` if it is free.
pub fn check_ruling(tip: &Point3<f64>, w: &Vector3<f64>, nu: f64, model: &SweepModel, cfv: Option<&Cfv>, obstacles: &[Obstacle]) -> Option<SweepReason> {
    let h = model.spacing.max(1e-4);
    let steps = (nu / h).ceil().max(1.0) as usize;
    let h = nu / steps as f64;
    // Every point of the segment is within h/2 of a test point, so testing a
    // ball of r + h/2 (CFV) and a clearance of r + h/2 (obstacles) is conservative.
    let r = model.tool_radius + 0.5 * h;
    let cfv_len = model.cfv_length.unwrap_or(nu).min(nu);
    for i in 0..=steps {
        let d = i as f64 * h;
        let x = tip + w * d;
        if let Some(cfv) = cfv
            && d <= cfv_len + 1e-12
            && !cfv.contains_ball(&x, r)
        {
            return Some(SweepReason::OutsideVolume);
        }
        if let Some(idx) = obstacles.iter().position(|o| o.distance(&x) < r) {
            return Some(SweepReason::Obstacle(idx));
        }
    }
    None
}

/// The margins of one ruling, for checking an executed motion: how far the
/// swept capsule stays inside the CFV (m; negative: outside, by that much)
/// and its clearance to the nearest obstacle with that obstacle's index
/// (m; negative: penetration), over the same test points as [`check_ruling`].
pub fn ruling_margins(tip: &Point3<f64>, w: &Vector3<f64>, nu: f64, model: &SweepModel, cfv: Option<&Cfv>, obstacles: &[Obstacle]) -> (Option<f64>, Option<(f64, usize)>) {
    let h = model.spacing.max(1e-4);
    let steps = (nu / h).ceil().max(1.0) as usize;
    let h = nu / steps as f64;
    let r = model.tool_radius + 0.5 * h;
    let cfv_len = model.cfv_length.unwrap_or(nu).min(nu);
    let (mut volume, mut clearance): (Option<f64>, Option<(f64, usize)>) = (None, None);
    for i in 0..=steps {
        let d = i as f64 * h;
        let x = tip + w * d;
        if let Some(cfv) = cfv
            && d <= cfv_len + 1e-12
            && let Some(m) = cfv.ball_margin(&x, r)
        {
            volume = Some(volume.map_or(m, |v| v.min(m)));
        }
        for (index, o) in obstacles.iter().enumerate() {
            let gap = o.distance(&x) - r;
            if clearance.is_none_or(|(c, _)| gap < c) {
                clearance = Some((gap, index));
            }
        }
    }
    (volume, clearance)
}

/// Checks every ruling of `surface` and groups failures into ranges.
pub fn check_surface(surface: &RuledSurface, model: &SweepModel, cfv: Option<&Cfv>, obstacles: &[Obstacle], control_points: &[ControlPoint]) -> Vec<SweepIssue> {
    let mut issues: Vec<SweepIssue> = Vec::new();
    let mut open: Option<(usize, SweepReason)> = None;
    let rulings = surface.rulings();
    let close = |issues: &mut Vec<SweepIssue>, start: usize, end: usize, reason: SweepReason| {
        let (a0, a1) = (rulings[start].a, rulings[end].a);
        let before = control_points.iter().rev().find(|c| c.a <= a0 + 1e-12).map(|c| c.k);
        let after = control_points.iter().find(|c| c.a >= a1 - 1e-12).map(|c| c.k);
        let mut cps: Vec<usize> = before.into_iter().chain(after).collect();
        cps.dedup();
        issues.push(SweepIssue { j_start: start, j_end: end, a_start: a0, a_end: a1, reason, control_points: cps });
    };
    for (j, r) in rulings.iter().enumerate() {
        let fail = check_ruling(&r.p, &r.w, surface.nu(), model, cfv, obstacles);
        match (open, fail) {
            (None, Some(reason)) => open = Some((j, reason)),
            (Some((s, reason)), Some(now)) if now != reason => {
                close(&mut issues, s, j - 1, reason);
                open = Some((j, now));
            }
            (Some((s, reason)), None) => {
                close(&mut issues, s, j - 1, reason);
                open = None;
            }
            _ => {}
        }
    }
    if let Some((s, reason)) = open {
        close(&mut issues, s, rulings.len() - 1, reason);
    }
    issues
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacle_distances() {
        let b = Obstacle::Cuboid { pose: nalgebra::Isometry3::translation(1.0, 0.0, 0.0), half_extents: Vector3::new(0.1, 0.2, 0.3) };
        assert!((b.distance(&Point3::new(1.5, 0.0, 0.0)) - 0.4).abs() < 1e-12);
        assert_eq!(b.distance(&Point3::new(1.0, 0.1, 0.0)), 0.0);
        let c = Obstacle::Capsule { a: Point3::origin(), b: Point3::new(0.0, 0.0, 1.0), radius: 0.1 };
        assert!((c.distance(&Point3::new(0.5, 0.0, 0.5)) - 0.4).abs() < 1e-12);
        assert!((c.distance(&Point3::new(0.0, 0.0, 1.5)) - 0.4).abs() < 1e-12);
    }
}
