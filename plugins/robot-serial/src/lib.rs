//! # rpar-robot-serial
//!
//! Serial-chain robot models for rpar: a [`SerialRobot`] implementing
//! [`rpar_sdk::RobotModel`] from a standard D-H `robot.ron` (thesis §3.3.2,
//! Table 6-1/6-2) or a URDF, both converted to one internal [`chain::Chain`]
//! so they share the kinematics ([`kinematics`], [`ik`]) and dynamics
//! ([`rnea`], [`crba`]) code. The Scorbot ER-VII preset lives in
//! `assets/robots/scorbot-er7/`.
//!
//! ```
//! use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
//! use rpar_sdk::RobotModel;
//!
//! let robot = load_robot("scorbot-er7", &repo_assets_root()).unwrap();
//! assert_eq!(robot.dof(), 5);
//! let ee = robot.fk(&[0.0; 5]).unwrap().end_effector;
//! // Table 6-1 at q = 0: x = a1 + a2 + a3, y = d3, z = d1 − d5 (tool excluded).
//! assert!((ee.translation.vector.x - 0.600).abs() < 1e-12);
//! ```

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod aba;
pub mod chain;
pub mod crba;
pub mod dh;
pub mod dh_layout;
pub mod discover;
pub mod edit;
pub mod error;
pub mod export;
pub mod ik;
pub mod joint_frame;
pub mod joint_rotation;
pub mod info;
pub mod kinematics;
pub mod mesh;
pub mod model;
pub mod numeric_ik;
pub mod packages;
pub mod plugin;
pub mod rnea;
pub mod spatial;
pub mod stl;
pub mod tf;
pub mod trig;
pub mod urdf;
pub mod urdf_robot_file;
pub mod workspace;
pub mod wrist;

pub use chain::MAX_DOF;
pub use error::ModelError;
pub use info::{describe, load_robot, preset_ids, resolve_robot_spec};
pub use model::{ModelSource, SerialRobot};
pub use plugin::RobotSerialPlugin;
pub use workspace::WorkspaceFan;
pub use wrist::WristMapError;
