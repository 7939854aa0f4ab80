//! The C ABI between the host and a plugin library: symbols, buffers, status codes, methods.
//!
//! Architecture Invariant: only the `#[repr(C)]` types of this module and plain bytes cross the
//! boundary. Every payload is serialized (JSON for the descriptor and the creation request,
//! postcard for the per-call requests and responses); no Rust trait object, `String`, `Vec` or
//! other `repr(Rust)` value is ever passed by reference to the other side.
//!
//! # Symbols
//!
//! A plugin library exports exactly two symbols, suffixed with its crate name (the name cargo
//! gives the library file, `lib<crate>.so`), so that several plugin crates can also be linked
//! into one Rust program as ordinary rlibs without clashing:
//!
//! 1. `vlnbound_abi_version_<crate>() -> u32`: checked before anything else; the host refuses a
//!    library whose version differs from [`ABI_VERSION`] and touches nothing more in it.
//! 2. `vlnbound_plugin_vtable_<crate>() -> *const PluginVTable`: the entry points. Its layout is
//!    fixed by the ABI version.
//!
//! # Ownership
//!
//! A buffer is freed by the side that allocated it: every [`FfiBuffer`] a plugin writes into an
//! out-pointer is handed back to [`PluginVTable::free_buffer`]; request bytes passed in by the
//! host stay owned by the host and are only borrowed for the duration of the call.

use std::ffi::c_void;

/// The ABI version this SDK speaks. Bumped on any change to this module's layouts, the
/// symbol names, the method codes or the encoding of a payload.
///
/// `tests/wire_snapshots.rs` holds every payload's encoding, taken at this version: a change
/// fails there until this is bumped and the snapshots renewed.
///
/// History: 1, first version; 2, `observe` takes an `ObserveRequest` (input cache slots);
/// 3, `Candidate::further` and `NavigatorInput::route` (multi-hop MoveTo) in the payloads;
/// 4, `Manifest::control` (the control variable) in the descriptor; 5, `Cached` observe
/// requests keep or replace the slot's sensor frames (`CachedFrames`); 6, `Manifest::inputs`
/// (ideal objects, frames or both) in the descriptor; 7, a frame's depth and colour are one
/// byte string each (little-endian), not one element per pixel.
pub const ABI_VERSION: u32 = 7;

/// Prefix of the ABI-version symbol; the crate name follows.
pub const ABI_SYMBOL_PREFIX: &str = "vlnbound_abi_version_";

/// Prefix of the vtable symbol; the crate name follows.
pub const VTABLE_SYMBOL_PREFIX: &str = "vlnbound_plugin_vtable_";

/// Name of the ABI-version symbol of the library of crate `crate_name` (dashes already
/// replaced by underscores, as in file names).
pub fn abi_symbol(crate_name: &str) -> String {
    format!("{ABI_SYMBOL_PREFIX}{crate_name}")
}

/// Name of the vtable symbol of the library of crate `crate_name`.
pub fn vtable_symbol(crate_name: &str) -> String {
    format!("{VTABLE_SYMBOL_PREFIX}{crate_name}")
}

/// Bytes owned by the side that allocated them: a `Vec<u8>` taken apart.
#[repr(C)]
#[derive(Debug)]
pub struct FfiBuffer {
    /// Start of the bytes (dangling but non-null when `cap == 0`).
    pub ptr: *mut u8,
    /// Number of initialised bytes.
    pub len: usize,
    /// Allocated capacity.
    pub cap: usize,
}

impl FfiBuffer {
    /// An empty buffer that owns nothing; freeing it is a no-op.
    pub const fn empty() -> Self {
        Self { ptr: std::ptr::null_mut(), len: 0, cap: 0 }
    }

    /// Takes ownership of `v`'s allocation.
    pub fn from_vec(v: Vec<u8>) -> Self {
        let mut v = std::mem::ManuallyDrop::new(v);
        Self { ptr: v.as_mut_ptr(), len: v.len(), cap: v.capacity() }
    }

    /// Rebuilds the `Vec` this buffer was made from (an empty `Vec` for [`Self::empty`]).
    ///
    /// # Safety
    /// The buffer must come from [`Self::from_vec`] in the same library (same allocator), and
    /// must not be used again.
    pub unsafe fn into_vec(self) -> Vec<u8> {
        if self.ptr.is_null() {
            return Vec::new();
        }
        // SAFETY: guaranteed by the caller: the parts come from a Vec<u8> of this allocator.
        unsafe { Vec::from_raw_parts(self.ptr, self.len, self.cap) }
    }

    /// The bytes, borrowed.
    ///
    /// # Safety
    /// `ptr`/`len` must describe live, initialised bytes (as written by the other side).
    pub unsafe fn as_slice(&self) -> &[u8] {
        if self.ptr.is_null() || self.len == 0 {
            return &[];
        }
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

/// Status codes returned by the entry points.
pub mod status {
    /// Success: the out-buffer holds the response.
    pub const OK: i32 = 0;
    /// The module returned an error: the out-buffer holds a postcard-encoded `ModuleError`.
    pub const MODULE_ERROR: i32 = 1;
    /// The plugin panicked: the out-buffer holds the panic message (UTF-8).
    pub const PANIC: i32 = 2;
    /// The plugin could not decode the request: the out-buffer holds a message (UTF-8).
    pub const BAD_REQUEST: i32 = 3;
    /// The method code is unknown for this kind of plugin: the out-buffer holds a message.
    pub const BAD_METHOD: i32 = 4;
}

/// Log levels passed to a [`LogFn`].
pub mod level {
    /// Errors.
    pub const ERROR: u32 = 1;
    /// Warnings.
    pub const WARN: u32 = 2;
    /// Information.
    pub const INFO: u32 = 3;
    /// Debugging detail.
    pub const DEBUG: u32 = 4;
    /// Tracing detail.
    pub const TRACE: u32 = 5;
}

/// The host's log callback, passed to every `create`: `(level, plugin name, message)`, both
/// strings UTF-8 and borrowed for the duration of the call. Each library has its own statics
/// (allocator, tracing dispatcher), so plugins log through this instead of `tracing`.
pub type LogFn = extern "C" fn(level: u32, plugin: *const u8, plugin_len: usize, msg: *const u8, msg_len: usize);

/// Method codes of [`PluginVTable::call`], with their request and response types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u32)]
pub enum Method {
    /// `EpisodeContext -> ()` (perception, planner, navigator).
    Reset = 1,
    /// `ObserveRequest -> Observation` (perception; the request wraps a `PerceptionInput`).
    Observe = 2,
    /// `PlannerInput -> PlanOutput` (planner).
    Plan = 3,
    /// `NavigatorInput -> NavigatorOutput` (navigator).
    Step = 4,
    /// `MapRequest -> Option<String>` (vocabulary).
    Map = 5,
}

impl Method {
    /// Every method, in code order.
    pub const ALL: [Method; 5] = [Method::Reset, Method::Observe, Method::Plan, Method::Step, Method::Map];

    /// The method of a code.
    pub fn from_code(code: u32) -> Option<Method> {
        Self::ALL.into_iter().find(|m| *m as u32 == code)
    }

    /// The method's name as written in errors (`"observe"`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Reset => "reset",
            Method::Observe => "observe",
            Method::Plan => "plan",
            Method::Step => "step",
            Method::Map => "map",
        }
    }
}

/// The entry points of a plugin library. The first field is the ABI version again, so a host
/// can double-check the table it was given.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct PluginVTable {
    /// Equal to [`ABI_VERSION`] of the SDK that built the library.
    pub abi_version: u32,
    /// Writes the JSON `PluginDescriptor` (hello, kind, manifest) into `out`.
    pub describe: unsafe extern "C" fn(out: *mut FfiBuffer) -> i32,
    /// Creates an instance from a JSON `CreateRequest`; on success writes the instance
    /// pointer into `out_instance`, otherwise the error into `out`.
    pub create: unsafe extern "C" fn(
        request: *const u8,
        request_len: usize,
        log: Option<LogFn>,
        out_instance: *mut *mut c_void,
        out: *mut FfiBuffer,
    ) -> i32,
    /// Calls `method` (a [`Method`] code) with a postcard request; writes the postcard response
    /// (or the error, see [`status`]) into `out`.
    pub call: unsafe extern "C" fn(
        instance: *mut c_void,
        method: u32,
        request: *const u8,
        request_len: usize,
        out: *mut FfiBuffer,
    ) -> i32,
    /// Drops an instance; returns [`status::PANIC`] if its destructor panicked.
    pub destroy: unsafe extern "C" fn(instance: *mut c_void) -> i32,
    /// Frees a buffer this library wrote into an out-pointer.
    pub free_buffer: unsafe extern "C" fn(buffer: FfiBuffer),
}
