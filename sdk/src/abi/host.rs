//! The host side: finding, checking and loading plugin libraries
//! (feature `host`). Libraries are never unloaded: every object a plugin
//! created may live as long as the process.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::ffi::{Bytes, Descriptor, Header, Object, STATUS_OK, STATUS_PANIC, STATUS_REFUSED, Sink};
use super::interp::RemoteInterpolator;
use super::mode::RemoteMode;
use super::optimizer::RemoteOptimizer;
use super::robot::RemoteRobot;
use super::tracker::RemoteTracker;
use super::wire::{Remote, decode, encode};
use super::{ABI_MAJOR, ABI_MINOR, ENTRY_SYMBOL, MAGIC, ProviderRow, layout_fingerprint};
use crate::error::{ProviderError, RegistryError};
use crate::interp::Interpolator;
use crate::mode::InteractionMode;
use crate::optimizer::Optimizer;
use crate::registry::{InterpolatorKind, ModeKind, OptimizerKind, Origin, ProviderConfig, ProviderId, ProviderInfo, ProviderKind, Registry, RobotKind, TrackerKind};
use crate::robot::RobotModel;
use crate::tracker::Tracker;

/// Why a library was not loaded. Every variant names the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    /// The file could not be opened as a shared library.
    #[error("{path}: not a loadable shared library ({reason})")]
    NotALibrary {
        /// The file.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// The library has no entry symbol: not an rpar plugin.
    #[error("{path}: no `{symbol}` symbol (not an rpar plugin)")]
    MissingSymbol {
        /// The file.
        path: PathBuf,
        /// The symbol looked for.
        symbol: &'static str,
    },
    /// The entry symbol returned no descriptor or a foreign one.
    #[error("{path}: the entry symbol returned {found} instead of an rpar plugin descriptor")]
    BadMagic {
        /// The file.
        path: PathBuf,
        /// What was found.
        found: String,
    },
    /// Built for another ABI version.
    #[error("{path}: plugin ABI {plugin_major}.{plugin_minor}, this host has ABI {host_major}.{host_minor} ({rule})")]
    AbiVersion {
        /// The file.
        path: PathBuf,
        /// The plugin's ABI major.
        plugin_major: u32,
        /// The plugin's ABI minor.
        plugin_minor: u32,
        /// The host's.
        host_major: u32,
        /// The host's.
        host_minor: u32,
        /// Which rule failed.
        rule: &'static str,
    },
    /// The plugin's boundary types have other layouts.
    #[error("{path}: boundary layout {plugin:#018x} (descriptor {plugin_size} bytes), this host has {host:#018x} ({host_size} bytes)")]
    Layout {
        /// The file.
        path: PathBuf,
        /// The plugin's fingerprint.
        plugin: u64,
        /// The host's.
        host: u64,
        /// The plugin's descriptor size.
        plugin_size: u64,
        /// The host's.
        host_size: u64,
    },
    /// Built against an incompatible SDK.
    #[error("{path}: plugin {plugin} was built against rpar-sdk {plugin_sdk}, this host has rpar-sdk {host_sdk} ({rule})")]
    Sdk {
        /// The file.
        path: PathBuf,
        /// The plugin's name.
        plugin: String,
        /// Its SDK version.
        plugin_sdk: String,
        /// The host's.
        host_sdk: String,
        /// Which rule failed.
        rule: &'static str,
    },
    /// The plugin's registration failed or panicked.
    #[error("{path}: plugin {plugin} failed to register: {reason}")]
    Build {
        /// The file.
        path: PathBuf,
        /// The plugin's name.
        plugin: String,
        /// Why.
        reason: String,
    },
    /// A provider id is already registered (nothing of the library was registered).
    #[error("{path}: provider {id} is already registered (from {existing}); nothing of this library was loaded")]
    Duplicate {
        /// The file.
        path: PathBuf,
        /// The id.
        id: String,
        /// Where the registered one comes from.
        existing: String,
    },
    /// A provider id of the table is invalid.
    #[error("{path}: {reason}")]
    InvalidProvider {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl LoadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            LoadError::NotALibrary { path, .. }
            | LoadError::MissingSymbol { path, .. }
            | LoadError::BadMagic { path, .. }
            | LoadError::AbiVersion { path, .. }
            | LoadError::Layout { path, .. }
            | LoadError::Sdk { path, .. }
            | LoadError::Build { path, .. }
            | LoadError::Duplicate { path, .. }
            | LoadError::InvalidProvider { path, .. } => path,
        }
    }
}

/// What a loaded library brought.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The file.
    pub path: PathBuf,
    /// The plugin's name.
    pub plugin: String,
    /// The plugin's version.
    pub version: String,
    /// Its providers' ids.
    pub providers: Vec<String>,
    /// Time from opening the file to the last provider registered.
    pub load_time: Duration,
}

/// Every library ever opened: kept, never closed.
static LIBRARIES: Mutex<Vec<&'static libloading::Library>> = Mutex::new(Vec::new());

fn keep(library: libloading::Library) -> &'static libloading::Library {
    let kept: &'static libloading::Library = Box::leak(Box::new(library));
    LIBRARIES.lock().unwrap_or_else(|e| e.into_inner()).push(kept);
    kept
}

/// Reads a UTF-8 descriptor string.
///
/// # Safety
/// `bytes` must be valid for the process' lifetime (static data of a loaded library).
unsafe fn text(bytes: Bytes) -> String {
    // SAFETY: by the function's contract.
    String::from_utf8_lossy(unsafe { bytes.as_slice() }).into_owned()
}

/// Opens `path`, checks its descriptor and registers its providers with
/// [`Origin::Dynamic`]. All or nothing: on any error nothing of the library
/// is registered (it may stay mapped: its constructors may have run).
pub fn load_plugin(registry: &mut Registry, path: &Path) -> Result<Loaded, LoadError> {
    let start = Instant::now();
    let path = path.to_owned();
    // SAFETY: opening a library runs its initialisers; plugins are loaded
    // only from the files and folders a user configured.
    let opened = unsafe { libloading::Library::new(&path) }.map_err(|e| LoadError::NotALibrary { path: path.clone(), reason: e.to_string() })?;
    // Never closed, even when refused: its initialisers (and, past `entry`,
    // its registration) may have started threads or handed out pointers.
    let library: &'static libloading::Library = keep(opened);
    // SAFETY: the symbol's type is the ABI's entry signature; a library that
    // exports the name with another type is not an rpar plugin, and the
    // header is checked before anything else of the descriptor is read.
    let entry = unsafe { library.get::<extern "C" fn() -> *const Descriptor>(ENTRY_SYMBOL.as_bytes()) }
        .map(|s| *s)
        .map_err(|_| LoadError::MissingSymbol { path: path.clone(), symbol: ENTRY_SYMBOL })?;
    let descriptor = entry();
    if descriptor.is_null() {
        return Err(LoadError::BadMagic { path, found: "a null pointer".into() });
    }
    // SAFETY: the magic is the descriptor's first field; read on its own first.
    let magic: [u8; 8] = unsafe { std::ptr::read_unaligned(descriptor as *const [u8; 8]) };
    if magic != MAGIC {
        return Err(LoadError::BadMagic { path, found: format!("magic {:?}", String::from_utf8_lossy(&magic)) });
    }
    // SAFETY: the header is the descriptor's first field and its layout is fixed.
    let header: Header = unsafe { std::ptr::read_unaligned(descriptor as *const Header) };
    check_header(&path, &header)?;
    if !(descriptor as usize).is_multiple_of(std::mem::align_of::<Descriptor>()) {
        return Err(LoadError::BadMagic { path, found: "a misaligned descriptor".into() });
    }
    // SAFETY: the header vouches for the descriptor's layout, the pointer is
    // aligned; it is static data of a library that is never unloaded.
    let descriptor: &'static Descriptor = unsafe { &*descriptor };
    // SAFETY: descriptor strings are static data of the library.
    let (sdk, name, version) = unsafe { (text(descriptor.sdk_version), text(descriptor.name), text(descriptor.version)) };
    crate::plugin::sdk_compatible(&sdk, crate::SDK_VERSION).map_err(|rule| LoadError::Sdk {
        path: path.clone(),
        plugin: name.clone(),
        plugin_sdk: sdk.clone(),
        host_sdk: crate::SDK_VERSION.to_owned(),
        rule,
    })?;
    let rows = build(descriptor).map_err(|reason| LoadError::Build { path: path.clone(), plugin: name.clone(), reason })?;
    let mut infos = Vec::with_capacity(rows.len());
    for row in rows {
        let id = ProviderId::parse(&row.id).map_err(|e| LoadError::InvalidProvider { path: path.clone(), reason: e.to_string() })?;
        if let Some(existing) = registry.info(id.as_str()) {
            return Err(LoadError::Duplicate { path, id: row.id, existing: existing.origin.to_string() });
        }
        infos.push(ProviderInfo {
            id,
            version: row.version,
            origin: Origin::Dynamic { path: path.clone() },
            description: row.description,
            options: row.options,
        });
    }
    if let Some(dup) = infos.iter().enumerate().find(|(k, i)| infos[..*k].iter().any(|j| j.id == i.id)) {
        return Err(LoadError::InvalidProvider { path, reason: format!("provider {} is listed twice", dup.1.id) });
    }
    let providers = infos.iter().map(|i| i.id.to_string()).collect();
    for info in infos {
        register(registry, descriptor, info).map_err(|e| LoadError::InvalidProvider { path: path.clone(), reason: e.to_string() })?;
    }
    Ok(Loaded { path, plugin: name, version, providers, load_time: start.elapsed() })
}

fn check_header(path: &Path, h: &Header) -> Result<(), LoadError> {
    let abi = |rule| LoadError::AbiVersion {
        path: path.to_owned(),
        plugin_major: h.abi_major,
        plugin_minor: h.abi_minor,
        host_major: ABI_MAJOR,
        host_minor: ABI_MINOR,
        rule,
    };
    if h.abi_major != ABI_MAJOR {
        return Err(abi("major versions differ"));
    }
    if h.abi_minor > ABI_MINOR {
        return Err(abi("the plugin needs a newer minor version"));
    }
    let host_size = std::mem::size_of::<Descriptor>() as u64;
    if h.layout != layout_fingerprint() || h.descriptor_size != host_size {
        return Err(LoadError::Layout { path: path.to_owned(), plugin: h.layout, host: layout_fingerprint(), plugin_size: h.descriptor_size, host_size });
    }
    Ok(())
}

fn build(descriptor: &'static Descriptor) -> Result<Vec<ProviderRow>, String> {
    let mut out = Vec::new();
    // SAFETY: the descriptor passed its checks; `out` outlives the call.
    let status = unsafe { (descriptor.build)(Sink::to_vec(&mut out)) };
    match status {
        STATUS_OK => decode::<Result<Vec<ProviderRow>, String>>(&out)?,
        STATUS_PANIC => Err(format!("panicked: {}", String::from_utf8_lossy(&out))),
        _ => Err(String::from_utf8_lossy(&out).into_owned()),
    }
}

/// Creates one provider object of a loaded library.
fn create(descriptor: &'static Descriptor, id: &str, config: &ProviderConfig) -> Result<Remote, ProviderError> {
    let refused = |message: String| ProviderError { id: id.to_owned(), message };
    let config = encode(config).map_err(refused)?;
    let (mut out, mut object) = (Vec::new(), Object::empty());
    // SAFETY: the descriptor passed its checks; the arguments outlive the call.
    let status = unsafe { (descriptor.create)(Bytes::of(id.as_bytes()), Bytes::of(&config), Sink::to_vec(&mut out), &mut object) };
    let message = String::from_utf8_lossy(&out).into_owned();
    match status {
        // SAFETY: a successful create gives the new object away.
        STATUS_OK if !object.is_empty() => Ok(unsafe { Remote::owned(object, Arc::from(id)) }),
        STATUS_OK => Err(refused("the plugin returned no object".into())),
        STATUS_PANIC => Err(refused(format!("the plugin panicked: {message}"))),
        STATUS_REFUSED => Err(refused(message)),
        _ => Err(refused(format!("the plugin could not read the request: {message}"))),
    }
}

fn register(registry: &mut Registry, descriptor: &'static Descriptor, info: ProviderInfo) -> Result<(), RegistryError> {
    let id = info.id.to_string();
    let fault = |id: &str, f: crate::PluginFault| ProviderError { id: id.to_owned(), message: f.to_string() };
    match info.id.kind() {
        ProviderKind::Robot => registry.register::<RobotKind>(info, move |c: &ProviderConfig| {
            let robot = RemoteRobot::connect(create(descriptor, &id, c)?).map_err(|f| fault(&id, f))?;
            Ok(Box::new(robot) as Box<dyn RobotModel>)
        }),
        ProviderKind::Interpolator => registry.register::<InterpolatorKind>(info, move |c: &ProviderConfig| {
            Ok(Box::new(RemoteInterpolator::new(create(descriptor, &id, c)?)) as Box<dyn Interpolator>)
        }),
        ProviderKind::Optimizer => registry.register::<OptimizerKind>(info, move |c: &ProviderConfig| {
            Ok(Box::new(RemoteOptimizer::new(create(descriptor, &id, c)?)) as Box<dyn Optimizer>)
        }),
        ProviderKind::Tracker => registry.register::<TrackerKind>(info, move |c: &ProviderConfig| {
            Ok(Box::new(RemoteTracker::new(create(descriptor, &id, c)?)) as Box<dyn Tracker>)
        }),
        ProviderKind::Mode => registry.register::<ModeKind>(info, move |c: &ProviderConfig| {
            Ok(Box::new(RemoteMode::new(create(descriptor, &id, c)?)) as Box<dyn InteractionMode>)
        }),
    }
}

/// The environment variable listing plugin folders (`:`-separated).
pub const PLUGIN_PATH_VAR: &str = "RPAR_PLUGIN_PATH";

/// The user's plugin folder: `$XDG_DATA_HOME/rpar/plugins`, else
/// `~/.local/share/rpar/plugins`.
pub fn user_plugin_dir() -> Option<PathBuf> {
    let data = std::env::var_os("XDG_DATA_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").filter(|v| !v.is_empty()).map(|h| PathBuf::from(h).join(".local/share")))?;
    Some(data.join("rpar/plugins"))
}

/// The plugin folders: those of [`PLUGIN_PATH_VAR`], then [`user_plugin_dir`].
pub fn plugin_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os(PLUGIN_PATH_VAR).map(|v| std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect()).unwrap_or_default();
    dirs.extend(user_plugin_dir());
    dirs
}

/// The plugin libraries in `dirs`: files ending in the platform's library
/// extension (`.so`), sorted by name per folder; missing folders are skipped.
pub fn plugin_files(dirs: &[PathBuf]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else { continue };
        let mut found: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == std::env::consts::DLL_EXTENSION))
            .collect();
        found.sort();
        files.extend(found);
    }
    files
}

/// Loads every file of `explicit` and every library of [`plugin_dirs`]; a
/// failing library is recorded in the registry's load errors (naming the
/// file) and the others still load. Returns what was loaded.
pub fn load_plugins(registry: &mut Registry, explicit: &[PathBuf]) -> Vec<Loaded> {
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut loaded = Vec::new();
    for path in explicit.iter().cloned().chain(plugin_files(&plugin_dirs())) {
        let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        match load_plugin(registry, &path) {
            Ok(l) => loaded.push(l),
            Err(e) => registry.record_load_error(RegistryError::Load { file: e.path().to_owned(), reason: e.to_string() }),
        }
    }
    loaded
}
