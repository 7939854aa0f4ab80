//! One plugin instance seen from the host: create, call with a deadline, destroy; and the
//! log callback every instance receives.

use std::ffi::c_void;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde::Serialize;
use serde::de::DeserializeOwned;
use vlnbound_plugin_sdk::abi::{FfiBuffer, LogFn, Method, PluginVTable, level, status};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::wire::{decode, encode};
use vlnbound_plugin_sdk::{CreateRequest, Hello};

use crate::exec::watch;
use crate::{HostError, PluginLibrary};

/// Host features announced in the creation request.
pub const HOST_FEATURES: &[&str] = &["postcard-calls", "log-callback", "call-deadlines"];

/// How instances are created and called.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceOptions {
    /// Longest a single call (creation included) may take on an executor worker before the
    /// job is failed with a timeout and the instance abandoned.
    pub call_timeout: Duration,
    /// Viewpoint turns of sensor frames a perception instance keeps on both sides of the
    /// boundary, so a revisit sends none (0: frames are sent whole on every call).
    pub frame_slots: u32,
    /// The program (and leading arguments) that serves an isolated library, run with the
    /// library's path appended; `None`: [`crate::process::WORKER_ENV`], else the running
    /// executable with `plugin-worker` (what `vlnbound` answers to).
    pub worker: Option<Vec<std::ffi::OsString>>,
}

impl Default for InstanceOptions {
    fn default() -> Self {
        Self {
            call_timeout: Duration::from_secs(30),
            frame_slots: crate::input_cache::DEFAULT_FRAME_SLOTS,
            worker: None,
        }
    }
}

/// The pseudo-method name of instance creation.
const CREATE: &str = "create";

/// A live instance in a plugin library. Not `Sync` by default: the stateful kinds are called
/// through `transport::Instance::call` (`&mut`); `call_shared` alone is the vocabulary kind's.
pub(crate) struct RawInstance {
    library: PluginLibrary,
    vtable: PluginVTable,
    ptr: *mut c_void,
    plugin_id: u64,
    call_timeout: Duration,
    /// Set when a call was abandoned: the instance is then never called nor destroyed again.
    abandoned: AtomicBool,
}

// SAFETY: an instance is created and used by one thread at a time (calls take `&mut self`),
// and plugin types are `Send` (the core traits require it).
unsafe impl Send for RawInstance {}

impl RawInstance {
    /// Creates an instance of `library` from its parameter table.
    pub(crate) fn create(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        Self::create_with_log(library, params, options, host_log)
    }

    /// [`RawInstance::create`] with the instance's log lines going to `log`.
    pub(crate) fn create_with_log(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
        log: LogFn,
    ) -> Result<Self, HostError> {
        let plugin = library.name().to_string();
        let Some(vt) = library.vtable().copied() else {
            return Err(HostError::Rejected {
                plugin,
                method: CREATE,
                detail: "a command plugin has no library to load in this process".into(),
            });
        };
        let request = CreateRequest {
            host: Hello {
                abi_version: vlnbound_plugin_sdk::abi::ABI_VERSION,
                version: env!("CARGO_PKG_VERSION").into(),
                features: HOST_FEATURES.iter().map(|s| s.to_string()).collect(),
            },
            params: params.clone(),
        };
        let bytes = serde_json::to_vec(&request).map_err(|e| HostError::Rejected {
            plugin: plugin.clone(),
            method: CREATE,
            detail: format!("cannot encode parameters: {e}"),
        })?;
        let plugin_id = u64::from(watch::intern(&plugin)) << 32;
        let mut out = FfiBuffer::empty();
        let mut ptr: *mut c_void = std::ptr::null_mut();
        let armed = watch::arm(plugin_id | u64::from(watch::CREATE_ID), options.call_timeout);
        // SAFETY: the vtable belongs to the mapped library; the out-pointers are valid.
        let code = unsafe { (vt.create)(bytes.as_ptr(), bytes.len(), Some(log), &mut ptr, &mut out) };
        if armed.finish() {
            // The job was already reported as timed out; leak whatever came back.
            return Err(HostError::Abandoned { plugin, method: CREATE });
        }
        // SAFETY: `out` was written by the library and is freed by it below.
        let result = unsafe { interpret::<()>(code, out.as_slice(), &plugin, CREATE) };
        // SAFETY: as above.
        unsafe { (vt.free_buffer)(out) };
        result?;
        if ptr.is_null() {
            return Err(HostError::Malformed {
                plugin,
                method: CREATE,
                detail: "success status but a null instance".into(),
            });
        }
        Ok(Self {
            library: library.clone(),
            vtable: vt,
            ptr,
            plugin_id,
            call_timeout: options.call_timeout,
            abandoned: AtomicBool::new(false),
        })
    }

    /// The plugin's name.
    pub(crate) fn plugin(&self) -> &str {
        self.library.name()
    }

    /// The library this instance lives in.
    pub(crate) fn library(&self) -> &PluginLibrary {
        &self.library
    }

    /// Calls `method` through a shared reference: only sound for plugins whose method takes
    /// `&self` on a `Sync` type (the vocabulary kind), which the wrappers guarantee.
    pub(crate) fn call_shared<Req: Serialize, Resp: DeserializeOwned>(
        &self,
        method: Method,
        request: &Req,
    ) -> Result<Resp, HostError> {
        let name = method.name();
        if self.abandoned.load(Ordering::Acquire) {
            return Err(HostError::Abandoned { plugin: self.plugin().into(), method: name });
        }
        let bytes = encode(request).map_err(|detail| HostError::Rejected {
            plugin: self.plugin().into(),
            method: name,
            detail,
        })?;
        let vt = &self.vtable;
        let mut out = FfiBuffer::empty();
        let armed = watch::arm(self.plugin_id | u64::from(method as u32), self.call_timeout);
        // SAFETY: `ptr` is a live instance of this library; the request is borrowed for the call.
        let code = unsafe { (vt.call)(self.ptr, method as u32, bytes.as_ptr(), bytes.len(), &mut out) };
        if armed.finish() {
            self.abandoned.store(true, Ordering::Release);
            return Err(HostError::Abandoned { plugin: self.plugin().into(), method: name });
        }
        // SAFETY: `out` was written by the library and is freed by it right after decoding.
        let result = unsafe { interpret(code, out.as_slice(), self.plugin(), name) };
        // SAFETY: as above.
        unsafe { (vt.free_buffer)(out) };
        result
    }

    /// Calls `method` with postcard bytes and returns the status and the out-buffer's bytes as
    /// they are (the isolation worker passes them on). No deadline: the worker's host keeps it.
    pub(crate) fn call_bytes(&self, method: Method, request: &[u8]) -> (i32, Vec<u8>) {
        let vt = &self.vtable;
        let mut out = FfiBuffer::empty();
        // SAFETY: `ptr` is a live instance of this library; the request is borrowed for the call.
        let code = unsafe { (vt.call)(self.ptr, method as u32, request.as_ptr(), request.len(), &mut out) };
        // SAFETY: `out` was written by the library and is freed by it right after copying.
        let bytes = unsafe { out.as_slice().to_vec() };
        // SAFETY: as above.
        unsafe { (vt.free_buffer)(out) };
        (code, bytes)
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        if self.abandoned.load(Ordering::Acquire) {
            // A call on it was abandoned: its state is unknown and it may still be running.
            return;
        }
        // SAFETY: `ptr` is a live instance of this library, destroyed exactly once.
        let code = unsafe { (self.vtable.destroy)(self.ptr) };
        if code != status::OK {
            tracing::warn!(plugin = self.plugin(), "plugin destructor panicked");
        }
    }
}

/// Turns a status and the bytes of the out-buffer into the response or the error.
///
/// # Safety
/// None beyond the bytes being the library's answer; kept `unsafe` to mark the FFI origin.
unsafe fn interpret<Resp: DeserializeOwned>(
    code: i32,
    bytes: &[u8],
    plugin: &str,
    method: &'static str,
) -> Result<Resp, HostError> {
    let plugin = plugin.to_string();
    let text = || String::from_utf8_lossy(bytes).into_owned();
    match code {
        status::OK => decode(bytes).map_err(|detail| HostError::Malformed { plugin, method, detail }),
        status::MODULE_ERROR => match decode::<ModuleError>(bytes) {
            Ok(error) => Err(HostError::Module { error: without_own_prefix(&plugin, error), plugin, method }),
            Err(detail) => Err(HostError::Malformed { plugin, method, detail: format!("undecodable error: {detail}") }),
        },
        status::PANIC => Err(HostError::Panicked { plugin, method, message: text() }),
        status::BAD_REQUEST | status::BAD_METHOD => Err(HostError::Rejected { plugin, method, detail: text() }),
        other => Err(HostError::Malformed { plugin, method, detail: format!("unknown status code {other}") }),
    }
}

/// `error` without a leading "plugin `NAME`: ": the SDK's parameter errors start with the
/// plugin's name, and the host's message names it once, in front.
pub(crate) fn without_own_prefix(plugin: &str, mut error: ModuleError) -> ModuleError {
    let own = format!("plugin `{plugin}`: ");
    if let Some(rest) = error.message.strip_prefix(&own) {
        error.message = rest.to_string();
    }
    error
}

/// The log callback handed to every plugin: forwards a plugin's log line to `tracing` in the
/// host, with the plugin's name as a field. Never unwinds (that would abort the process).
pub(crate) extern "C" fn host_log(lvl: u32, plugin: *const u8, plugin_len: usize, msg: *const u8, msg_len: usize) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the SDK passes UTF-8 strings borrowed for the duration of this call.
        let (plugin, msg) = unsafe { (text(plugin, plugin_len), text(msg, msg_len)) };
        match lvl {
            level::ERROR => tracing::error!(target: "vlnbound::plugin", plugin = %plugin, "{msg}"),
            level::WARN => tracing::warn!(target: "vlnbound::plugin", plugin = %plugin, "{msg}"),
            level::INFO => tracing::info!(target: "vlnbound::plugin", plugin = %plugin, "{msg}"),
            level::DEBUG => tracing::debug!(target: "vlnbound::plugin", plugin = %plugin, "{msg}"),
            _ => tracing::trace!(target: "vlnbound::plugin", plugin = %plugin, "{msg}"),
        }
    });
}

unsafe fn text<'a>(ptr: *const u8, len: usize) -> std::borrow::Cow<'a, str> {
    if ptr.is_null() {
        return "".into();
    }
    // SAFETY: guaranteed by the caller.
    String::from_utf8_lossy(unsafe { std::slice::from_raw_parts(ptr, len) })
}
