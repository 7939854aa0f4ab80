//! An instance wherever it runs: in this process (a library's vtable) or in a plugin process (a
//! command, or an isolated library's worker). The wrappers of `modules` call through this.

use serde::Serialize;
use serde::de::DeserializeOwned;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::core::Observation;
use vlnbound_plugin_sdk::wire::ObserveRequestRef;

use crate::instance::{InstanceOptions, RawInstance};
use crate::process::ProcessInstance;
use crate::{HostError, PluginLibrary};

/// A live instance and its transport.
pub(crate) enum Instance {
    /// In this process.
    Library(RawInstance),
    /// In a child process.
    Process(ProcessInstance),
}

impl Instance {
    /// Creates an instance of `library` where its isolation says.
    pub(crate) fn create(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        if library.runs_in_process() {
            Ok(Instance::Library(RawInstance::create(library, params, options)?))
        } else {
            Ok(Instance::Process(ProcessInstance::create(library, params, options)?))
        }
    }

    /// The plugin's name.
    pub(crate) fn plugin(&self) -> &str {
        self.library().name()
    }

    /// The plugin.
    pub(crate) fn library(&self) -> &PluginLibrary {
        match self {
            Instance::Library(i) => i.library(),
            Instance::Process(i) => i.library(),
        }
    }

    /// Calls `method` with exclusive access (the stateful kinds).
    pub(crate) fn call<Req: Serialize, Resp: DeserializeOwned>(
        &mut self,
        method: Method,
        request: &Req,
    ) -> Result<Resp, HostError> {
        self.call_shared(method, request)
    }

    /// Calls `method` through a shared reference (see `RawInstance::call_shared`; a process
    /// instance serialises its calls on its pipe).
    pub(crate) fn call_shared<Req: Serialize, Resp: DeserializeOwned>(
        &self,
        method: Method,
        request: &Req,
    ) -> Result<Resp, HostError> {
        match self {
            Instance::Library(i) => i.call_shared(method, request),
            Instance::Process(i) => i.call(method, request),
        }
    }

    /// Calls `observe`.
    pub(crate) fn observe(&mut self, request: &ObserveRequestRef<'_>) -> Result<Observation, HostError> {
        match self {
            Instance::Library(i) => i.call_shared(Method::Observe, request),
            Instance::Process(i) => i.observe(request),
        }
    }
}
