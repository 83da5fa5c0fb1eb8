//! # rpar-mode-kit
//!
//! What the interaction modes share, so that every mode checks a path the
//! same way (thesis §4.4.3): depends on the SDK and parry only.
//!
//! * [`cfv`]: the collision-free volume (eq. 4.1), one index for both
//!   modes: incremental insertion, point, ball and whole-path queries.
//! * [`collision`]: the robot's link shapes in parry, the collision matrix
//!   (adjacent links skipped, §4.4.3.1), self-collision and link–obstacle
//!   hits at one configuration ([`Collider`]).
//! * [`obstacle`]: static obstacle primitives in B ([`Obstacle`]) with their
//!   distance and their parry shape.
//! * [`branch`]: IK along a path on one continuous branch ([`BranchIk`]):
//!   each sample seeded by the previous one, a joint step above
//!   [`BRANCH_JUMP_RAD`] reported as a branch jump.
//! * [`along`]: that IK and per-sample checks on two threads, with the
//!   one-thread result to the bit ([`sample_branch`]).
//! * [`issues`]: failed checks merged into parameter ranges ([`IssueRuns`]).
//! * [`motion`]: an executed motion checked like a planned path, densified
//!   between control steps, failures as time ranges with depths.
//! * [`section`]: file-edge types of task sections (mm, deg in the field
//!   names): points, obstacles.
//! * [`convert`]: nalgebra ↔ parry.

pub mod along;
pub mod branch;
pub mod cfv;
pub mod collision;
pub mod convert;
pub mod issues;
pub mod motion;
pub mod obstacle;
pub mod section;

pub use along::{PARALLEL_MIN_SAMPLES, Sampled, sample_branch};
pub use branch::{BRANCH_JUMP_RAD, BranchIk};
pub use cfv::{Cfv, CfvError};
pub use collision::{Collider, Contact, Hit, ShapeError};
pub use issues::IssueRuns;
pub use motion::{MotionWalk, StateCheck, Violation, check_motion};
pub use obstacle::Obstacle;
