//! # vlnbound-ideal-drift
//!
//! The `ideal-drift` perception plugin: ideal boxes translated so that each one's IoU with its
//! ideal box equals a target `phi` (the paper's "bounding box drift", Section III-D).
//!
//! - [`calibrate`]: the drift magnitude for a target IoU (closed form + safeguarded Newton).
//! - [`signs`]: the per-object sign vector from a seeded RNG.
//! - [`IdealDrift`]: the [`Perception`](vlnbound_plugin_sdk::core::Perception) module, exported
//!   as a plugin.
//!
//! See README.md for the parameters and the conventions at `phi = 0` and for degenerate boxes.
#![deny(missing_docs)]

pub mod calibrate;
mod drift;
mod params;
pub mod signs;

pub use drift::{DriftedBox, IdealDrift, drift_box};
pub use params::{DriftAxes, DriftParams, PLUGIN_NAME, manifest};

vlnbound_plugin_sdk::export_perception!(IdealDrift);
