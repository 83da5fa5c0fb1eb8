//! Sampling a fitted path for planning (see `InteractionMode::sample_path`):
//! the tool-down poses, IK on one branch, the bounding cylinder in the CFV,
//! self-collision and obstacles (the mode toolkit); an executed motion
//! checked the same way at the end-effector poses it reaches.

use rpar_sdk::mode::{IssueReason, Motion, MotionCheck, SampledPath};
use rpar_sdk::{Frame, GeometricPath, JointTable, JointVector, ModeError, Pose, RobotModel};
use rpar_mode_kit::{BranchIk, IssueRuns, MotionWalk, Violation};

use super::*;

/// What the checks found at one sample.
#[derive(Default)]
struct SampleChecks {
    /// Link hits (self-collision, obstacles).
    hits: Vec<IssueReason>,
    /// The bounding cylinder leaves the CFV.
    outside: bool,
}

/// Scratch of the per-sample checks, one per thread.
#[derive(Default)]
struct CheckScratch {
    hits: Vec<rpar_mode_kit::Hit>,
    points: Vec<nalgebra::Point3<f64>>,
}

impl PickPlaceMode {
    /// Samples the path for planning (see [`InteractionMode::sample_path`]).
    pub(super) fn sample(&self, path: &dyn GeometricPath, s: &[f64], robot: &dyn RobotModel) -> Result<SampledPath, ModeError> {
        let cfv = self.cfv.as_deref().ok_or_else(|| rejected("no CFV yet"))?;
        let col = self.collider.as_deref();
        let start = self.edit.start.ok_or_else(|| rejected("no start point"))?;
        let seed0 = self.seed.clone().unwrap_or_else(|| Self::default_seed(robot));
        // The branch starts at the start point's solution, so the first
        // sample is checked against it too.
        let branch = match self.solve(robot, &start, &seed0) {
            Ok(q0) => BranchIk::continuing(robot, q0),
            Err(_) => BranchIk::new(robot, &seed0),
        };
        let n = s.len();
        let poses: Vec<Pose> = s.iter().map(|&sk| Pose::new(Frame::Base, Frame::EndEffector, tool_down_pose(&path.position(sk)))).collect();
        // IK runs on every sample (gap 1); the CFV and collision checks on
        // every `stride`-th (gap = stride). Both halves of the path at once
        // (`sample_branch`: the same result as in order).
        let stride = self.check_stride.max(1);
        let cylinder = &self.cylinder;
        let check = |k: usize, qk: Option<&JointVector>, scratch: &mut CheckScratch| -> Result<SampleChecks, ModeError> {
            let mut found = SampleChecks::default();
            if !(k.is_multiple_of(stride) || k + 1 == n) {
                return Ok(found);
            }
            if let (Some(v), Some(col)) = (qk, col) {
                let fk = robot.fk(v.as_slice()).map_err(|e| rejected(e.to_string()))?;
                col.hits(&fk.links, &mut scratch.hits);
                found.hits = scratch.hits.iter().map(|h| h.reason()).collect();
            }
            cylinder.points_into(&poses[k].iso, &mut scratch.points);
            found.outside = cfv.first_outside(&scratch.points).is_some();
            Ok(found)
        };
        let sampled = rpar_mode_kit::sample_branch(branch, &poses, check)?;
        let mut q = JointTable::zeros(n, robot.dof());
        let mut all_ok = true;
        let mut issues = IssueRuns::new();
        for (k, (one, &sk)) in sampled.iter().zip(s).enumerate() {
            if let Some(reason) = &one.problem {
                issues.push(reason.clone(), k, sk, 1);
                all_ok = false;
            }
            if let Some(v) = &one.q {
                q.row_mut(k).copy_from_slice(v.as_slice());
            }
            for reason in &one.checked.hits {
                issues.push(reason.clone(), k, sk, stride);
            }
            if one.checked.outside {
                issues.push(IssueReason::OutsideVolume, k, sk, stride);
            }
        }
        Ok(SampledPath { s: s.to_vec(), poses, q: all_ok.then_some(q), issues: issues.into_issues() })
    }

    /// Checks an executed motion (see [`InteractionMode::check_motion`]):
    /// the bounding cylinder at the end-effector pose the robot reaches
    /// against the CFV (depth: how far its farthest point lies outside
    /// every sphere), links against obstacles and each other (parry
    /// depths). Walked in steps of at most r0/2 of any cylinder point.
    pub(super) fn check_executed(&self, motion: &Motion, robot: &dyn RobotModel) -> Result<MotionCheck, ModeError> {
        let cfv = self.cfv.as_deref().ok_or_else(|| rejected("no CFV yet"))?;
        let col = self.collider.as_deref();
        let mut pts = Vec::with_capacity(self.cylinder.point_count());
        self.cylinder.points_into(&nalgebra::Isometry3::identity(), &mut pts);
        let tool_reach = pts.iter().map(|p| p.coords.norm()).fold(0.0, f64::max);
        let walk = MotionWalk { max_step: 0.5 * cfv.radius(), tool_reach };
        let tool_link = robot.dof();
        let mut contacts = Vec::new();
        rpar_mode_kit::check_motion(robot, motion, walk, |poses, state| {
            self.cylinder.points_into(&poses.end_effector, &mut pts);
            let margin = cfv.least_ball_margin(&pts, 0.0).unwrap_or(f64::INFINITY);
            if margin.is_finite() {
                state.volume_margin = Some(margin);
                if margin < 0.0 || cfv.first_outside(&pts).is_some() {
                    state.violations.push(Violation { reason: IssueReason::OutsideVolume, link: tool_link, depth: (-margin).max(0.0) });
                }
            } else {
                state.violations.push(Violation { reason: IssueReason::OutsideVolume, link: tool_link, depth: 0.0 });
            }
            if let Some(col) = col {
                state.obstacle_clearance = col.contacts(&poses.links, &mut contacts);
                state.violations.extend(contacts.iter().map(|c| Violation { reason: c.hit.reason(), link: c.link, depth: c.depth }));
            }
            Ok(())
        })
    }
}
