//! The Bevy door to the provider registry: resources holding the registry
//! and the session's active providers.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use bevy::prelude::*;
use rpar_sdk::{
    ActiveProviders, InteractionMode, Interpolator, Optimizer, ProviderId, ProviderKind, Registry,
    RegistryError, RobotModel, Selection, Tracker,
};

/// The registry every provider of this process is registered in.
#[derive(Resource, Clone)]
pub struct ProviderRegistry(pub Arc<Registry>);

/// The session's active providers. Robot, interpolator and optimiser are
/// immutable and shared; trackers and modes hold state and are `Send` but
/// not `Sync`, hence their mutexes.
#[derive(Resource, Default)]
pub struct Providers {
    /// The id of the active provider of each kind that has one.
    pub ids: BTreeMap<ProviderKind, ProviderId>,
    /// Active robot model.
    pub robot: Option<Arc<dyn RobotModel>>,
    /// Active interpolator.
    pub interpolator: Option<Arc<dyn Interpolator>>,
    /// Active optimiser.
    pub optimizer: Option<Arc<dyn Optimizer>>,
    /// Active tracker (shared with the background polling thread).
    pub tracker: Option<Arc<Mutex<Box<dyn Tracker>>>>,
    /// Active interaction mode.
    pub mode: Option<Mutex<Box<dyn InteractionMode>>>,
    /// Why instantiation failed, if it did (shown in the plugin panel).
    pub error: Option<RegistryError>,
}

impl Providers {
    /// Takes over an instantiated set.
    pub fn from_active(active: ActiveProviders) -> Self {
        let ids = ProviderKind::ALL
            .into_iter()
            .filter_map(|k| active.id(k).map(|id| (k, id.clone())))
            .collect();
        Self {
            ids,
            robot: active.robot.map(|a| a.provider),
            interpolator: active.interpolator.map(|a| a.provider),
            optimizer: active.optimizer.map(|a| a.provider),
            tracker: active.tracker.map(|a| Arc::new(Mutex::new(a.provider))),
            mode: active.mode.map(|a| Mutex::new(a.provider)),
            error: None,
        }
    }

    /// The id of the active provider of a kind.
    pub fn id(&self, kind: ProviderKind) -> Option<&ProviderId> {
        self.ids.get(&kind)
    }

    /// The active robot model, if any.
    pub fn robot(&self) -> Option<Arc<dyn RobotModel>> {
        self.robot.clone()
    }
}

/// The selection the session's providers were instantiated from (e.g. the
/// tracker's options, which a new cell file starts from).
#[derive(Resource, Clone, Debug, Default)]
pub struct SessionSelection(pub Selection);

/// Inserts [`ProviderRegistry`] and [`Providers`], instantiating the selected
/// (or default) provider of every kind. A failing provider is reported in
/// [`Providers::error`], not a panic: the editor still opens.
pub struct ProvidersPlugin {
    /// The registry.
    pub registry: Arc<Registry>,
    /// Which providers to activate.
    pub selection: Selection,
}

impl Plugin for ProvidersPlugin {
    fn build(&self, app: &mut App) {
        let providers = match self.registry.instantiate(&self.selection) {
            Ok(active) => Providers::from_active(active),
            Err(e) => {
                error!("could not activate providers: {e}");
                Providers {
                    error: Some(e),
                    ..default()
                }
            }
        };
        app.insert_resource(ProviderRegistry(self.registry.clone()))
            .insert_resource(SessionSelection(self.selection.clone()))
            .insert_resource(providers);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rpar_sdk::prelude::*;
    use rpar_sdk::registry::InterpolatorKind;
    use rpar_sdk::{InterpError, ProviderError};

    struct Straight;
    impl Interpolator for Straight {
        fn fit(
            &self,
            p: &[Point3<f64>],
            _: &FitOptions,
        ) -> Result<Box<dyn GeometricPath>, InterpError> {
            Err(InterpError::TooFewPoints {
                scheme: "straight",
                needed: 2,
                got: p.len(),
            })
        }
    }

    fn registry_with_interpolator() -> Arc<Registry> {
        let mut r = crate::builtins::builtin_registry(&crate::assets::assets_root());
        let info = ProviderInfo::builtin("interp/test-straight", "tests", "0.0.1", "test")
            .expect("valid id");
        r.register::<InterpolatorKind>(info, |_: &ProviderConfig| {
            Ok(Box::new(Straight) as Box<dyn Interpolator>)
        })
        .expect("register");
        Arc::new(r)
    }

    fn headless_app(registry: Arc<Registry>, selection: Selection) -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(ProvidersPlugin {
                registry,
                selection,
            });
        app.update();
        app
    }

    #[test]
    fn headless_app_has_the_registry_and_the_active_providers() {
        let registry = registry_with_interpolator();
        let selection = Selection::default()
            .select("interp/test-straight", ProviderConfig::default())
            .expect("valid id");
        let app = headless_app(registry.clone(), selection);
        let world = app.world();
        let held = &world.resource::<ProviderRegistry>().0;
        assert!(Arc::ptr_eq(held, &registry));
        let providers = world.resource::<Providers>();
        assert!(providers.error.is_none());
        assert_eq!(
            providers.id(ProviderKind::Interpolator).map(|i| i.as_str()),
            Some("interp/test-straight")
        );
        let interp = providers.interpolator.as_ref().expect("active");
        assert!(interp.fit(&[], &FitOptions::default()).is_err());
        // Kinds not selected get the registry's default, empty kinds stay empty.
        assert_eq!(providers.id(ProviderKind::Robot), registry.default_id(ProviderKind::Robot));
        assert_eq!(providers.tracker.is_some(), registry.default_id(ProviderKind::Tracker).is_some());
        #[cfg(feature = "robot-serial")]
        {
            let robot = providers.robot().expect("the Scorbot preset is the default robot");
            assert_eq!(robot.dof(), 5);
        }
    }

    #[test]
    fn a_bad_selection_is_reported_not_a_panic() {
        let selection = Selection::default()
            .select("robot/does-not-exist", ProviderConfig::default())
            .expect("valid id");
        let app = headless_app(registry_with_interpolator(), selection);
        let providers = app.world().resource::<Providers>();
        let err = providers.error.as_ref().expect("error recorded");
        assert!(err.to_string().contains("robot/does-not-exist"), "{err}");
        assert!(providers.interpolator.is_none() && providers.ids.is_empty());
    }

    #[test]
    fn factory_errors_surface_with_the_provider_id() {
        let mut r = Registry::new();
        let info = ProviderInfo::builtin("interp/broken", "tests", "0.0.1", "fails").expect("id");
        r.register::<InterpolatorKind>(info, |_: &ProviderConfig| {
            Err(ProviderError {
                id: "interp/broken".into(),
                message: "missing file assets/x.ron".into(),
            })
        })
        .expect("register");
        let app = headless_app(Arc::new(r), Selection::default());
        let err = app.world().resource::<Providers>().error.clone().expect("error");
        assert_eq!(err.to_string(), "interp/broken: missing file assets/x.ron");
    }
}
