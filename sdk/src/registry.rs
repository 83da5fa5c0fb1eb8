//! The provider [`Registry`]: providers register by kind and string id; a
//! session instantiates the active one of each kind from it.

use std::any::Any;
use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{ProviderError, RegistryError};
use crate::interp::Interpolator;
use crate::mode::InteractionMode;
use crate::optimizer::Optimizer;
use crate::plugin::RparPlugin;
use crate::robot::RobotModel;
use crate::tracker::Tracker;

/// The five plugin kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProviderKind {
    /// [`RobotModel`] providers (`robot/…`).
    Robot,
    /// [`Tracker`] providers (`tracker/…`).
    Tracker,
    /// [`InteractionMode`] providers (`mode/…`).
    Mode,
    /// [`Interpolator`] providers (`interp/…`).
    Interpolator,
    /// [`Optimizer`] providers (`optimizer/…`).
    Optimizer,
}

impl ProviderKind {
    /// Every kind, in pipeline order.
    pub const ALL: [ProviderKind; 5] = [
        ProviderKind::Tracker,
        ProviderKind::Mode,
        ProviderKind::Interpolator,
        ProviderKind::Robot,
        ProviderKind::Optimizer,
    ];

    /// The id prefix of this kind (`robot`, `tracker`, `mode`, `interp`, `optimizer`).
    pub fn prefix(self) -> &'static str {
        match self {
            ProviderKind::Robot => "robot",
            ProviderKind::Tracker => "tracker",
            ProviderKind::Mode => "mode",
            ProviderKind::Interpolator => "interp",
            ProviderKind::Optimizer => "optimizer",
        }
    }

    /// The kind whose prefix is `prefix`.
    pub fn from_prefix(prefix: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.prefix() == prefix)
    }
}

impl fmt::Display for ProviderKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.prefix())
    }
}

/// A provider id `kind/name`, e.g. `robot/scorbot-er7`. The name is made of
/// lower-case ASCII letters, digits, `-`, `_` and `.`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct ProviderId {
    kind: ProviderKind,
    text: String,
}

impl ProviderId {
    /// Parses and validates an id.
    ///
    /// ```
    /// use rpar_sdk::{ProviderId, ProviderKind};
    /// let id = ProviderId::parse("optimizer/log-barrier").unwrap();
    /// assert_eq!(id.kind(), ProviderKind::Optimizer);
    /// assert_eq!(id.name(), "log-barrier");
    /// assert!(ProviderId::parse("log-barrier").is_err());
    /// assert!(ProviderId::parse("robots/x").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Self, RegistryError> {
        let invalid = |reason: &str| RegistryError::InvalidId {
            id: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (prefix, name) = text
            .split_once('/')
            .ok_or_else(|| invalid("expected kind/name"))?;
        let kind = ProviderKind::from_prefix(prefix).ok_or_else(|| {
            invalid("kind must be one of robot, tracker, mode, interp, optimizer")
        })?;
        let name_ok = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"-_.".contains(&b));
        if !name_ok {
            return Err(invalid(
                "name must be non-empty lower-case ASCII letters, digits, '-', '_' or '.'",
            ));
        }
        Ok(Self {
            kind,
            text: text.to_owned(),
        })
    }

    /// The kind named by the prefix.
    pub fn kind(&self) -> ProviderKind {
        self.kind
    }

    /// The part after `kind/`.
    pub fn name(&self) -> &str {
        &self.text[self.kind.prefix().len() + 1..]
    }

    /// The whole id.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

impl fmt::Display for ProviderId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl TryFrom<String> for ProviderId {
    type Error = RegistryError;
    fn try_from(s: String) -> Result<Self, RegistryError> {
        Self::parse(&s)
    }
}

impl From<ProviderId> for String {
    fn from(id: ProviderId) -> String {
        id.text
    }
}

/// Where a provider comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Origin {
    /// Compiled into this build, from the named crate.
    Builtin {
        /// Crate name.
        crate_name: String,
    },
    /// Loaded from a dynamic library.
    Dynamic {
        /// The library file.
        path: PathBuf,
    },
    /// Described by a data file (a URDF or `robot.ron` in a robot folder).
    Data {
        /// The file.
        path: PathBuf,
    },
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Builtin { crate_name } => write!(f, "builtin ({crate_name})"),
            Origin::Dynamic { path } => write!(f, "dynamic ({})", path.display()),
            Origin::Data { path } => write!(f, "data ({})", path.display()),
        }
    }
}

/// What `rpar plugins` lists about a provider.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProviderInfo {
    /// Id, `kind/name`.
    pub id: ProviderId,
    /// The provider's version.
    pub version: String,
    /// Where it comes from.
    pub origin: Origin,
    /// One line about what it does.
    pub description: String,
    /// The configuration keys the provider reads (e.g. `path` of a robot
    /// loaded from a file), for `rpar plugins` and for hosts that pick a
    /// provider by what it accepts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub options: Vec<String>,
}

impl ProviderInfo {
    /// Info for a provider compiled into this build.
    pub fn builtin(
        id: &str,
        crate_name: &str,
        version: &str,
        description: &str,
    ) -> Result<Self, RegistryError> {
        Ok(Self {
            id: ProviderId::parse(id)?,
            version: version.to_owned(),
            origin: Origin::Builtin {
                crate_name: crate_name.to_owned(),
            },
            description: description.to_owned(),
            options: Vec::new(),
        })
    }

    /// The same info with the configuration keys the provider reads.
    pub fn with_options(mut self, keys: &[&str]) -> Self {
        self.options = keys.iter().map(|k| (*k).to_owned()).collect();
        self
    }

    /// Whether the provider reads configuration key `key`.
    pub fn reads_option(&self, key: &str) -> bool {
        self.options.iter().any(|k| k == key)
    }
}

/// Options handed to a provider's factory (e.g. `path` of a robot file).
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ProviderConfig {
    /// Key–value options; each provider documents its keys.
    pub options: BTreeMap<String, String>,
}

impl ProviderConfig {
    /// A config with one option set.
    pub fn with(mut self, key: &str, value: &str) -> Self {
        self.options.insert(key.to_owned(), value.to_owned());
        self
    }

    /// An option's value.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.options.get(key).map(String::as_str)
    }
}

/// A plugin kind as a type, tying a [`ProviderKind`] to its trait object.
pub trait Kind: 'static {
    /// The kind.
    const KIND: ProviderKind;
    /// The trait object its factories create.
    type Object: ?Sized + 'static;
}

macro_rules! kind {
    ($(#[$doc:meta])* $name:ident, $kind:expr, $object:ty) => {
        $(#[$doc])*
        pub struct $name;
        impl Kind for $name {
            const KIND: ProviderKind = $kind;
            type Object = $object;
        }
    };
}

kind!(
    /// The robot kind.
    RobotKind, ProviderKind::Robot, dyn RobotModel);
kind!(
    /// The tracker kind.
    TrackerKind, ProviderKind::Tracker, dyn Tracker);
kind!(
    /// The interaction-mode kind.
    ModeKind, ProviderKind::Mode, dyn InteractionMode);
kind!(
    /// The interpolator kind.
    InterpolatorKind, ProviderKind::Interpolator, dyn Interpolator);
kind!(
    /// The optimiser kind.
    OptimizerKind, ProviderKind::Optimizer, dyn Optimizer);

/// A factory creating a provider of kind `K` from its configuration.
pub type Factory<K> = Arc<
    dyn Fn(&ProviderConfig) -> Result<Box<<K as Kind>::Object>, ProviderError> + Send + Sync,
>;

struct Entry {
    info: ProviderInfo,
    /// A `Factory<K>` for the entry's kind.
    factory: Arc<dyn Any + Send + Sync>,
}

/// Every provider known to this process.
///
/// ```
/// use rpar_sdk::prelude::*;
/// use rpar_sdk::registry::InterpolatorKind;
/// use rpar_sdk::{InterpError, ProviderError};
///
/// struct Nowhere;
/// impl Interpolator for Nowhere {
///     fn fit(&self, p: &[Point3<f64>], _: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
///         Err(InterpError::TooFewPoints { scheme: "nowhere", needed: usize::MAX, got: p.len() })
///     }
/// }
///
/// let mut registry = Registry::new();
/// let info = ProviderInfo::builtin("interp/nowhere", "docs", "0.1.0", "fits nothing").unwrap();
/// registry
///     .register::<InterpolatorKind>(info, |_cfg: &ProviderConfig| -> Result<Box<dyn Interpolator>, ProviderError> {
///         Ok(Box::new(Nowhere))
///     })
///     .unwrap();
/// let interp = registry.create::<InterpolatorKind>("interp/nowhere", &ProviderConfig::default()).unwrap();
/// assert!(interp.fit(&[], &FitOptions::default()).is_err());
/// assert_eq!(registry.default_id(ProviderKind::Interpolator).unwrap().as_str(), "interp/nowhere");
/// ```
#[derive(Default)]
pub struct Registry {
    entries: Vec<Entry>,
    defaults: BTreeMap<ProviderKind, ProviderId>,
    load_errors: Vec<RegistryError>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field("providers", &self.entries.iter().map(|e| &e.info.id).collect::<Vec<_>>())
            .field("defaults", &self.defaults)
            .field("load_errors", &self.load_errors)
            .finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers a provider of kind `K`. The id's prefix must match `K`.
    pub fn register<K: Kind>(
        &mut self,
        info: ProviderInfo,
        factory: impl Fn(&ProviderConfig) -> Result<Box<K::Object>, ProviderError>
        + Send
        + Sync
        + 'static,
    ) -> Result<(), RegistryError> {
        if info.id.kind() != K::KIND {
            return Err(RegistryError::InvalidId {
                id: info.id.to_string(),
                reason: format!("registered as a {} provider", K::KIND),
            });
        }
        if let Some(existing) = self.entry(&info.id) {
            return Err(RegistryError::Duplicate {
                id: info.id.to_string(),
                existing_origin: existing.info.origin.to_string(),
            });
        }
        let factory: Factory<K> = Arc::new(factory);
        self.entries.push(Entry {
            info,
            factory: Arc::new(factory),
        });
        Ok(())
    }

    /// Runs a plugin's registration. It is all-or-nothing: if the plugin
    /// fails, none of its providers stay registered.
    /// The plugin's SDK version is checked first ([`crate::plugin::sdk_compatible`]):
    /// a mismatch is an [`RegistryError::SdkMismatch`] and `build` never runs.
    pub fn add_plugin(&mut self, plugin: &dyn RparPlugin) -> Result<(), RegistryError> {
        let plugin_sdk = plugin.sdk_version();
        if let Err(rule) = crate::plugin::sdk_compatible(plugin_sdk, crate::SDK_VERSION) {
            return Err(RegistryError::SdkMismatch {
                plugin: plugin.name().to_owned(),
                plugin_sdk: plugin_sdk.to_owned(),
                host_sdk: crate::SDK_VERSION.to_owned(),
                rule,
            });
        }
        let mark = (self.entries.len(), self.defaults.clone());
        plugin.build(self).inspect_err(|_| {
            self.entries.truncate(mark.0);
            self.defaults = mark.1;
        })
    }

    /// Adds several plugins; a failing one is recorded in
    /// [`load_errors`](Self::load_errors) and the others still load.
    pub fn add_plugins(&mut self, plugins: &[&dyn RparPlugin]) -> &mut Self {
        for p in plugins {
            match self.add_plugin(*p) {
                Ok(()) => {}
                Err(e @ RegistryError::SdkMismatch { .. }) => self.load_errors.push(e),
                Err(e) => self.load_errors.push(RegistryError::Plugin {
                    plugin: p.name().to_owned(),
                    reason: e.to_string(),
                }),
            }
        }
        self
    }

    /// Errors of plugins that failed to load, for the editor's plugin list.
    pub fn load_errors(&self) -> &[RegistryError] {
        &self.load_errors
    }

    /// Records a load error found outside [`add_plugins`](Self::add_plugins)
    /// (e.g. a dynamic library that failed its ABI check).
    pub fn record_load_error(&mut self, error: RegistryError) {
        self.load_errors.push(error);
    }

    /// Every provider of a kind, in registration order.
    pub fn providers(&self, kind: ProviderKind) -> impl Iterator<Item = &ProviderInfo> {
        self.entries
            .iter()
            .map(|e| &e.info)
            .filter(move |i| i.id.kind() == kind)
    }

    /// Info about one provider.
    pub fn info(&self, id: &str) -> Option<&ProviderInfo> {
        self.entries.iter().map(|e| &e.info).find(|i| i.id.as_str() == id)
    }

    /// Makes `id` the default of its kind.
    pub fn set_default(&mut self, id: &str) -> Result<(), RegistryError> {
        let id = ProviderId::parse(id)?;
        if self.entry(&id).is_none() {
            return Err(self.unknown(id.kind(), id.as_str()));
        }
        self.defaults.insert(id.kind(), id);
        Ok(())
    }

    /// The default provider of a kind: the one set with
    /// [`set_default`](Self::set_default), else the first registered.
    pub fn default_id(&self, kind: ProviderKind) -> Option<&ProviderId> {
        self.defaults
            .get(&kind)
            .or_else(|| self.providers(kind).next().map(|i| &i.id))
    }

    /// Creates provider `id` of kind `K`.
    pub fn create<K: Kind>(
        &self,
        id: &str,
        config: &ProviderConfig,
    ) -> Result<Box<K::Object>, RegistryError> {
        let entry = self
            .entries
            .iter()
            .find(|e| e.info.id.as_str() == id && e.info.id.kind() == K::KIND)
            .ok_or_else(|| self.unknown(K::KIND, id))?;
        let factory = entry
            .factory
            .downcast_ref::<Factory<K>>()
            .ok_or_else(|| self.unknown(K::KIND, id))?;
        Ok(factory(config)?)
    }

    /// Instantiates the active provider of every kind: the selected one, or
    /// the kind's default. Kinds with no provider stay empty.
    pub fn instantiate(&self, selection: &Selection) -> Result<ActiveProviders, RegistryError> {
        Ok(ActiveProviders {
            robot: self.activate::<RobotKind>(selection)?.map(Active::shared),
            tracker: self.activate::<TrackerKind>(selection)?,
            mode: self.activate::<ModeKind>(selection)?,
            interpolator: self
                .activate::<InterpolatorKind>(selection)?
                .map(Active::shared),
            optimizer: self.activate::<OptimizerKind>(selection)?.map(Active::shared),
        })
    }

    fn activate<K: Kind>(
        &self,
        selection: &Selection,
    ) -> Result<Option<Active<Box<K::Object>>>, RegistryError> {
        let (id, config) = match selection.get(K::KIND) {
            Some(sel) => (ProviderId::parse(&sel.id)?, sel.config.clone()),
            None => match self.default_id(K::KIND) {
                Some(id) => (id.clone(), ProviderConfig::default()),
                None => return Ok(None),
            },
        };
        if id.kind() != K::KIND {
            return Err(RegistryError::InvalidId {
                id: id.to_string(),
                reason: format!("selected as the {} provider", K::KIND),
            });
        }
        let provider = self.create::<K>(id.as_str(), &config)?;
        Ok(Some(Active { id, provider }))
    }

    fn entry(&self, id: &ProviderId) -> Option<&Entry> {
        self.entries.iter().find(|e| &e.info.id == id)
    }

    fn unknown(&self, kind: ProviderKind, id: &str) -> RegistryError {
        let known: Vec<&str> = self.providers(kind).map(|i| i.id.as_str()).collect();
        RegistryError::Unknown {
            kind,
            id: id.to_owned(),
            known: if known.is_empty() {
                "none".to_owned()
            } else {
                known.join(", ")
            },
        }
    }
}

/// The provider chosen for one kind, with its configuration.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SelectedProvider {
    /// Provider id.
    pub id: String,
    /// Its configuration.
    #[serde(default)]
    pub config: ProviderConfig,
}

/// Which provider a session uses per kind (from a task, profile or the command line).
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Selection {
    /// The chosen provider per kind; kinds not listed use the registry's default.
    pub providers: BTreeMap<ProviderKind, SelectedProvider>,
}

impl Selection {
    /// Selects `id` (of the kind its prefix names) with `config`.
    pub fn select(mut self, id: &str, config: ProviderConfig) -> Result<Self, RegistryError> {
        let kind = ProviderId::parse(id)?.kind();
        self.providers.insert(
            kind,
            SelectedProvider {
                id: id.to_owned(),
                config,
            },
        );
        Ok(self)
    }

    /// The selection for a kind.
    pub fn get(&self, kind: ProviderKind) -> Option<&SelectedProvider> {
        self.providers.get(&kind)
    }
}

/// An instantiated provider and its id.
pub struct Active<P> {
    /// The provider's id.
    pub id: ProviderId,
    /// The provider.
    pub provider: P,
}

impl<T: ?Sized> Active<Box<T>> {
    fn shared(self) -> Active<Arc<T>> {
        Active {
            id: self.id,
            provider: Arc::from(self.provider),
        }
    }
}

/// The active provider of each kind for one session. Robot, interpolator
/// and optimiser are immutable and shared (`Arc`) so background re-planning
/// can use them; tracker and mode hold state and are owned.
#[derive(Default)]
pub struct ActiveProviders {
    /// Active robot model.
    pub robot: Option<Active<Arc<dyn RobotModel>>>,
    /// Active tracker.
    pub tracker: Option<Active<Box<dyn Tracker>>>,
    /// Active interaction mode.
    pub mode: Option<Active<Box<dyn InteractionMode>>>,
    /// Active interpolator.
    pub interpolator: Option<Active<Arc<dyn Interpolator>>>,
    /// Active optimiser.
    pub optimizer: Option<Active<Arc<dyn Optimizer>>>,
}

impl ActiveProviders {
    /// The id of the active provider of a kind.
    pub fn id(&self, kind: ProviderKind) -> Option<&ProviderId> {
        match kind {
            ProviderKind::Robot => self.robot.as_ref().map(|a| &a.id),
            ProviderKind::Tracker => self.tracker.as_ref().map(|a| &a.id),
            ProviderKind::Mode => self.mode.as_ref().map(|a| &a.id),
            ProviderKind::Interpolator => self.interpolator.as_ref().map(|a| &a.id),
            ProviderKind::Optimizer => self.optimizer.as_ref().map(|a| &a.id),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::InterpError;
    use crate::interp::FitOptions;
    use crate::path::GeometricPath;
    use nalgebra::Point3;

    /// An interpolator whose factory fails when its `tag` option is `fail`.
    struct Tagged;
    impl Interpolator for Tagged {
        fn fit(
            &self,
            points: &[Point3<f64>],
            _: &FitOptions,
        ) -> Result<Box<dyn GeometricPath>, InterpError> {
            Err(InterpError::TooFewPoints {
                scheme: "tagged",
                needed: usize::MAX,
                got: points.len(),
            })
        }
    }

    fn register_tagged(r: &mut Registry, id: &str) -> Result<(), RegistryError> {
        let info = ProviderInfo::builtin(id, "tests", "1.2.3", "test interpolator")?;
        r.register::<InterpolatorKind>(info, |cfg: &ProviderConfig| {
            if cfg.get("tag") == Some("fail") {
                return Err(ProviderError {
                    id: "interp/a".into(),
                    message: "asked to fail".into(),
                });
            }
            Ok(Box::new(Tagged) as Box<dyn Interpolator>)
        })
    }

    struct TwoThenBroken;
    impl RparPlugin for TwoThenBroken {
        fn name(&self) -> &str {
            "broken"
        }
        fn build(&self, r: &mut Registry) -> Result<(), RegistryError> {
            register_tagged(r, "interp/b")?;
            register_tagged(r, "interp/c")?;
            r.set_default("interp/c")?;
            register_tagged(r, "interp/a") // duplicate: fails
        }
    }

    #[test]
    fn ids_are_validated() {
        for bad in ["", "robot", "robot/", "robots/x", "robot/Scorbot", "robot/a b"] {
            assert!(ProviderId::parse(bad).is_err(), "{bad:?} accepted");
        }
        let id = ProviderId::parse("robot/scorbot-er7").expect("valid");
        assert_eq!((id.kind(), id.name()), (ProviderKind::Robot, "scorbot-er7"));
        let json = serde_json::to_string(&id).expect("serialise");
        assert_eq!(json, "\"robot/scorbot-er7\"");
        assert!(serde_json::from_str::<ProviderId>("\"nope/x\"").is_err());
    }

    #[test]
    fn registration_rejects_duplicates_and_wrong_kinds() {
        let mut r = Registry::new();
        register_tagged(&mut r, "interp/a").expect("first");
        let err = register_tagged(&mut r, "interp/a").unwrap_err();
        assert!(matches!(err, RegistryError::Duplicate { .. }), "{err}");
        let err = register_tagged(&mut r, "robot/a").unwrap_err();
        assert!(err.to_string().contains("registered as a interp provider"), "{err}");
        assert_eq!(r.providers(ProviderKind::Interpolator).count(), 1);
    }

    #[test]
    fn unknown_ids_list_what_is_known() {
        let mut r = Registry::new();
        let err = r
            .create::<RobotKind>("robot/x", &ProviderConfig::default())
            .err()
            .expect("empty registry");
        assert_eq!(
            err.to_string(),
            "no robot provider \"robot/x\" is registered (known: none)"
        );
        register_tagged(&mut r, "interp/a").expect("register");
        register_tagged(&mut r, "interp/z").expect("register");
        let err = r
            .create::<InterpolatorKind>("interp/q", &ProviderConfig::default())
            .err()
            .expect("unknown");
        assert!(err.to_string().ends_with("(known: interp/a, interp/z)"), "{err}");
        // The right id under the wrong kind is not found either.
        assert!(r.create::<RobotKind>("interp/a", &ProviderConfig::default()).is_err());
    }

    #[test]
    fn a_failing_plugin_leaves_nothing_behind() {
        let mut r = Registry::new();
        register_tagged(&mut r, "interp/a").expect("register");
        r.add_plugins(&[&TwoThenBroken]);
        let ids: Vec<_> = r
            .providers(ProviderKind::Interpolator)
            .map(|i| i.id.to_string())
            .collect();
        assert_eq!(ids, ["interp/a"]);
        assert_eq!(r.default_id(ProviderKind::Interpolator).map(|i| i.as_str()), Some("interp/a"));
        assert_eq!(r.load_errors().len(), 1);
        assert!(r.load_errors()[0].to_string().starts_with("plugin broken failed to register"));
    }

    #[test]
    fn instantiate_uses_selection_then_default_and_leaves_empty_kinds_empty() {
        let mut r = Registry::new();
        register_tagged(&mut r, "interp/a").expect("register");
        register_tagged(&mut r, "interp/b").expect("register");

        let active = r.instantiate(&Selection::default()).expect("defaults");
        assert_eq!(active.id(ProviderKind::Interpolator).map(|i| i.as_str()), Some("interp/a"));
        assert!(active.robot.is_none() && active.tracker.is_none() && active.mode.is_none());
        assert!(active.optimizer.is_none());

        let sel = Selection::default()
            .select("interp/b", ProviderConfig::default().with("tag", "x"))
            .expect("valid id");
        let active = r.instantiate(&sel).expect("selected");
        assert_eq!(active.id(ProviderKind::Interpolator).map(|i| i.as_str()), Some("interp/b"));

        let sel = Selection::default()
            .select("interp/b", ProviderConfig::default().with("tag", "fail"))
            .expect("valid id");
        let err = r.instantiate(&sel).err().expect("factory fails");
        assert_eq!(err.to_string(), "interp/a: asked to fail");

        let sel = Selection::default()
            .select("robot/none", ProviderConfig::default())
            .expect("valid id");
        assert!(matches!(r.instantiate(&sel), Err(RegistryError::Unknown { .. })));
    }

    struct FromTheFuture;
    impl RparPlugin for FromTheFuture {
        fn name(&self) -> &str {
            "future"
        }
        fn sdk_version(&self) -> &str {
            "9.0.0"
        }
        fn build(&self, _: &mut Registry) -> Result<(), RegistryError> {
            panic!("build must not run for an incompatible plugin")
        }
    }

    #[test]
    fn an_incompatible_sdk_is_refused_before_build_runs() {
        let mut r = Registry::new();
        let err = r.add_plugin(&FromTheFuture).unwrap_err();
        assert!(matches!(err, RegistryError::SdkMismatch { .. }), "{err}");
        let text = err.to_string();
        assert!(text.contains("9.0.0") && text.contains(crate::SDK_VERSION), "{text}");
        register_tagged(&mut r, "interp/a").expect("register");
        r.add_plugins(&[&FromTheFuture, &TwoThenBroken]);
        assert_eq!(r.load_errors().len(), 2);
        assert!(matches!(r.load_errors()[0], RegistryError::SdkMismatch { .. }));
    }

    #[test]
    fn set_default_requires_a_registered_provider() {
        let mut r = Registry::new();
        register_tagged(&mut r, "interp/a").expect("register");
        register_tagged(&mut r, "interp/b").expect("register");
        assert!(r.set_default("interp/c").is_err());
        r.set_default("interp/b").expect("known");
        assert_eq!(r.default_id(ProviderKind::Interpolator).map(|i| i.as_str()), Some("interp/b"));
    }
}
