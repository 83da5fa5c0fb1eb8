//! The plugin ABI: how a provider compiled into a separate `cdylib` is
//! loaded by an installed `rpar` (decision 0012).
//!
//! Rust trait objects have no stable layout, so nothing of them crosses.
//! A library exports one `extern "C"` symbol, [`ENTRY_SYMBOL`], returning a
//! `#[repr(C)]` [`Descriptor`](ffi::Descriptor): a fixed [`Header`](ffi::Header)
//! (magic, ABI version, descriptor size, [`layout_fingerprint`]), the SDK
//! version, and two functions: `build` (the plugin's provider table) and
//! `create` (one provider from its configuration). Every provider is an
//! [`Object`](ffi::Object) — a pointer and a `call` function taking a
//! request encoded in the [`wire`] format — wrapped on the host side into a
//! proxy (`RemoteRobot`, `RemoteOptimizer`, …) that implements the same SDK
//! trait as a built-in, so hosts cannot tell the difference.
//!
//! A plugin author writes ordinary Rust against the SDK traits and one
//! [`export_plugin!`](crate::export_plugin) line; the generated shims catch
//! every panic, so a failing plugin becomes a typed error
//! ([`PluginFault`](crate::PluginFault)), never undefined behaviour.

pub mod export;
pub mod ffi;
#[cfg(feature = "host")]
pub mod host;
pub mod interp;
pub mod mode;
pub mod optimizer;
pub mod path;
pub mod robot;
pub mod tracker;
pub mod wire;

use std::mem::{align_of, offset_of, size_of};

use ffi::{Bytes, Descriptor, Header, Object, Sink};

/// The first bytes of every descriptor.
pub const MAGIC: [u8; 8] = *b"RPARPLUG";
/// ABI major version: changes when the descriptor, the object calls or the
/// wire format change incompatibly.
pub const ABI_MAJOR: u32 = 1;
/// ABI minor version: additive changes (new requests a host only sends to
/// plugins that have them).
pub const ABI_MINOR: u32 = 0;
/// The symbol every plugin library exports: `extern "C" fn() -> *const Descriptor`.
pub const ENTRY_SYMBOL: &str = "rpar_plugin_entry";
/// The wire format's revision (`postcard` 1 encoding of the SDK's request
/// and reply types); part of the fingerprint.
pub const WIRE_REVISION: u64 = 6;

/// A hash of the layout of every `#[repr(C)]` type that crosses the
/// boundary (sizes, alignments, field offsets) and of the wire revision: a
/// plugin compiled against other layouts is refused before any of its
/// functions is called.
pub const fn layout_fingerprint() -> u64 {
    let parts: [u64; 24] = [
        size_of::<Bytes>() as u64,
        align_of::<Bytes>() as u64,
        offset_of!(Bytes, len) as u64,
        size_of::<Sink>() as u64,
        offset_of!(Sink, write) as u64,
        size_of::<Object>() as u64,
        offset_of!(Object, call) as u64,
        offset_of!(Object, drop) as u64,
        size_of::<Header>() as u64,
        offset_of!(Header, abi_major) as u64,
        offset_of!(Header, descriptor_size) as u64,
        offset_of!(Header, layout) as u64,
        size_of::<Descriptor>() as u64,
        align_of::<Descriptor>() as u64,
        offset_of!(Descriptor, sdk_version) as u64,
        offset_of!(Descriptor, name) as u64,
        offset_of!(Descriptor, version) as u64,
        offset_of!(Descriptor, build) as u64,
        offset_of!(Descriptor, create) as u64,
        size_of::<usize>() as u64,
        size_of::<f64>() as u64,
        ABI_MAJOR as u64,
        WIRE_REVISION,
        // Endianness: the wire format is little-endian, pointers are native.
        u64::from_ne_bytes([1, 0, 0, 0, 0, 0, 0, 0]),
    ];
    // FNV-1a over the parts' bytes.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < parts.len() {
        let bytes = parts[i].to_le_bytes();
        let mut k = 0;
        while k < 8 {
            hash ^= bytes[k] as u64;
            hash = hash.wrapping_mul(0x0100_0000_01b3);
            k += 1;
        }
        i += 1;
    }
    hash
}

/// One provider of a plugin, as its `build` reports it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ProviderRow {
    /// `kind/name`.
    pub id: String,
    /// The provider's version.
    pub version: String,
    /// One line about it.
    pub description: String,
    /// The option keys it reads.
    pub options: Vec<String>,
}

/// The header a plugin built by this SDK carries.
pub const fn header() -> Header {
    Header {
        magic: MAGIC,
        abi_major: ABI_MAJOR,
        abi_minor: ABI_MINOR,
        descriptor_size: size_of::<Descriptor>() as u64,
        layout: layout_fingerprint(),
    }
}

#[cfg(test)]
mod tests;
