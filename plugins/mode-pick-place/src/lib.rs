//! # rpar-mode-pick-place
//!
//! The `mode/pick-and-place` provider (thesis ch. 4, Fig. 4.1):
//!
//! * the collision-free volume (eq. 4.1, [`Cfv`]) is the mode toolkit's;
//! * [`cylinder`]: the bounding-cylinder swept model BC(o, z, r, h)
//!   (eq. 4.2–4.3), checked by characteristic points;
//! * self-collision with the (dof+1)² collision matrix (§4.4.3.1),
//!   robot-vs-obstacle checks, the IK branch and the merged issues come from
//!   the mode toolkit (`rpar-mode-kit`), which path following shares;
//! * [`section`]: the task-file section (mm/deg at the edge);
//! * [`mode`]: [`PickPlaceMode`], the workflow state machine with
//!   nearest-point selection (eq. 4.4), undo/redo and the path checks.
//!
//! The mode never draws: it returns an [`Overlay`](rpar_sdk::Overlay).
//!
//! ```
//! use rpar_mode_pick_place::PickPlacePlugin;
//! use rpar_sdk::prelude::*;
//! use rpar_sdk::registry::ModeKind;
//!
//! let mut registry = Registry::new();
//! registry.add_plugin(&PickPlacePlugin).unwrap();
//! let mode = registry.create::<ModeKind>("mode/pick-and-place", &ProviderConfig::default()).unwrap();
//! assert_eq!(mode.steps()[0].id, "set-start-goal");
//! ```

pub mod cylinder;
pub mod mode;
pub mod section;

pub use rpar_mode_kit::{Cfv, CfvError};
pub use cylinder::BoundingCylinder;
pub use mode::{PickPlaceMode, Selection, tool_down_pose};
pub use section::PickPlaceSection;

use rpar_sdk::registry::ModeKind;
use rpar_sdk::{InteractionMode, ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RparPlugin};

/// The plugin door: registers `mode/pick-and-place`. Config key
/// `allow_modification` (`true`/`false`, default true) locks modification
/// for study condition 1 (§6.6).
#[derive(Clone, Copy, Debug, Default)]
pub struct PickPlacePlugin;

impl RparPlugin for PickPlacePlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        const ID: &str = "mode/pick-and-place";
        let info = ProviderInfo::builtin(
            ID,
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "pick-and-place (ch. 4): CFV, control points, bounding-cylinder and collision checks",
        )?
        .with_options(&["allow_modification"]);
        registry.register::<ModeKind>(info, |cfg: &ProviderConfig| -> Result<Box<dyn InteractionMode>, ProviderError> {
            let mut m = PickPlaceMode::new();
            match cfg.get("allow_modification") {
                None | Some("true") => {}
                Some("false") => m.set_operations(section::Operations { modify: false, undo: true }),
                Some(v) => {
                    return Err(ProviderError { id: ID.into(), message: format!("allow_modification must be true or false, got {v:?}") });
                }
            }
            Ok(Box::new(m))
        })?;
        Ok(())
    }
}
