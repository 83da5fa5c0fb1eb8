//! The plugin side: what [`export_plugin!`](crate::export_plugin) expands to.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::OnceLock;

use super::ffi::{Bytes, Descriptor, Object, STATUS_OK, STATUS_PANIC, STATUS_REFUSED, STATUS_WIRE, Sink, Status};
use super::interp::InterpServer;
use super::mode::ModeServer;
use super::optimizer::OptimizerServer;
use super::robot::RobotServer;
use super::tracker::TrackerServer;
use super::wire::{contained_message, decode, encode, own, own_mut};
use super::{ProviderRow, header};
use crate::plugin::RparPlugin;
use crate::registry::{InterpolatorKind, ModeKind, OptimizerKind, ProviderConfig, ProviderId, ProviderKind, Registry, RobotKind, TrackerKind};

/// A plugin as its library exports it: the plugin, its registry (filled by
/// `build`) and the descriptor the entry symbol returns.
pub struct Exported {
    plugin: Box<dyn RparPlugin + Send + Sync>,
    registry: OnceLock<Result<Registry, String>>,
    name: String,
    version: String,
    descriptor: OnceLock<Descriptor>,
}

/// The signature of a descriptor's `build`.
pub type BuildFn = unsafe extern "C" fn(reply: Sink) -> Status;
/// The signature of a descriptor's `create`.
pub type CreateFn = unsafe extern "C" fn(id: Bytes, config: Bytes, reply: Sink, object: *mut Object) -> Status;

impl Exported {
    /// Wraps a plugin whose crate has version `version`.
    pub fn new(plugin: Box<dyn RparPlugin + Send + Sync>, version: &str) -> Self {
        let name = plugin.name().to_owned();
        Self { plugin, registry: OnceLock::new(), name, version: version.to_owned(), descriptor: OnceLock::new() }
    }

    /// The descriptor, with the library's `build` and `create` shims.
    pub fn descriptor(&'static self, build: BuildFn, create: CreateFn) -> *const Descriptor {
        self.descriptor.get_or_init(|| Descriptor {
            header: header(),
            sdk_version: Bytes::of(self.plugin.sdk_version().as_bytes()),
            name: Bytes::of(self.name.as_bytes()),
            version: Bytes::of(self.version.as_bytes()),
            build,
            create,
        })
    }

    fn registry(&self) -> &Result<Registry, String> {
        self.registry.get_or_init(|| {
            let mut registry = Registry::new();
            self.plugin.build(&mut registry).map(|()| registry).map_err(|e| e.to_string())
        })
    }

    /// Runs the plugin's registration and writes its provider table.
    pub fn build(&self, reply: Sink) -> Status {
        let run = || -> Result<Vec<u8>, String> {
            let registry = self.registry().as_ref().map_err(Clone::clone);
            let rows: Result<Vec<ProviderRow>, String> = registry.map(|r| {
                ProviderKind::ALL
                    .into_iter()
                    .flat_map(|k| r.providers(k))
                    .map(|info| ProviderRow { id: info.id.to_string(), version: info.version.clone(), description: info.description.clone(), options: info.options.clone() })
                    .collect()
            });
            encode(&rows)
        };
        finish(catch_unwind(AssertUnwindSafe(run)), &reply, |bytes| {
            reply.put(&bytes);
            STATUS_OK
        })
    }

    /// Creates one provider.
    ///
    /// # Safety
    /// `id` and `config` must be valid for the call, `object` a writable placeholder.
    pub unsafe fn create(&self, id: Bytes, config: Bytes, reply: Sink, object: *mut Object) -> Status {
        let run = || -> Result<Result<Object, String>, String> {
            // SAFETY: the host passes bytes valid for the call.
            let (id, config) = unsafe { (id.as_slice(), config.as_slice()) };
            let id = std::str::from_utf8(id).map_err(|e| format!("provider id is not UTF-8: {e}"))?;
            let config: ProviderConfig = decode(config)?;
            let registry = match self.registry() {
                Ok(r) => r,
                Err(e) => return Ok(Err(format!("the plugin's registration failed: {e}"))),
            };
            let kind = ProviderId::parse(id).map_err(|e| e.to_string())?.kind();
            let made = match kind {
                ProviderKind::Robot => registry.create::<RobotKind>(id, &config).map(own::<RobotServer>),
                ProviderKind::Interpolator => registry.create::<InterpolatorKind>(id, &config).map(own::<InterpServer>),
                ProviderKind::Optimizer => registry.create::<OptimizerKind>(id, &config).map(own::<OptimizerServer>),
                ProviderKind::Tracker => registry.create::<TrackerKind>(id, &config).map(own_mut::<TrackerServer>),
                ProviderKind::Mode => registry.create::<ModeKind>(id, &config).map(own_mut::<ModeServer>),
            };
            Ok(made.map_err(|e| e.to_string()))
        };
        finish(catch_unwind(AssertUnwindSafe(run)), &reply, |made| match made {
            Ok(o) => {
                // SAFETY: `object` is the host's placeholder.
                unsafe { *object = o };
                STATUS_OK
            }
            Err(message) => {
                reply.put(message.as_bytes());
                STATUS_REFUSED
            }
        })
    }
}

fn finish<T>(outcome: std::thread::Result<Result<T, String>>, reply: &Sink, ok: impl FnOnce(T) -> Status) -> Status {
    match outcome {
        Ok(Ok(value)) => ok(value),
        Ok(Err(message)) => {
            reply.put(message.as_bytes());
            STATUS_WIRE
        }
        Err(payload) => {
            reply.put(contained_message(payload).as_bytes());
            STATUS_PANIC
        }
    }
}

/// Exports a plugin from a `cdylib` crate: the one line a plugin author
/// writes. The argument is an expression of a type implementing
/// [`RparPlugin`](crate::RparPlugin) + `Send + Sync`.
///
/// ```ignore
/// struct MyPlugin;
/// impl rpar_sdk::RparPlugin for MyPlugin { /* name, build */ }
/// rpar_sdk::export_plugin!(MyPlugin);
/// ```
#[macro_export]
macro_rules! export_plugin {
    ($plugin:expr) => {
        static __RPAR_EXPORTED: ::std::sync::OnceLock<$crate::abi::export::Exported> = ::std::sync::OnceLock::new();

        fn __rpar_exported() -> &'static $crate::abi::export::Exported {
            __RPAR_EXPORTED.get_or_init(|| $crate::abi::export::Exported::new(::std::boxed::Box::new($plugin), env!("CARGO_PKG_VERSION")))
        }

        unsafe extern "C" fn __rpar_build(reply: $crate::abi::ffi::Sink) -> $crate::abi::ffi::Status {
            __rpar_exported().build(reply)
        }

        unsafe extern "C" fn __rpar_create(
            id: $crate::abi::ffi::Bytes,
            config: $crate::abi::ffi::Bytes,
            reply: $crate::abi::ffi::Sink,
            object: *mut $crate::abi::ffi::Object,
        ) -> $crate::abi::ffi::Status {
            // SAFETY: the host calls `create` with the descriptor's contract.
            unsafe { __rpar_exported().create(id, config, reply, object) }
        }

        /// The plugin's entry symbol (see `rpar_sdk::abi`).
        #[unsafe(no_mangle)]
        pub extern "C" fn rpar_plugin_entry() -> *const $crate::abi::ffi::Descriptor {
            // Nothing may unwind out of the entry symbol.
            ::std::panic::catch_unwind(|| __rpar_exported().descriptor(__rpar_build, __rpar_create)).unwrap_or(::std::ptr::null())
        }
    };
}
