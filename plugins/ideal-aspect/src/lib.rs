//! # vlnbound-ideal-aspect
//!
//! The `ideal-aspect` perception plugin: box proportions distorted at a fixed centre, rotation
//! and volume, by a given factor or by the factor that makes each box's IoU with its input box
//! equal a target `phi` (the aspect-ratio errors the paper's ESAM study blames for the
//! fast navigator's remaining gap, "Practical Perception Model Analysis").
//!
//! - [`distort`]: the distortion, its closed-form IoU, and the factor for a target IoU.
//! - [`IdealAspect`]: the [`Perception`](vlnbound_plugin_sdk::core::Perception) module, exported
//!   as a plugin.
//!
//! See README.md for the parameters, the choice of axis and how it stacks after other stages.
#![deny(missing_docs)]

mod aspect;
pub mod distort;
mod params;

pub use aspect::IdealAspect;
pub use distort::{DistortedBox, distort_box};
pub use params::{AspectAxis, AspectParams, Direction, FACTOR_RANGE, MIN_TARGET_IOU, PLUGIN_NAME, manifest};

vlnbound_plugin_sdk::export_perception!(IdealAspect);
