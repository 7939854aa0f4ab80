//! The generic `extern "C"` entry points behind the export macros.
//!
//! Every entry point runs the plugin's code inside `catch_unwind`: since Rust 1.81 a panic
//! unwinding out of an `extern "C"` function aborts the process, so a panic must become
//! [`status::PANIC`] and a message here. (`panic = "abort"` in a plugin's profile would defeat
//! this; the workspace's release profile keeps unwinding.)

use std::ffi::c_void;
use std::marker::PhantomData;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::PluginInfo;
use crate::abi::{ABI_VERSION, FfiBuffer, LogFn, Method, PluginVTable, status};
use crate::core::{Navigator, Perception, PerceptionInput, Planner, VocabularyMapper};
use crate::manifest::{CreateRequest, PluginDescriptor, PluginKind};
use crate::wire::{
    CachedFrames, Failure, MapRequest, ObserveRequest, decode, decode_borrowed, encode_with_capacity, panic_message,
};

/// One plugin type seen through one core trait. Implemented by the `*Export` markers below;
/// the macros pick the marker, plugin authors never implement this.
///
/// # Safety
/// `call` must only reinterpret `instance` as the `Box<Self::Instance>` made by [`create`].
pub unsafe trait Export: 'static {
    /// The plugin's type.
    type Plugin: PluginInfo + Send + 'static;
    /// What an instance pointer points to: the plugin, plus any per-instance shim state.
    type Instance: Send + 'static;
    /// Wraps a new plugin value.
    fn instance(plugin: Self::Plugin) -> Self::Instance;
    /// The kind written into the descriptor.
    const KIND: PluginKind;
    /// Runs `method` on the instance and encodes the response.
    ///
    /// # Safety
    /// `instance` must be a live pointer returned by [`create`] for this `Export`.
    unsafe fn call(instance: *mut c_void, method: u32, request: &[u8]) -> Result<Vec<u8>, Failure>;
}

/// Writes `bytes` into the out-pointer (if any).
unsafe fn write_out(out: *mut FfiBuffer, bytes: Vec<u8>) {
    if !out.is_null() {
        // SAFETY: the host passes a valid, writable FfiBuffer slot.
        unsafe { out.write(FfiBuffer::from_vec(bytes)) };
    }
}

/// Runs `f` with panics caught, and turns its outcome into a status plus out-buffer.
unsafe fn guarded(out: *mut FfiBuffer, f: impl FnOnce() -> Result<Vec<u8>, Failure>) -> i32 {
    let (code, bytes) = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(bytes)) => (status::OK, bytes),
        Ok(Err(failure)) => failure.into_status(),
        Err(payload) => (status::PANIC, panic_message(payload.as_ref()).into_bytes()),
    };
    // SAFETY: forwarded from the caller.
    unsafe { write_out(out, bytes) };
    code
}

/// `describe`: the JSON descriptor.
///
/// # Safety
/// `out` must be null or a writable [`FfiBuffer`].
pub unsafe extern "C" fn describe<E: Export>(out: *mut FfiBuffer) -> i32 {
    // SAFETY: forwarded.
    unsafe {
        guarded(out, || {
            let d = PluginDescriptor { hello: crate::Hello::sdk(), kind: E::KIND, manifest: E::Plugin::manifest() };
            serde_json::to_vec(&d).map_err(|e| Failure::BadRequest(format!("descriptor encoding failed: {e}")))
        })
    }
}

/// `create`: parses the JSON request and builds an instance with [`PluginInfo::from_params`].
///
/// # Safety
/// `request` must point to `request_len` readable bytes; `out_instance` and `out` must be null
/// or writable.
pub unsafe extern "C" fn create<E: Export>(
    request: *const u8,
    request_len: usize,
    log: Option<LogFn>,
    out_instance: *mut *mut c_void,
    out: *mut FfiBuffer,
) -> i32 {
    // SAFETY: the host passes `request_len` readable bytes (or a null pointer with length 0).
    let bytes = unsafe { borrow(request, request_len) };
    // SAFETY: forwarded.
    unsafe {
        guarded(out, || {
            if let Some(log) = log {
                crate::log::install(log, &E::Plugin::manifest().name);
            }
            let req: CreateRequest =
                serde_json::from_slice(bytes).map_err(|e| Failure::BadRequest(format!("bad create request: {e}")))?;
            let plugin = E::Plugin::from_params(&req.params).map_err(Failure::Module)?;
            if out_instance.is_null() {
                return Err(Failure::BadRequest("null instance out-pointer".into()));
            }
            out_instance.write(Box::into_raw(Box::new(E::instance(plugin))).cast::<c_void>());
            Ok(Vec::new())
        })
    }
}

/// `call`: decodes the request, runs the method, encodes the response.
///
/// # Safety
/// `instance` must come from [`create`] of the same `E` and not be destroyed; `request` must
/// point to `request_len` readable bytes; `out` must be null or writable.
pub unsafe extern "C" fn call<E: Export>(
    instance: *mut c_void,
    method: u32,
    request: *const u8,
    request_len: usize,
    out: *mut FfiBuffer,
) -> i32 {
    // SAFETY: forwarded.
    unsafe {
        let bytes = borrow(request, request_len);
        guarded(out, || {
            if instance.is_null() {
                return Err(Failure::BadRequest("null instance".into()));
            }
            E::call(instance, method, bytes)
        })
    }
}

/// `destroy`: drops the instance.
///
/// # Safety
/// `instance` must come from [`create`] of the same `E`; it is invalid afterwards.
pub unsafe extern "C" fn destroy<E: Export>(instance: *mut c_void) -> i32 {
    if instance.is_null() {
        return status::OK;
    }
    // SAFETY: the instance is the Box made by `create`.
    let dropped = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(instance.cast::<E::Instance>()) })));
    if dropped.is_ok() { status::OK } else { status::PANIC }
}

/// `free_buffer`: frees a buffer written by this library.
///
/// # Safety
/// `buffer` must have been written by this library and not freed before.
pub unsafe extern "C" fn free_buffer(buffer: FfiBuffer) {
    // SAFETY: guaranteed by the caller; Vec's drop does not panic.
    drop(unsafe { buffer.into_vec() });
}

/// The vtable of `E`, for the export macros.
pub const fn vtable<E: Export>() -> PluginVTable {
    PluginVTable {
        abi_version: ABI_VERSION,
        describe: describe::<E>,
        create: create::<E>,
        call: call::<E>,
        destroy: destroy::<E>,
        free_buffer,
    }
}

unsafe fn borrow<'a>(ptr: *const u8, len: usize) -> &'a [u8] {
    if ptr.is_null() || len == 0 {
        &[]
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

fn module<T>(r: Result<T, crate::core::ModuleError>) -> Result<T, Failure> {
    r.map_err(Failure::Module)
}

fn req<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, Failure> {
    decode(bytes).map_err(Failure::BadRequest)
}

/// The largest response encoded so far by this library: responses of one plugin have similar
/// sizes, so starting the buffer there avoids regrowing it on every call.
static RESPONSE_SIZE_HINT: AtomicUsize = AtomicUsize::new(0);

fn resp<T: serde::Serialize>(value: &T) -> Result<Vec<u8>, Failure> {
    let bytes = encode_with_capacity(value, RESPONSE_SIZE_HINT.load(Ordering::Relaxed)).map_err(Failure::BadRequest)?;
    RESPONSE_SIZE_HINT.fetch_max(bytes.len(), Ordering::Relaxed);
    Ok(bytes)
}

macro_rules! marker {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        pub struct $name<T>(PhantomData<fn() -> T>);
    };
}

marker!(
    /// A [`Perception`] plugin (`reset`, `observe`).
    PerceptionExport
);
marker!(
    /// A [`Planner`] plugin (`reset`, `plan`).
    PlannerExport
);
marker!(
    /// A [`Navigator`] plugin (`reset`, `step`).
    NavigatorExport
);
marker!(
    /// A [`VocabularyMapper`] plugin (`map`).
    VocabularyExport
);

/// Implements [`Export`] for a kind whose trait has `reset(&EpisodeContext)` plus one `&mut self`
/// method (planner, navigator).
macro_rules! stateful_export {
    ($marker:ident, $trait:ident, $kind:ident, $method:ident, $fn:ident) => {
        // SAFETY: `call` reinterprets the instance as the `Box<T>` made by `create::<Self>`.
        unsafe impl<T: $trait + PluginInfo + 'static> Export for $marker<T> {
            type Plugin = T;
            type Instance = T;
            const KIND: PluginKind = PluginKind::$kind;
            fn instance(plugin: T) -> T {
                plugin
            }
            unsafe fn call(instance: *mut c_void, method: u32, request: &[u8]) -> Result<Vec<u8>, Failure> {
                // SAFETY: see above; the host never calls one instance from two threads at once.
                let this = unsafe { &mut *instance.cast::<T>() };
                match Method::from_code(method) {
                    Some(Method::Reset) => resp(&module(this.reset(&req(request)?))?),
                    Some(Method::$method) => resp(&module(this.$fn(&req(request)?))?),
                    _ => Err(Failure::BadMethod(method)),
                }
            }
        }
    };
}

stateful_export!(PlannerExport, Planner, Planner, Plan, plan);
stateful_export!(NavigatorExport, Navigator, Navigator, Step, step);

/// A perception plugin and its cache of inputs (see [`ObserveRequest`]).
pub struct PerceptionInstance<T> {
    plugin: T,
    slots: Vec<Option<PerceptionInput>>,
}

/// Most cache slots a host may ask for; a higher slot is a bad request.
pub const MAX_CACHE_SLOTS: u32 = 1 << 16;

impl<T: Perception> PerceptionInstance<T> {
    fn observe(&mut self, request: ObserveRequest) -> Result<Vec<u8>, Failure> {
        let input = match request {
            ObserveRequest::Full(input) => return resp(&module(self.plugin.observe(&input))?),
            ObserveRequest::Store { slot, input } => &*slot_mut(&mut self.slots, slot)?.insert(input),
            ObserveRequest::Cached { slot, t, position_in_world, heading_rad, frames } => {
                let empty = || Failure::BadRequest(format!("cache slot {slot} is empty"));
                let stored = slot_mut(&mut self.slots, slot)?.as_mut().ok_or_else(empty)?;
                stored.t = t;
                stored.position_in_world = position_in_world;
                stored.heading_rad = heading_rad;
                if let CachedFrames::New(frames) = frames {
                    stored.frames = frames;
                }
                &*stored
            }
        };
        // `input` borrows `self.slots`; the plugin is a disjoint field.
        resp(&module(self.plugin.observe(input))?)
    }
}

fn slot_mut(slots: &mut Vec<Option<PerceptionInput>>, slot: u32) -> Result<&mut Option<PerceptionInput>, Failure> {
    if slot >= MAX_CACHE_SLOTS {
        return Err(Failure::BadRequest(format!("cache slot {slot} is beyond {MAX_CACHE_SLOTS}")));
    }
    let i = slot as usize;
    if slots.len() <= i {
        slots.resize_with(i + 1, || None);
    }
    Ok(&mut slots[i])
}

// SAFETY: `call` reinterprets the instance as the `Box<PerceptionInstance<T>>` made by `create`.
unsafe impl<T: Perception + PluginInfo + 'static> Export for PerceptionExport<T> {
    type Plugin = T;
    type Instance = PerceptionInstance<T>;
    const KIND: PluginKind = PluginKind::Perception;
    fn instance(plugin: T) -> PerceptionInstance<T> {
        PerceptionInstance { plugin, slots: Vec::new() }
    }
    unsafe fn call(instance: *mut c_void, method: u32, request: &[u8]) -> Result<Vec<u8>, Failure> {
        // SAFETY: see above; the host never calls one instance from two threads at once.
        let this = unsafe { &mut *instance.cast::<PerceptionInstance<T>>() };
        match Method::from_code(method) {
            Some(Method::Reset) => resp(&module(this.plugin.reset(&req(request)?))?),
            Some(Method::Observe) => this.observe(req(request)?),
            _ => Err(Failure::BadMethod(method)),
        }
    }
}

// SAFETY: as for the stateful kinds; `map` takes `&self` and `T: Sync`, so concurrent calls are sound.
unsafe impl<T: VocabularyMapper + PluginInfo + 'static> Export for VocabularyExport<T> {
    type Plugin = T;
    type Instance = T;
    const KIND: PluginKind = PluginKind::Vocabulary;
    fn instance(plugin: T) -> T {
        plugin
    }
    unsafe fn call(instance: *mut c_void, method: u32, request: &[u8]) -> Result<Vec<u8>, Failure> {
        // SAFETY: see the impl.
        let this = unsafe { &*instance.cast::<T>() };
        match Method::from_code(method) {
            Some(Method::Map) => {
                let r: MapRequest<'_> = decode_borrowed(request).map_err(Failure::BadRequest)?;
                resp(&this.map(r.vocabulary, r.label))
            }
            _ => Err(Failure::BadMethod(method)),
        }
    }
}
