//! The host's error type: every variant names the plugin (or, before its manifest is read,
//! the library file) and, for calls, the method.

use std::path::PathBuf;
use std::time::Duration;

use thiserror::Error;
use vlnbound_core::ModuleError;

/// Everything that can go wrong finding, loading or calling a plugin.
#[derive(Debug, Error)]
pub enum HostError {
    /// The file could not be loaded as a shared library (not a library, wrong architecture,
    /// missing dependency).
    #[error("plugin library `{library}`: cannot load: {reason} ({})", path.display())]
    Open {
        /// Library name derived from the file name.
        library: String,
        /// Why the dynamic loader refused.
        reason: String,
        /// The file.
        path: PathBuf,
    },
    /// The file name does not look like a plugin library (`lib<crate>.so`).
    #[error("not a plugin library file name (expected `{expected}`) ({})", path.display())]
    BadFileName {
        /// The expected shape.
        expected: String,
        /// The file.
        path: PathBuf,
    },
    /// A required symbol is missing: not a vlnbound plugin, or built for a different file name.
    #[error("plugin library `{library}`: missing symbol `{symbol}` (not a vlnbound plugin, or renamed after building: keep the file name cargo gave it) ({})", path.display())]
    MissingSymbol {
        /// Library name derived from the file name.
        library: String,
        /// The symbol looked up.
        symbol: String,
        /// The file.
        path: PathBuf,
    },
    /// The library speaks another ABI version; nothing else in it was touched.
    #[error("plugin library `{library}`: ABI version {found}, this host speaks {expected}: rebuild it against vlnbound-plugin-sdk with ABI {expected} ({})", path.display())]
    AbiMismatch {
        /// Library name derived from the file name.
        library: String,
        /// Version the library reports.
        found: u32,
        /// Version of this host.
        expected: u32,
        /// The file.
        path: PathBuf,
    },
    /// The descriptor (hello, kind, manifest) could not be read or is not sane.
    #[error("plugin library `{library}`: bad descriptor: {detail} ({})", path.display())]
    BadDescriptor {
        /// Library name (or plugin name, when the manifest was readable).
        library: String,
        /// What is wrong.
        detail: String,
        /// The file.
        path: PathBuf,
    },
    /// The plugin provides another kind of module than the caller needs.
    #[error("plugin `{plugin}` is a {found} plugin, not a {expected} plugin")]
    WrongKind {
        /// Plugin name.
        plugin: String,
        /// Its kind.
        found: String,
        /// The kind asked for.
        expected: String,
    },
    /// No plugin of that name on the search path.
    #[error("plugin `{plugin}` not found; searched: {searched}")]
    NotFound {
        /// The name asked for.
        plugin: String,
        /// The directories searched, separated by `:`.
        searched: String,
    },
    /// The parameter table is not valid TOML.
    #[error("plugin `{plugin}`: parameters are not a valid TOML table: {detail}")]
    ParamsSyntax {
        /// Plugin name (as given by the caller).
        plugin: String,
        /// The TOML parser's message, with line and column.
        detail: String,
    },
    /// The module returned an error (bad parameters, incompatible input, failure).
    #[error("plugin `{plugin}`: {method}: {error}")]
    Module {
        /// Plugin name.
        plugin: String,
        /// Method name (`create`, `reset`, `observe`, ...).
        method: &'static str,
        /// The module's error.
        error: ModuleError,
    },
    /// The plugin panicked inside a call (caught by its shim).
    #[error("plugin `{plugin}` panicked in {method}: {message}")]
    Panicked {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: &'static str,
        /// The panic message.
        message: String,
    },
    /// The plugin returned bytes that do not decode as the expected response.
    #[error("plugin `{plugin}`: {method} returned malformed data: {detail}")]
    Malformed {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: &'static str,
        /// Decoder message.
        detail: String,
    },
    /// The plugin rejected the request itself (could not decode it, unknown method).
    #[error("plugin `{plugin}`: {method}: request rejected: {detail}")]
    Rejected {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: &'static str,
        /// The plugin's message.
        detail: String,
    },
    /// A call passed its deadline; the job was reported failed and the instance abandoned.
    /// Its message holds [`TIMED_OUT`], which [`is_timeout`] finds again in a stored failure.
    #[error("plugin `{plugin}`: {method} timed out after {:.3} s; the instance was abandoned", elapsed.as_secs_f64())]
    Timeout {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: String,
        /// Time spent in the call when the watchdog noticed.
        elapsed: Duration,
    },
    /// The instance was abandoned after a timeout and is never called again.
    #[error("plugin `{plugin}`: the instance was abandoned after a timeout and cannot be called ({method})")]
    Abandoned {
        /// Plugin name.
        plugin: String,
        /// Method that was asked for.
        method: &'static str,
    },
    /// A plugin process passed a call's deadline and was killed (no thread is left behind).
    /// Its message holds [`TIMED_OUT`], as a library's timeout does.
    #[error("plugin `{plugin}`: {method} timed out after {:.3} s; the plugin process was killed", elapsed.as_secs_f64())]
    Killed {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: &'static str,
        /// Time spent in the call.
        elapsed: Duration,
    },
    /// A plugin process died in a call: it exited, or a signal (a segfault, an abort, the
    /// memory limit) ended it.
    #[error("plugin `{plugin}`: the plugin process {status} in {method}{}", tail_text(stderr))]
    Crashed {
        /// Plugin name.
        plugin: String,
        /// Method name.
        method: &'static str,
        /// `exited with status 1`, `was killed by signal 11 (SIGSEGV)`, with the memory limit
        /// when one was set.
        status: String,
        /// The last lines the process wrote to stderr.
        stderr: String,
    },
    /// A plugin process that died or was killed earlier is called again.
    #[error("plugin `{plugin}`: {method}: the plugin process ended earlier ({why})")]
    Ended {
        /// Plugin name.
        plugin: String,
        /// Method asked for.
        method: &'static str,
        /// How it ended.
        why: String,
    },
    /// A plugin command could not be started.
    #[error("plugin command `{command}`: cannot start it: {error} (working directory {})", cwd.display())]
    Spawn {
        /// The command line.
        command: String,
        /// Why.
        error: std::io::Error,
        /// Its working directory.
        cwd: PathBuf,
    },
    /// A plugin process broke the protocol (`plugins/PROTOCOL.md`); it was killed.
    #[error("plugin `{plugin}`: {method}: protocol error: {detail}")]
    Protocol {
        /// Plugin name (or the command, before its manifest is known).
        plugin: String,
        /// The message the host was waiting for an answer to.
        method: &'static str,
        /// What was wrong.
        detail: String,
    },
    /// A `NAME.plugin.toml` file is not valid.
    #[error("plugin file {}: {detail}", path.display())]
    BadPluginFile {
        /// The file.
        path: PathBuf,
        /// What is wrong, with line and column when TOML says.
        detail: String,
    },
    /// A job panicked outside plugin code.
    #[error("job panicked: {message}")]
    JobPanicked {
        /// The panic message.
        message: String,
    },
    /// The executor could not start a thread, or went away before reporting the job.
    #[error("executor: {detail}")]
    Executor {
        /// What happened.
        detail: String,
    },
    /// Reading a plugin directory failed.
    #[error("reading plugin directory: {error} ({})", path.display())]
    Io {
        /// The I/O error.
        error: std::io::Error,
        /// The directory.
        path: PathBuf,
    },
}

impl HostError {
    /// The plugin (or library) the error is about, when known.
    pub fn plugin(&self) -> Option<&str> {
        use HostError::*;
        match self {
            Open { library, .. }
            | MissingSymbol { library, .. }
            | AbiMismatch { library, .. }
            | BadDescriptor { library, .. } => Some(library),
            WrongKind { plugin, .. }
            | NotFound { plugin, .. }
            | ParamsSyntax { plugin, .. }
            | Module { plugin, .. }
            | Panicked { plugin, .. }
            | Malformed { plugin, .. }
            | Rejected { plugin, .. }
            | Timeout { plugin, .. }
            | Killed { plugin, .. }
            | Crashed { plugin, .. }
            | Ended { plugin, .. }
            | Protocol { plugin, .. }
            | Abandoned { plugin, .. } => Some(plugin),
            BadFileName { .. }
            | JobPanicked { .. }
            | Executor { .. }
            | Io { .. }
            | Spawn { .. }
            | BadPluginFile { .. } => None,
        }
    }
}

/// A host error seen through a core trait: the module's own error keeps its kind; any other
/// failure becomes `Failed` with the host's message (which names the plugin and method).
impl From<HostError> for ModuleError {
    fn from(e: HostError) -> Self {
        let message = e.to_string();
        match e {
            HostError::Module { error, .. } => ModuleError { kind: error.kind, message },
            _ => ModuleError::failed(message),
        }
    }
}

/// The words of a [`HostError::Timeout`] message that mark it as a timeout.
pub const TIMED_OUT: &str = " timed out after ";

/// Whether a failure message (as stored in a result record, where only the text survives)
/// is a plugin call that passed its deadline.
pub fn is_timeout(message: &str) -> bool {
    message.contains(TIMED_OUT)
        && (message.contains("the instance was abandoned") || message.contains("the plugin process was killed"))
}

/// The stderr tail of a crash, as the error message ends with it.
fn tail_text(stderr: &str) -> String {
    if stderr.trim().is_empty() { String::new() } else { format!("; its last stderr lines:\n{stderr}") }
}
