//! # vlnbound-perception-eval
//!
//! Perception metrics computed exactly as mmdetection3d 1.4.0 computes them, so a detector
//! measured here can be compared with published numbers:
//!
//! - ScanNet instance AP, AP@50 and AP@25 over per-point instance masks
//!   (`evaluate_semantic_instance.py` as `instance_seg_eval` calls it), per class or
//!   class-agnostic;
//! - indoor box AP@25 and AP@50 over axis-aligned boxes (`indoor_eval`, 'area' mode);
//! - the paper's instance box IoU (per GT instance, the best same-class predicted box).
//!
//! Inputs are a ground-truth file and a predictions file (JSON, see the crate README), read
//! with [`GroundTruth::from_path`] and [`Predictions::from_path`]; [`evaluate`] checks that the
//! two agree and returns a [`PerceptionReport`]. The README lists where our results may differ
//! from mmdet3d (tie order in box AP, box IoU in f64).
#![deny(missing_docs)]

mod box_ap;
mod error;
mod evaluate;
mod format;
mod geometry;
mod instance_ap;
mod instance_match;
mod numpy;
mod report;
mod validate;

pub use error::PerceptionEvalError;
pub use evaluate::evaluate;
pub use format::{ClassEntry, GroundTruth, GtScene, PredInstance, PredScene, Predictions};
pub use geometry::{AxisBox, box_iou};
pub use instance_ap::overlap_thresholds;
pub use report::{BoxClassAp, BoxReport, Counts, EvalOptions, InstanceApReport, InstanceClassAp, PerceptionReport};
