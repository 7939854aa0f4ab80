//! # vlnbound-onnx-detector
//!
//! The `onnx-detector` perception plugin: a real detector in the loop, shaped like ESAM
//! (Xu et al., "Embodied SAM") but small enough to train and run on CPUs. Per viewpoint it
//! reads the sensor turn (never the ground truth), and:
//!
//! 1. samples each frame on a pixel grid, back-projects it into the world and computes the
//!    per-point features, local and per superpoint ([`features`]);
//! 2. runs the ONNX model (the per-point class and its score, [`model`]) through ONNX Runtime,
//!    loaded at run time from `$ORT_DYLIB_PATH`; the model's vocabulary, classes and
//!    preprocessing constants come from its metadata ([`contract`], CONTRACT.md);
//! 3. groups each frame's points into instances by class and depth continuity, merges them
//!    across the turn's frames and then across the episode's time nodes: overlap x class
//!    agreement, Hungarian assignment, count-weighted averaging, top-K ([`instances`]);
//! 4. caches each viewpoint's instances by model, parameters and frames ([`cache`]).
//!
//! Labels are in the model's vocabulary (`scannet20`, `scannet200`); the agent maps them onto
//! the navigation vocabulary with the vocab-mapper. See README.md for the parameters.
#![deny(missing_docs)]

pub mod cache;
pub mod contract;
mod detector;
pub mod features;
mod grid;
pub mod hungarian;
pub mod instances;
pub mod model;
mod params;

pub use detector::{OnnxDetector, manifest};
pub use params::{DetectorParams, PLUGIN_NAME};

vlnbound_plugin_sdk::export_perception!(OnnxDetector);
