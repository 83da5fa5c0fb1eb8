//! Which profile [`Operation`]s an edit was, told from the mode's
//! [`EditState`] before and after one probe event — so a host can refuse
//! or log "moved a control point" without knowing the mode.
//!
//! Points are matched by position: a point present before and after is the
//! same point; unmatched points pair up in order as moves, the rest are
//! created (or inserted, when the action was `Insert`) or deleted.
//! Orientations are compared on matched and moved points: none → some is a
//! definition, some → other or none a modification. A changed setup
//! fingerprint (free space, curve, start and goal) is a change of the task.

use nalgebra::{Point3, UnitQuaternion};
use rpar_sdk::ProbeAction;
use rpar_sdk::mode::EditState;

use crate::profile::Operation;

/// Positions closer than this are the same point (m).
const SAME_POINT_M: f64 = 1e-9;
/// Orientations closer than this are the same (rad).
const SAME_ROTATION_RAD: f64 = 1e-9;

/// The operations that lead from `before` to `after` under `action`, one
/// entry per point created, inserted, deleted or moved and per orientation
/// defined or modified (empty: the edit state did not change).
pub fn classify(before: &EditState, after: &EditState, action: Option<ProbeAction>) -> Vec<Operation> {
    let same = |a: &Point3<f64>, b: &Point3<f64>| (a - b).norm() <= SAME_POINT_M;
    // Greedy in-order matching keeps the order of the control points.
    let mut used = vec![false; before.control_points.len()];
    let mut pairs: Vec<(Option<usize>, usize)> = Vec::with_capacity(after.control_points.len());
    for (j, p) in after.control_points.iter().enumerate() {
        let found = (0..before.control_points.len()).find(|&i| !used[i] && same(&before.control_points[i], p));
        if let Some(i) = found {
            used[i] = true;
        }
        pairs.push((found, j));
    }
    let mut gone = (0..before.control_points.len()).filter(|&i| !used[i]);
    let mut ops = Vec::new();
    let mut compare = Vec::new();
    for (found, j) in pairs {
        match found {
            Some(i) => compare.push((i, j)),
            None => match gone.next() {
                Some(i) => {
                    ops.push(Operation::MovePoint);
                    compare.push((i, j));
                }
                None => {
                    ops.push(if action == Some(ProbeAction::Insert) { Operation::InsertPoint } else { Operation::CreatePoint });
                    if after.orientations.get(j).copied().flatten().is_some() {
                        ops.push(Operation::DefineOrientation);
                    }
                }
            },
        }
    }
    ops.extend(gone.map(|_| Operation::DeletePoint));
    if before.setup != after.setup {
        ops.push(Operation::ChangeTaskSetup);
    }
    for (i, j) in compare {
        let (was, now) = (before.orientations.get(i).copied().flatten(), after.orientations.get(j).copied().flatten());
        match (was, now) {
            (None, Some(_)) => ops.push(Operation::DefineOrientation),
            (Some(_), None) => ops.push(Operation::ModifyOrientation),
            (Some(a), Some(b)) if differ(&a, &b) => ops.push(Operation::ModifyOrientation),
            _ => {}
        }
    }
    ops
}

fn differ(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> bool {
    a.angle_to(b) > SAME_ROTATION_RAD
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn state(points: &[f64], orientations: &[Option<f64>]) -> EditState {
        EditState {
            control_points: points.iter().map(|x| Point3::new(*x, 0.0, 0.3)).collect(),
            orientations: orientations.iter().map(|a| a.map(|a| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a))).collect(),
            setup: 7,
        }
    }

    #[test]
    fn point_edits() {
        let s0 = state(&[0.1, 0.2], &[None, None]);
        let created = state(&[0.1, 0.2, 0.3], &[None, None, None]);
        assert_eq!(classify(&s0, &created, Some(ProbeAction::Primary)), vec![Operation::CreatePoint]);
        let inserted = state(&[0.1, 0.15, 0.2], &[None, None, None]);
        assert_eq!(classify(&s0, &inserted, Some(ProbeAction::Insert)), vec![Operation::InsertPoint]);
        assert_eq!(classify(&created, &s0, Some(ProbeAction::Undo)), vec![Operation::DeletePoint]);
        let moved = state(&[0.1, 0.25], &[None, None]);
        assert_eq!(classify(&s0, &moved, Some(ProbeAction::Primary)), vec![Operation::MovePoint]);
        assert!(classify(&s0, &s0, Some(ProbeAction::NextStep)).is_empty());
        // The first two points of a creation step placed by the mode.
        assert_eq!(classify(&EditState { setup: 7, ..EditState::default() }, &s0, Some(ProbeAction::NextStep)), vec![Operation::CreatePoint; 2]);
    }

    #[test]
    fn orientation_edits() {
        let s0 = state(&[0.1, 0.2, 0.3], &[None, None, None]);
        let defined = state(&[0.1, 0.2, 0.3], &[Some(0.5), None, None]);
        assert_eq!(classify(&s0, &defined, Some(ProbeAction::Primary)), vec![Operation::DefineOrientation]);
        let modified = state(&[0.1, 0.2, 0.3], &[Some(0.7), None, None]);
        assert_eq!(classify(&defined, &modified, Some(ProbeAction::Secondary)), vec![Operation::ModifyOrientation]);
        assert_eq!(classify(&defined, &s0, Some(ProbeAction::Undo)), vec![Operation::ModifyOrientation]);
        // Deleting a point keeps the others' orientations: one delete, nothing else.
        let fewer = state(&[0.1, 0.3], &[Some(0.5), None]);
        assert_eq!(classify(&defined, &fewer, Some(ProbeAction::Delete)), vec![Operation::DeletePoint]);
    }

    #[test]
    fn setup_changes() {
        let s0 = state(&[0.1], &[None]);
        let demonstrating = EditState { setup: 8, ..s0.clone() };
        assert_eq!(classify(&s0, &demonstrating, Some(ProbeAction::Primary)), vec![Operation::ChangeTaskSetup]);
    }
}
