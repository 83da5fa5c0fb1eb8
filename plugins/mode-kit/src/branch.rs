//! IK along a path on one continuous branch: every sample is seeded by the
//! previous sample's solution (the seed of the task first), the solver
//! returns the solution nearest its seed, and a joint step larger than
//! [`BRANCH_JUMP_RAD`] between neighbouring samples is a branch jump — a
//! failed check, never hidden.

use rpar_sdk::mode::IssueReason;
use rpar_sdk::{IkError, JointVector, Pose, RobotModel};

/// The largest joint step (rad or m) accepted between neighbouring samples.
/// The modes sample 2N + 1 ≥ 201 rows: a real motion moves a joint far less.
pub const BRANCH_JUMP_RAD: f64 = 0.3;

/// The IK state along one path.
#[derive(Clone)]
pub struct BranchIk<'a> {
    robot: &'a dyn RobotModel,
    seed: Vec<f64>,
    previous: Option<JointVector>,
}

impl<'a> BranchIk<'a> {
    /// Starts at `seed` (used as is when its length is the robot's dof,
    /// else zeros).
    pub fn new(robot: &'a dyn RobotModel, seed: &[f64]) -> Self {
        let seed = if seed.len() == robot.dof() { seed.to_vec() } else { vec![0.0; robot.dof()] };
        Self { robot, seed, previous: None }
    }

    /// Starts from a configuration already on the branch (e.g. the start
    /// point's solution), so the first sample is checked against it too.
    pub fn continuing(robot: &'a dyn RobotModel, q: JointVector) -> Self {
        Self { robot, seed: q.as_slice().to_vec(), previous: Some(q) }
    }

    /// Whether `other` is in the same state to the bit: the next sample of
    /// either gives the same result (the robot being the same).
    pub fn same_state(&self, other: &Self) -> bool {
        let bits = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        match (&self.previous, &other.previous) {
            (Some(a), Some(b)) => bits(a.as_slice(), b.as_slice()),
            (None, None) => bits(&self.seed, &other.seed),
            _ => false,
        }
    }

    /// The solution at `pose` on the branch, or why there is none: a branch
    /// jump gives the solution *and* [`IssueReason::Unreachable`].
    pub fn next(&mut self, pose: &Pose) -> (Option<JointVector>, Option<IssueReason>) {
        let seed = self.previous.as_ref().map_or(&self.seed[..], |v| v.as_slice());
        match self.robot.ik_nearest(pose, seed) {
            Ok(Some(v)) => {
                let jump = self.previous.as_ref().is_some_and(|p| p.iter().zip(v.iter()).any(|(a, b)| (a - b).abs() > BRANCH_JUMP_RAD));
                self.previous = Some(v.clone());
                (Some(v), jump.then_some(IssueReason::Unreachable))
            }
            Err(IkError::JointLimit { joint, .. }) => (None, Some(IssueReason::JointLimit { joint })),
            Ok(None) | Err(_) => (None, Some(IssueReason::Unreachable)),
        }
    }
}
