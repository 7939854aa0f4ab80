//! # vlnbound-plugin-sdk
//!
//! Write a vlnbound module (perception, planner, navigator or vocabulary mapper) as a shared
//! library that the harness loads at run time. Plugins depend on this crate only; it
//! re-exports the core model as [`core`].
//!
//! A plugin author implements the core trait in plain Rust, plus [`PluginInfo`] (a manifest and
//! construction from a parameter table), and adds one export line. Nothing else about the C
//! ABI ([`abi`]) needs to be known: the macros generate the `extern "C"` shims, which decode
//! requests (postcard), catch panics, and encode responses and errors.
//!
//! ```
//! use serde::{Deserialize, Serialize};
//! use vlnbound_plugin_sdk::core::{Detection, ModuleError, Observation, Perception, PerceptionInput};
//! use schemars::JsonSchema;
//! use vlnbound_plugin_sdk::{Manifest, PluginInfo, export_perception, parse_params};
//!
//! /// Keeps the `max_objects` ideal objects nearest to the camera.
//! pub struct Nearest { params: Params }
//!
//! // The manifest's parameter list is derived from this struct: doc comments, types, defaults.
//! #[derive(Deserialize, Serialize, JsonSchema)]
//! #[serde(deny_unknown_fields)]
//! struct Params {
//!     /// How many objects to keep.
//!     #[serde(default = "default_max")]
//!     max_objects: usize,
//! }
//! fn default_max() -> usize { 5 }
//! impl Default for Params {
//!     fn default() -> Self { Self { max_objects: default_max() } }
//! }
//!
//! impl PluginInfo for Nearest {
//!     fn manifest() -> Manifest {
//!         Manifest::new("nearest-doc", env!("CARGO_PKG_VERSION"), "The nearest ideal objects.")
//!             .params_from::<Params>()
//!     }
//!     fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
//!         Ok(Self { params: parse_params("nearest-doc", params)? })
//!     }
//! }
//!
//! impl Perception for Nearest {
//!     fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
//!         let mut objects: Vec<_> = input.ideal.iter().collect();
//!         let distance = |o: &&vlnbound_plugin_sdk::core::SceneObject| (o.bbox.center - input.position_in_world).norm();
//!         objects.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
//!         let detections = objects.into_iter().take(self.params.max_objects).map(Detection::ideal).collect();
//!         Ok(Observation { vocabulary: "matterport-raw".into(), detections })
//!     }
//! }
//!
//! export_perception!(Nearest);
//!
//! assert_eq!(Nearest::manifest().params[0].default, Some(serde_json::json!(5)));
//! // An unknown key is an error naming the plugin and the key.
//! let err = Nearest::from_params(&serde_json::json!({"max_object": 3})).err().unwrap();
//! assert!(err.message.contains("plugin `nearest-doc`") && err.message.contains("`max_object`"));
//! ```
//!
//! Build it with `crate-type = ["cdylib", "rlib"]`; `cargo build` writes `lib<crate>.so`, which
//! `vlnbound plugins list` finds next to the `vlnbound` executable, on `VLNBOUND_PLUGIN_PATH`,
//! or in an experiment's `plugin_dirs`. Keep the file name cargo gives it: the symbols carry the
//! crate name. `vlnbound plugins check <name>` runs the conformance suite on it.
#![deny(missing_docs)]

pub mod abi;
mod export;
pub mod log;
pub mod manifest;
pub mod params;
pub mod process;
pub mod shim;
pub mod wire;

/// The linear-algebra crate of the core types (points, rotations), at the same version.
pub use nalgebra;
/// The schemars the SDK reads parameter structs with ([`Manifest::params_from`]); a plugin
/// without its own dependency derives with `#[schemars(crate = "vlnbound_plugin_sdk::schemars")]`.
pub use schemars;
pub use vlnbound_core as core;

pub use manifest::{Control, CreateRequest, Hello, Inputs, Manifest, PluginDescriptor, PluginKind, Quantity};
pub use params::{ParamSpec, ParamType, bad_param, param_specs, parse_params};

/// What every plugin type provides besides its core trait.
pub trait PluginInfo: Sized {
    /// The plugin's name, version, description and parameters.
    fn manifest() -> Manifest;

    /// Builds an instance from its parameter table (a JSON object; `Null` when the experiment
    /// gives none). Parse it with [`parse_params`] into a `#[serde(deny_unknown_fields)]` struct
    /// so that an unknown key is a `BadParameters` error naming the plugin and the key.
    fn from_params(params: &serde_json::Value) -> Result<Self, core::ModuleError>;
}
