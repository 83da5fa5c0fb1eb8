//! Calls across the boundary: requests and replies are SDK values encoded
//! with `postcard` (compact, exact `f64` bits, no self-description), so a
//! trait method is one [`Object::call`] and no Rust type layout is shared.
//!
//! The calling side holds a [`Remote`]; the answering side exposes a
//! provider through [`own`] (it owns the object) or [`lend`] (the caller's
//! object, for one call). Every answer runs inside `catch_unwind`: a panic
//! becomes [`STATUS_PANIC`] and, on the calling side, a [`PluginFault`].

use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::ffi::{Bytes, Object, STATUS_OK, STATUS_PANIC, STATUS_REFUSED, STATUS_WIRE, Sink, Status, no_drop};
use crate::error::PluginFault;

/// Encodes a value.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, String> {
    postcard::to_allocvec(value).map_err(|e| format!("cannot encode: {e}"))
}

/// Decodes a value; trailing bytes are an error.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| format!("cannot decode: {e}"))?;
    if rest.is_empty() { Ok(value) } else { Err(format!("{} unread bytes after the value", rest.len())) }
}

/// The message of a caught panic.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panicked (no message)".into())
}

/// An object on the other side of the boundary.
pub struct Remote {
    object: Object,
    owned: bool,
    provider: Arc<str>,
}

// SAFETY: a `Remote` is only a pointer and two functions; whether the object
// behind it may be used from several threads is decided by the proxy that
// wraps it (proxies of `Send`-only kinds are made `!Sync`).
unsafe impl Send for Remote {}
// SAFETY: see above.
unsafe impl Sync for Remote {}

impl Remote {
    /// Takes ownership of an object created on the other side (dropped with this handle).
    ///
    /// # Safety
    /// `object` must have been filled by the other side's [`own`] and not be owned elsewhere.
    pub unsafe fn owned(object: Object, provider: Arc<str>) -> Self {
        Self { object, owned: true, provider }
    }

    /// Wraps an object lent by the other side for the duration of one call.
    ///
    /// # Safety
    /// The handle must not outlive the call the object was lent for.
    pub unsafe fn lent(object: Object, provider: Arc<str>) -> Self {
        Self { object, owned: false, provider }
    }

    /// The provider id, for faults.
    pub fn provider(&self) -> &Arc<str> {
        &self.provider
    }

    /// A fault of this provider in `call`.
    pub fn fault(&self, call: &str, message: impl Into<String>) -> PluginFault {
        PluginFault { provider: self.provider.to_string(), call: call.to_owned(), message: message.into() }
    }

    /// Sends `request` (lending `args` for the call) and decodes the reply;
    /// a new object the reply created comes back owned.
    pub fn call_with<R: DeserializeOwned>(&self, call: &str, request: &impl Serialize, args: &[Object]) -> Result<(R, Option<Remote>), PluginFault> {
        let input = encode(request).map_err(|m| self.fault(call, m))?;
        let mut out = Vec::new();
        let mut created = Object::empty();
        // SAFETY: `object` is live (owned by this handle, or lent for the
        // current call); `input`, `args` and `out` outlive the call.
        let status = unsafe {
            (self.object.call)(self.object.this, Bytes::of(&input), args.as_ptr(), args.len(), Sink::to_vec(&mut out), &mut created)
        };
        // SAFETY: a filled placeholder is a new object the other side gave away.
        let created = (!created.is_empty()).then(|| unsafe { Remote::owned(created, self.provider.clone()) });
        match status {
            STATUS_OK => {
                let value = decode(&out).map_err(|m| self.fault(call, format!("unreadable reply: {m}")))?;
                Ok((value, created))
            }
            STATUS_PANIC => Err(self.fault(call, format!("panicked: {}", String::from_utf8_lossy(&out)))),
            STATUS_WIRE | STATUS_REFUSED => Err(self.fault(call, String::from_utf8_lossy(&out).into_owned())),
            other => Err(self.fault(call, format!("unknown status {other}"))),
        }
    }

    /// [`call_with`](Self::call_with) without arguments or new objects.
    pub fn call<R: DeserializeOwned>(&self, call: &str, request: &impl Serialize) -> Result<R, PluginFault> {
        self.call_with(call, request, &[]).map(|(r, _)| r)
    }

    /// A call whose reply must come with a new object.
    pub fn call_new<R: DeserializeOwned>(&self, call: &str, request: &impl Serialize, args: &[Object]) -> Result<(R, Remote), PluginFault> {
        match self.call_with(call, request, args)? {
            (r, Some(object)) => Ok((r, object)),
            (_, None) => Err(self.fault(call, "the reply has no object")),
        }
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        if self.owned {
            // SAFETY: the object is owned by this handle and dropped once.
            unsafe { (self.object.drop)(self.object.this) }
        }
    }
}

/// The answer of a served call.
#[derive(Default)]
pub struct Answer {
    bytes: Vec<u8>,
    object: Option<Object>,
}

impl Answer {
    /// An answer holding `value`.
    pub fn value(value: &impl Serialize) -> Result<Self, String> {
        Ok(Self { bytes: encode(value)?, object: None })
    }

    /// An answer holding `value` and a new object.
    pub fn with_object(value: &impl Serialize, object: Object) -> Result<Self, String> {
        Ok(Self { bytes: encode(value)?, object: Some(object) })
    }
}

/// A kind of served object used through `&self` (robot, interpolator,
/// optimiser, paths): it may be lent and called from several threads.
pub trait Serve: 'static {
    /// The trait object served (`dyn RobotModel`, …).
    type Target: ?Sized + Sync + 'static;
    /// The request enum.
    type Request: DeserializeOwned;
    /// Answers one request. `args` are objects lent by the caller.
    fn answer(target: &Self::Target, request: Self::Request, args: &[Object]) -> Result<Answer, String>;
}

/// A kind of served object used through `&mut self` (mode, tracker): owned
/// only, called from one thread at a time.
pub trait ServeMut: 'static {
    /// The trait object served.
    type Target: ?Sized + Send + 'static;
    /// The request enum.
    type Request: DeserializeOwned;
    /// Answers one request.
    fn answer(target: &mut Self::Target, request: Self::Request, args: &[Object]) -> Result<Answer, String>;
}

/// Decodes, answers and encodes one call, catching panics.
fn respond<Q: DeserializeOwned>(answer: impl FnOnce(Q, &[Object]) -> Result<Answer, String>, request: Bytes, args: *const Object, n_args: usize, reply: &Sink, new_object: *mut Object) -> Status {
    let run = || -> Result<Answer, String> {
        // SAFETY: the caller passes its request bytes and lent objects, valid for the call.
        let (bytes, args) = unsafe { (request.as_slice(), if n_args == 0 { &[][..] } else { std::slice::from_raw_parts(args, n_args) }) };
        answer(decode(bytes)?, args)
    };
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(Ok(answer)) => {
            reply.put(&answer.bytes);
            if let Some(object) = answer.object {
                // SAFETY: `new_object` is the caller's placeholder.
                unsafe { *new_object = object };
            }
            STATUS_OK
        }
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

/// The message of a caught panic; the payload is forgotten, not dropped (a
/// payload whose destructor panics must not unwind across the boundary).
pub fn contained_message(payload: Box<dyn std::any::Any + Send>) -> String {
    let message = catch_unwind(AssertUnwindSafe(|| panic_message(payload.as_ref()))).unwrap_or_else(|_| "panicked".into());
    std::mem::forget(payload);
    message
}

unsafe extern "C" fn call_owned<S: Serve>(this: *mut c_void, request: Bytes, args: *const Object, n_args: usize, reply: Sink, new_object: *mut Object) -> Status {
    // SAFETY: `this` is the `Box<S::Target>` that `own` leaked, live until dropped.
    let target: &S::Target = unsafe { &*(this as *const Box<S::Target>) };
    respond(|q, a| S::answer(target, q, a), request, args, n_args, &reply, new_object)
}

unsafe extern "C" fn call_lent<S: Serve>(this: *mut c_void, request: Bytes, args: *const Object, n_args: usize, reply: Sink, new_object: *mut Object) -> Status {
    // SAFETY: `this` is the `&S::Target` slot that `lend` was given, live for the call.
    let target: &S::Target = unsafe { *(this as *const &S::Target) };
    respond(|q, a| S::answer(target, q, a), request, args, n_args, &reply, new_object)
}

unsafe extern "C" fn call_owned_mut<S: ServeMut>(this: *mut c_void, request: Bytes, args: *const Object, n_args: usize, reply: Sink, new_object: *mut Object) -> Status {
    // SAFETY: `this` is the `Box<S::Target>` that `own_mut` leaked; its proxy
    // is `!Sync`, so calls never overlap.
    let target: &mut S::Target = unsafe { &mut *(this as *mut Box<S::Target>) };
    respond(|q, a| S::answer(target, q, a), request, args, n_args, &reply, new_object)
}

unsafe extern "C" fn drop_boxed<T: ?Sized>(this: *mut c_void) {
    // SAFETY: `this` is the `Box<T>` that `own`/`own_mut` leaked, dropped once.
    let drop_it = || drop(unsafe { Box::from_raw(this as *mut Box<T>) });
    // A panicking destructor must not unwind into the other side.
    let _ = catch_unwind(AssertUnwindSafe(drop_it));
}

/// Gives `target` away as an object the other side owns.
pub fn own<S: Serve>(target: Box<S::Target>) -> Object {
    Object { this: Box::into_raw(Box::new(target)) as *mut c_void, call: call_owned::<S>, drop: drop_boxed::<S::Target> }
}

/// Gives a `&mut self` kind's `target` away as an object the other side owns.
pub fn own_mut<S: ServeMut>(target: Box<S::Target>) -> Object {
    Object { this: Box::into_raw(Box::new(target)) as *mut c_void, call: call_owned_mut::<S>, drop: drop_boxed::<S::Target> }
}

/// Lends the object `slot` points at for one call. `slot` is the address
/// of a `&S::Target` (of any lifetime: the object must only be used during
/// the call it is lent for, while the slot lives).
///
/// # Safety
/// `slot` must point at a live `&S::Target` for as long as the object is used.
pub unsafe fn lend<S: Serve>(slot: *const c_void) -> Object {
    Object { this: slot as *mut c_void, call: call_lent::<S>, drop: no_drop }
}

