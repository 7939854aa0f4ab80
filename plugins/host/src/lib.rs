//! # vlnbound-plugin-host
//!
//! Finds, loads and calls plugins through the C ABI of `vlnbound-plugin-sdk`, and never
//! crashes on a bad one: a library that is not a plugin, lacks a symbol or speaks another ABI
//! version is refused with an error naming it; a panic, malformed data or an error inside a
//! call comes back as a [`HostError`] naming the plugin and method; a call that hangs is cut
//! off by the [`exec`] watchdog, which fails the job and replaces the worker.
//!
//! - [`SearchPath`]: where plugins are found; [`PluginLibrary`]: one loaded library.
//! - [`PluginPerception`], [`PluginPlanner`], [`PluginNavigator`], [`PluginVocabulary`]: loaded
//!   instances behind the core traits.
//! - [`exec::Executor`]: worker pool with per-call deadlines.
//! - [`conformance`]: the suite every perception plugin passes (`vlnbound plugins check`).
//! - [`process`]: plugins in their own process: commands in any language speaking
//!   `plugins/PROTOCOL.md`, and libraries isolated in a worker child ([`Isolation`]).
#![deny(missing_docs)]

pub mod conformance;
mod error;
pub mod exec;
mod input_cache;
mod instance;
mod library;
mod modules;
pub mod output_check;
mod params;
pub mod process;
mod search;
mod transport;

pub use error::{HostError, TIMED_OUT, is_timeout};
pub use exec::{ExecOptions, Executor, JobHandle};
pub use input_cache::DEFAULT_FRAME_SLOTS;
pub use instance::{HOST_FEATURES, InstanceOptions};
pub use library::{PluginLibrary, check_manifest, library_name};
pub use modules::{
    NavigatorCalls, PlannerCalls, PluginModule, PluginNavigator, PluginPerception, PluginPlanner, PluginVocabulary,
    StatefulKind,
};
pub use params::{params_from_toml, params_from_toml_str};
pub use process::{CommandSpec, Isolation};
pub use search::{DESCRIBE_TIMEOUT, Found, PLUGIN_PATH_ENV, SearchPath, open, open_within};
pub use vlnbound_plugin_sdk::abi::ABI_VERSION;
pub use vlnbound_plugin_sdk::{Control, Inputs, Manifest, ParamSpec, PluginKind, Quantity};
