//! # vlnbound-esam-replay
//!
//! The `esam-replay` perception plugin: replays 3D detections recorded offline, per scan and
//! viewpoint, from ESAM (xuxw98/ESAM) run in Habitat on Matterport, or from any other detector,
//! so that a lab's real detector results run through the same harness as the simulated arms.
//!
//! - [`parse_json`]: the JSON format, `<dir>/<scan>.json`.
//! - [`parse_npz`]: the NPZ format, `<dir>/<scan>.npz` as numpy writes it, with the string
//!   tables in the sidecar `<dir>/<scan>.npz.json`; [`npy`] reads its arrays.
//! - [`EsamReplay`]: the [`Perception`](vlnbound_plugin_sdk::core::Perception) module, exported
//!   as a plugin: per call, the recorded detections of the call's (scan, viewpoint) as
//!   axis-aligned boxes in world metres, in the recording's vocabulary.
//!
//! See README.md for both formats (with a worked example), the parameters, and the converter
//! from ESAM's per-scene output, `scripts/esam/convert_esam_output.py`.
#![deny(missing_docs)]

mod error;
mod json;
pub mod npy;
mod npz;
mod params;
mod record;
mod replay;

pub use error::ReplayError;
pub use json::parse_json;
pub use npz::{ARRAYS, parse_npz, read_arrays, sidecar_path};
pub use params::{MissingPolicy, PLUGIN_NAME, ReplayParams, manifest};
pub use record::{FORMAT, Recorded, ScanRecord, same_vocabulary};
pub use replay::{EsamReplay, RecordingFile, load, locate};

vlnbound_plugin_sdk::export_perception!(EsamReplay);
