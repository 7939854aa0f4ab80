//! Logging from inside a plugin through the host's callback.
//!
//! Each plugin library has its own statics, so a `tracing` subscriber installed by the host is
//! invisible here; the host passes a [`LogFn`] at creation instead. Outside a host (the plugin
//! used in-process as an ordinary Rust crate) these functions do nothing.

use std::sync::OnceLock;

use crate::abi::{LogFn, level};

struct HostLog {
    log: LogFn,
    plugin: String,
}

static HOST_LOG: OnceLock<HostLog> = OnceLock::new();

/// Records the host's callback; called by the export shims at the first creation (a library
/// holds one plugin and the host always passes the same callback).
pub fn install(log: LogFn, plugin: &str) {
    let _ = HOST_LOG.set(HostLog { log, plugin: plugin.to_string() });
}

/// Logs `msg` at `level` (see [`crate::abi::level`]) through the host.
pub fn log(level: u32, msg: &str) {
    if let Some(h) = HOST_LOG.get() {
        (h.log)(level, h.plugin.as_ptr(), h.plugin.len(), msg.as_ptr(), msg.len());
    }
}

/// Logs an error.
pub fn error(msg: &str) {
    log(level::ERROR, msg);
}

/// Logs a warning.
pub fn warn(msg: &str) {
    log(level::WARN, msg);
}

/// Logs information.
pub fn info(msg: &str) {
    log(level::INFO, msg);
}

/// Logs debugging detail.
pub fn debug(msg: &str) {
    log(level::DEBUG, msg);
}
