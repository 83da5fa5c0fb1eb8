//! The `#[repr(C)]` types that cross the boundary between a host and a
//! dynamically loaded plugin. Nothing else does: every other value travels
//! as bytes in the [`wire`](super::wire) format.

use std::ffi::c_void;

/// Bytes owned by the caller, valid for the duration of one call.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Bytes {
    /// First byte (may dangle when `len` is 0).
    pub ptr: *const u8,
    /// Number of bytes.
    pub len: usize,
}

impl Bytes {
    /// Borrows a slice.
    pub fn of(slice: &[u8]) -> Self {
        Self { ptr: slice.as_ptr(), len: slice.len() }
    }

    /// The bytes as a slice.
    ///
    /// # Safety
    /// `ptr` must point at `len` readable bytes that live as long as the slice is used.
    pub unsafe fn as_slice<'a>(self) -> &'a [u8] {
        if self.len == 0 {
            &[]
        } else {
            // SAFETY: the caller guarantees ptr/len describe live bytes.
            unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
        }
    }
}

/// Where a callee writes its answer: the caller's buffer, appended to through
/// `write`, so no allocation ever changes sides.
#[repr(C)]
pub struct Sink {
    /// The caller's buffer.
    pub ctx: *mut c_void,
    /// Appends bytes to the buffer.
    pub write: unsafe extern "C" fn(ctx: *mut c_void, data: Bytes),
}

impl Sink {
    /// A sink appending to `buf`.
    pub fn to_vec(buf: &mut Vec<u8>) -> Self {
        unsafe extern "C" fn append(ctx: *mut c_void, data: Bytes) {
            // SAFETY: `ctx` is the `Vec<u8>` of `to_vec`, alive for the call;
            // `data` is valid for the call by the contract of `Bytes`.
            unsafe { (*(ctx as *mut Vec<u8>)).extend_from_slice(data.as_slice()) }
        }
        Self { ctx: buf as *mut Vec<u8> as *mut c_void, write: append }
    }

    /// Writes `data`.
    pub fn put(&self, data: &[u8]) {
        // SAFETY: a sink is only built by `to_vec` on the calling side, whose
        // buffer outlives the call the sink was passed to.
        unsafe { (self.write)(self.ctx, Bytes::of(data)) }
    }
}

/// How a call ended.
pub type Status = u32;
/// The answer is in the sink.
pub const STATUS_OK: Status = 0;
/// The callee panicked; the sink holds the panic message (UTF-8).
pub const STATUS_PANIC: Status = 1;
/// The request could not be decoded (or the answer encoded); the sink holds why.
pub const STATUS_WIRE: Status = 2;
/// A factory refused its configuration; the sink holds the message.
pub const STATUS_REFUSED: Status = 3;

/// The signature of [`Object::call`].
pub type CallFn = unsafe extern "C" fn(
    this: *mut c_void,
    request: Bytes,
    args: *const Object,
    n_args: usize,
    reply: Sink,
    new_object: *mut Object,
) -> Status;

/// One provider object on the other side: an opaque pointer and the two
/// functions that use it. `call` decodes a request, runs it, encodes the
/// reply into the sink; a reply that creates an object (a fitted path, a
/// snapshot of a mode) fills `new_object`. `args` are objects of the caller
/// lent for the duration of the call (the robot an optimiser plans for).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Object {
    /// The object.
    pub this: *mut c_void,
    /// Runs one request.
    pub call: CallFn,
    /// Frees the object (a no-op for lent objects).
    pub drop: unsafe extern "C" fn(this: *mut c_void),
}

impl Object {
    /// A placeholder to be filled by a call (calling or dropping it does nothing).
    pub fn empty() -> Self {
        unsafe extern "C" fn no_call(_: *mut c_void, _: Bytes, _: *const Object, _: usize, _: Sink, _: *mut Object) -> Status {
            STATUS_WIRE
        }
        Self { this: std::ptr::null_mut(), call: no_call, drop: no_drop }
    }

    /// Whether a call filled this placeholder.
    pub fn is_empty(&self) -> bool {
        self.this.is_null()
    }
}

/// The `drop` of lent objects.
///
/// # Safety
/// Always safe: it does nothing.
pub unsafe extern "C" fn no_drop(_: *mut c_void) {}

/// The part of the [`Descriptor`] that never changes layout, read and checked
/// before anything else of a library is touched.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// [`MAGIC`](super::MAGIC).
    pub magic: [u8; 8],
    /// ABI major version: a different major is refused.
    pub abi_major: u32,
    /// ABI minor version: the plugin's may not be newer than the host's.
    pub abi_minor: u32,
    /// `size_of::<Descriptor>()` as the plugin was compiled.
    pub descriptor_size: u64,
    /// The [`layout_fingerprint`](super::layout_fingerprint) the plugin was compiled with.
    pub layout: u64,
}

/// What a plugin library's entry symbol returns (a `'static` descriptor).
#[repr(C)]
pub struct Descriptor {
    /// Checked first.
    pub header: Header,
    /// The `rpar-sdk` version the plugin was built against (UTF-8).
    pub sdk_version: Bytes,
    /// The plugin's name.
    pub name: Bytes,
    /// The plugin's version.
    pub version: Bytes,
    /// Runs the plugin's registration into its own registry and writes the
    /// provider table (`Vec<ProviderRow>` in the wire format).
    pub build: unsafe extern "C" fn(reply: Sink) -> Status,
    /// Creates provider `id` (UTF-8) from a wire-encoded `ProviderConfig`,
    /// filling `object`; a refusal writes the message to `reply`.
    pub create: unsafe extern "C" fn(id: Bytes, config: Bytes, reply: Sink, object: *mut Object) -> Status,
}

// SAFETY: a descriptor is immutable static data plus function pointers.
unsafe impl Sync for Descriptor {}
// SAFETY: as above; a descriptor's pointers refer to static data.
unsafe impl Send for Descriptor {}
