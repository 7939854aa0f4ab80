//! # vlnbound-sensor
//!
//! A ray-cast RGB-D sensor over solid scene geometry: synthetic houses (walls with door gaps,
//! furniture) and annotated real scans (oriented boxes of an object table, floor and ceiling
//! planes per level).
//!
//! - [`SensorScene`]: oriented boxes with instance ids, classes and albedos, plus horizontal
//!   planes; built by [`SensorScene::from_synth_house`] or [`SensorScene::from_object_table`]
//!   (see [`real`] for levels and walls of real scans).
//! - [`Sensor::render_turn`]: a full turn of pinhole frames at a viewpoint, as detector-facing
//!   [`vlnbound_core::SensorFrame`]s plus ground truth ([`FrameTruth`]) kept apart.
//! - [`SensorConfig`]: resolution, field of view, frames per turn, elevations, range, the depth
//!   noise model ([`DepthNoise`]) and its seed.
//! - [`write_pngs`], [`write_npz`] (and [`read_npz`]): output for people and for Python tools.
//! - [`visible_objects`]: the objects a turn sees with enough pixels; [`backproject`]: depth to
//!   world points.
//! - [`fuse_turn`], [`gt_scene`], [`predictions_from_detections`]: perception-eval ground truth
//!   fused from the instance images, and predictions from detections (masks from boxes).
//!
//! Architecture Invariant: output is deterministic. Frames render in parallel, but every noise
//! stream is seeded from (seed, scan, viewpoint, frame index) with a stable hash, so a turn is
//! byte-identical whatever the number of threads.
#![deny(missing_docs)]

mod bins;
mod camera;
mod color;
mod config;
mod error;
mod ground_truth;
mod noise;
mod npz;
mod png_out;
pub mod real;
mod render;
mod scene;
mod visible;
mod zip;

pub use camera::{BackprojectedPoint, PinholeIntrinsics, backproject, world_from_camera};
pub use config::{DepthNoise, MAX_FRAMES_PER_TURN, MAX_IMAGE_SIDE_PX, RedwoodNoise, SensorConfig};
pub use error::SensorError;
pub use ground_truth::{
    ClassTable, ClassVocabulary, ConvertedPredictions, DEFAULT_VOXEL_M, FusedPoints, GtViewpoint, MASK_MARGIN_M,
    fuse_turn, fuse_turns, gt_scene, mask_from_box, predictions_from_detections,
};
pub use npz::{NpyArray, read_npz, write_arrays_npz, write_npz};
pub use png_out::write_pngs;
pub use render::{FrameTruth, Sensor, Turn, boxes_in_range};
pub use scene::{
    HorizontalPlane, Instance, Level, MIN_CAMERA_HEIGHT_M, NO_RETURN, OPEN_CLASSES, SensorScene, Solid, is_open_class,
};
pub use visible::{InstancePixels, instance_pixel_counts, visible_objects};
