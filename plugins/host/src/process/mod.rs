//! Plugins in their own process (`plugins/PROTOCOL.md`): command plugins in any language, and
//! libraries isolated in a worker child (`isolation = "process"`).
//!
//! One process is one instance. A call's deadline is enforced on the pipes (see [`io`]): a
//! process that does not answer in time is killed, so no thread is abandoned; a process that
//! dies (a segfault, an abort, the memory limit) fails the call with its signal and the last
//! lines of its stderr. The harness drops a module whose episode failed, which ends its process;
//! the next episode starts a fresh one.

mod child;
mod io;
mod launch;
pub mod worker;

use std::sync::Mutex;
use std::time::Duration;

use serde::Serialize;
use serde::de::DeserializeOwned;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::core::{ModuleError, Observation};
use vlnbound_plugin_sdk::process::{
    CallRef, Encoding, HOST_PROCESS_FEATURES, HostMessage, JsonObserveRequest, PluginMessage, ProcessDescriptor,
};
use vlnbound_plugin_sdk::wire::{self, ObserveRequestRef};
use vlnbound_plugin_sdk::{Manifest, ParamType};

pub(crate) use child::Child;
pub(crate) use launch::Launch;
pub use launch::{CommandSpec, PLUGIN_FILE_SUFFIX, plugin_file_name};

use crate::{HostError, InstanceOptions, PluginLibrary};

/// The environment variable naming the worker program for isolated libraries (run as
/// `PROGRAM plugin-worker LIBRARY`); by default the running executable (`vlnbound`).
pub const WORKER_ENV: &str = "VLNBOUND_PLUGIN_WORKER";

/// The argument that makes the worker program serve a library.
pub const WORKER_ARG: &str = "plugin-worker";

/// Where a plugin's instances run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Isolation {
    /// In the host process (the default for libraries): the fastest calls, but a crash in the
    /// library ends the run.
    #[default]
    InProcess,
    /// In a child process per instance (always so for command plugins).
    Process,
}

/// Starts a command plugin's process only to read its kind and manifest.
pub(crate) fn describe(spec: &CommandSpec, timeout: Duration) -> Result<(ProcessDescriptor, String), HostError> {
    let launch = Launch::command(spec, None);
    let mut child = Child::start(&launch, &spec.command_line(), timeout)?;
    let header = serde_json::to_vec(&HostMessage::Describe).map_err(|e| protocol(spec, e.to_string()))?;
    let (answer, _) = child.exchange("describe", &header, &[], timeout)?;
    let descriptor: ProcessDescriptor = child.json_value("describe", answer)?;
    Ok((descriptor, child.sdk.clone()))
}

fn protocol(spec: &CommandSpec, detail: String) -> HostError {
    HostError::Protocol { plugin: spec.command_line(), method: "describe", detail }
}

/// An instance in a plugin process.
pub(crate) struct ProcessInstance {
    library: PluginLibrary,
    child: Mutex<Child>,
    encoding: Encoding,
    call_timeout: Duration,
}

impl ProcessInstance {
    /// Starts the process of `library` (its command, or the worker) and creates the instance.
    pub(crate) fn create(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        let launch = library.launch(options)?;
        if library.command().is_some() {
            // A library checks its parameters itself (the Rust SDK); a command's are checked
            // here too, so every language gets the same errors.
            check_params(library.manifest(), params)?;
        }
        let mut child = Child::start(&launch, library.name(), options.call_timeout)?;
        let create = HostMessage::Create {
            params: params.clone(),
            features: HOST_PROCESS_FEATURES.iter().map(|s| s.to_string()).collect(),
        };
        let header = serde_json::to_vec(&create).map_err(|e| HostError::Rejected {
            plugin: library.name().into(),
            method: "create",
            detail: format!("cannot encode parameters: {e}"),
        })?;
        let (answer, _) = child.exchange("create", &header, &[], options.call_timeout)?;
        child.json_value::<()>("create", answer)?;
        Ok(Self {
            library: library.clone(),
            encoding: child.encoding,
            child: Mutex::new(child),
            call_timeout: options.call_timeout,
        })
    }

    /// The plugin.
    pub(crate) fn library(&self) -> &PluginLibrary {
        &self.library
    }

    /// Sends one request and decodes its answer, holding the pipe once for both.
    fn request<Resp: DeserializeOwned>(
        &self,
        method: &'static str,
        header: &[u8],
        payload: &[u8],
    ) -> Result<Resp, HostError> {
        let mut child = self.child.lock().unwrap_or_else(|p| p.into_inner());
        let (answer, payload) = child.exchange(method, header, payload, self.call_timeout)?;
        match (self.encoding, answer) {
            (Encoding::Json, answer) => child.json_value(method, answer),
            (Encoding::Postcard, PluginMessage::Ok { .. }) => wire::decode(&payload)
                .map_err(|detail| HostError::Malformed { plugin: self.library.name().into(), method, detail }),
            (Encoding::Postcard, answer) => Err(child.error_of(method, answer)),
        }
    }

    /// Calls `method` with `request`.
    pub(crate) fn call<Req: Serialize, Resp: DeserializeOwned>(
        &self,
        method: Method,
        request: &Req,
    ) -> Result<Resp, HostError> {
        let name = method.name();
        let rejected =
            |detail: String| HostError::Rejected { plugin: self.library.name().into(), method: name, detail };
        match self.encoding {
            Encoding::Json => {
                let header = serde_json::to_vec(&CallRef::new(name, request)).map_err(|e| rejected(e.to_string()))?;
                self.request(name, &header, &[])
            }
            Encoding::Postcard => {
                let payload = wire::encode(request).map_err(rejected)?;
                self.request(name, postcard_call_header(method), &payload)
            }
        }
    }

    /// Calls `observe`: in JSON, the frames' pixels go as blobs of the payload.
    pub(crate) fn observe(&self, request: &ObserveRequestRef<'_>) -> Result<Observation, HostError> {
        if self.encoding == Encoding::Postcard {
            return self.call(Method::Observe, request);
        }
        let mut payload = Vec::new();
        let json = JsonObserveRequest::new(request, &mut payload);
        let header = serde_json::to_vec(&CallRef::new("observe", &json)).map_err(|e| HostError::Rejected {
            plugin: self.library.name().into(),
            method: "observe",
            detail: e.to_string(),
        })?;
        self.request("observe", &header, &payload)
    }
}

/// The constant header of a postcard call.
fn postcard_call_header(method: Method) -> &'static [u8] {
    match method {
        Method::Reset => br#"{"type":"call","method":"reset"}"#,
        Method::Observe => br#"{"type":"call","method":"observe"}"#,
        Method::Plan => br#"{"type":"call","method":"plan"}"#,
        Method::Step => br#"{"type":"call","method":"step"}"#,
        Method::Map => br#"{"type":"call","method":"map"}"#,
    }
}

/// The manifest's rules for a parameter table: an object (or nothing), no unknown key, every
/// value of its parameter's type.
pub(crate) fn check_params(manifest: &Manifest, params: &serde_json::Value) -> Result<(), HostError> {
    let plugin = manifest.name.clone();
    let fail = |message: String| HostError::Module {
        plugin: plugin.clone(),
        method: "create",
        error: ModuleError::bad_parameters(message),
    };
    let table = match params {
        serde_json::Value::Null => return Ok(()),
        serde_json::Value::Object(t) => t,
        other => return Err(fail(format!("parameters must be a table, not `{other}`"))),
    };
    for (key, value) in table {
        let Some(spec) = manifest.params.iter().find(|p| &p.name == key) else {
            let known: Vec<&str> = manifest.params.iter().map(|p| p.name.as_str()).collect();
            let known = if known.is_empty() { "none".to_string() } else { known.join(", ") };
            return Err(fail(format!("unknown parameter `{key}` (its parameters: {known})")));
        };
        if !spec.ty.admits(value) {
            return Err(fail(format!("parameter `{key}`: expected {}, got `{value}`", type_words(spec.ty))));
        }
    }
    Ok(())
}

fn type_words(ty: ParamType) -> &'static str {
    match ty {
        ParamType::Bool => "true or false",
        ParamType::Integer => "a whole number",
        ParamType::Float => "a number",
        ParamType::String => "a string",
        ParamType::List => "a list",
        ParamType::Table => "a table",
    }
}

/// The worker program and its leading arguments: `options.worker`, else [`WORKER_ENV`], else
/// the running executable with [`WORKER_ARG`].
pub(crate) fn worker_command(options: &InstanceOptions) -> Result<Vec<std::ffi::OsString>, HostError> {
    if let Some(w) = options.worker.as_ref().filter(|w| !w.is_empty()) {
        return Ok(w.clone());
    }
    let program = match std::env::var_os(WORKER_ENV).filter(|v| !v.is_empty()) {
        Some(p) => p,
        None => std::env::current_exe()
            .map_err(|e| HostError::Executor { detail: format!("cannot find the worker program: {e}") })?
            .into_os_string(),
    };
    Ok(vec![program, WORKER_ARG.into()])
}
