//! The door every plugin crate opens: one [`RparPlugin`] that registers its providers.

use crate::error::RegistryError;
use crate::registry::Registry;

/// A plugin: a named bundle of providers, registered in one call.
///
/// Each plugin crate exposes one `XxxPlugin` implementing this trait (the
/// editor wraps it for Bevy); a plugin never needs to know about the editor.
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::registry::InterpolatorKind;
/// use rpar_sdk::{InterpError, RegistryError};
///
/// struct NothingPlugin;
/// impl RparPlugin for NothingPlugin {
///     fn name(&self) -> &str { "nothing" }
///     fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
///         let _ = registry; // register providers here
///         Ok(())
///     }
/// }
/// let mut registry = Registry::new();
/// registry.add_plugin(&NothingPlugin).unwrap();
/// ```
pub trait RparPlugin {
    /// The plugin's name, for `rpar plugins` and error messages.
    fn name(&self) -> &str;
    /// The version of `rpar-sdk` the plugin was compiled against. The
    /// default is that crate's [`SDK_VERSION`](crate::SDK_VERSION) as seen
    /// when the plugin was built; do not override it. A host checks it with
    /// [`sdk_compatible`] before calling [`build`](Self::build).
    fn sdk_version(&self) -> &str {
        crate::SDK_VERSION
    }
    /// Registers the plugin's providers. On error nothing of this plugin stays registered.
    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError>;
}

/// Whether a plugin built against `plugin_sdk` may run in a host built
/// against `host_sdk` (semantic versioning: before 1.0 the minor version is
/// the breaking one, from 1.0 the major; a plugin may not need a newer minor
/// than the host has). `Err` names the rule that failed.
///
/// ```
/// use rpar_sdk::plugin::sdk_compatible;
/// assert!(sdk_compatible("0.1.3", "0.1.0").is_ok());
/// assert!(sdk_compatible("0.2.0", "0.1.0").is_err());
/// assert!(sdk_compatible("1.2.0", "1.4.1").is_ok());
/// assert!(sdk_compatible("1.5.0", "1.4.1").is_err());
/// assert!(sdk_compatible("2.0.0", "1.4.1").is_err());
/// assert!(sdk_compatible("one", "1.4.1").is_err());
/// ```
pub fn sdk_compatible(plugin_sdk: &str, host_sdk: &str) -> Result<(), &'static str> {
    fn parse(v: &str) -> Option<(u64, u64, u64)> {
        let core = v.split(['-', '+']).next()?;
        let mut it = core.split('.').map(|x| x.parse::<u64>().ok());
        let out = (it.next()??, it.next()??, it.next()??);
        it.next().is_none().then_some(out)
    }
    let (Some(p), Some(h)) = (parse(plugin_sdk), parse(host_sdk)) else {
        return Err("not a MAJOR.MINOR.PATCH version");
    };
    if p.0 != h.0 {
        return Err("major versions differ");
    }
    if p.0 == 0 && p.1 != h.1 {
        return Err("before 1.0 the minor versions must match");
    }
    if p.1 > h.1 {
        return Err("the plugin needs a newer minor version");
    }
    Ok(())
}
