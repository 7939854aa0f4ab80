//! # vlnbound-ideal-false-positives
//!
//! The `ideal-false-positives` perception plugin: the input detections plus spurious ones, at a
//! Poisson rate per viewpoint or a ratio of the true objects, with labels from the viewpoint's
//! label frequencies, a vocabulary or a confusion table, plausible sizes, and plausible support
//! (the floor near the camera, or next to or on top of real objects). The paper's ESAM study
//! names false positives as the slow planner's remaining gap, which `ideal-masking` (missed
//! detections only) does not model.
//!
//! - [`draw`]: the count and the labels of one viewpoint.
//! - [`place`]: sizes and placement.
//! - [`tables`]: the confusion and size table files.
//! - [`IdealFalsePositives`]: the [`Perception`](vlnbound_plugin_sdk::core::Perception) module,
//!   exported as a plugin.
//!
//! False positives carry no `object_id` and overlap every input object with IoU below the
//! audit's match threshold, so the perception audit counts them as unmatched detections. In a
//! chain this stage goes last (a chain drops detections without an `object_id` between stages).
//! See README.md for the parameters and the choices behind sizes and support.
#![deny(missing_docs)]

pub mod draw;
mod error;
mod module;
mod params;
pub mod place;
pub mod tables;

pub use error::FalsePositivesError;
pub use module::IdealFalsePositives;
pub use params::{
    FalsePositiveParams, LabelSource, MAX_FLOOR_DISTANCE_M, MAX_MEAN_PER_VIEWPOINT, MAX_RATIO, PLUGIN_NAME, Rate,
    SizeSource, Support, manifest,
};

vlnbound_plugin_sdk::export_perception!(IdealFalsePositives);
