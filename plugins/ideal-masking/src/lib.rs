//! # vlnbound-ideal-masking
//!
//! The `ideal-masking` perception plugin: the ideal objects of each viewpoint in a fixed order,
//! truncated to `K = round(rho * N)` (the paper's missed detections for the slow planner,
//! Section III-C). Fixed orders make the kept sets nested: a smaller `rho` keeps a prefix of
//! what a larger one keeps.
//!
//! - [`order`]: the orderings (`instruction-first`, `distance`, `random`) and the rounding of `K`.
//! - [`IdealMasking`]: the [`Perception`](vlnbound_plugin_sdk::core::Perception) module,
//!   exported as a plugin.
//!
//! See README.md for the parameters and the rounding rule.
#![deny(missing_docs)]

mod masking;
pub mod order;
mod params;

pub use masking::IdealMasking;
pub use params::{MaskOrder, MaskingParams, PLUGIN_NAME, manifest};

vlnbound_plugin_sdk::export_perception!(IdealMasking);
