//! The plugin door: registers `mode/path-following`.
//!
//! The mode takes its robot and interpolator from the session
//! ([`ModeContext`](rpar_sdk::mode::ModeContext)): the §5.3.1 reduced-wrist
//! mapping follows [`RobotModel::tool_reach`](rpar_sdk::RobotModel::tool_reach),
//! the curve model and the orientation profile come from the active
//! interpolator. It has no configuration keys; `robot` and `assets` (which
//! once loaded a private robot) are accepted and ignored so older task and
//! session files still open.

use rpar_sdk::registry::ModeKind;
use rpar_sdk::{InteractionMode, ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RparPlugin};

use crate::workflow::{PathFollowMode, Settings};

/// Option keys of older files, accepted without effect.
const IGNORED_KEYS: [&str; 2] = ["robot", "assets"];

/// Registers the `mode/path-following` provider.
#[derive(Clone, Copy, Debug, Default)]
pub struct PathFollowPlugin;

impl RparPlugin for PathFollowPlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        let info = ProviderInfo::builtin(
            "mode/path-following",
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "path following (ch. 5): traced curve, control frames, EE orientations in the inclination range, ruled surface",
        )?;
        registry.register::<ModeKind>(info, |cfg: &ProviderConfig| -> Result<Box<dyn InteractionMode>, ProviderError> {
            let fail = |m: String| ProviderError { id: "mode/path-following".into(), message: m };
            if let Some(key) = cfg.options.keys().find(|k| !IGNORED_KEYS.contains(&k.as_str())) {
                return Err(fail(format!("unknown option {key:?} (the mode has none; its robot and interpolator are the session's)")));
            }
            Ok(Box::new(PathFollowMode::new(Settings::default()).map_err(|e| fail(e.to_string()))?))
        })?;
        Ok(())
    }
}
