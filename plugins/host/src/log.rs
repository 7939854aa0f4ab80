//! The log callback handed to every plugin: forwards to `tracing` in the host.

use vlnbound_plugin_sdk::abi::level;

/// Receives a plugin's log line. Never unwinds (a panic here would abort the process).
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
