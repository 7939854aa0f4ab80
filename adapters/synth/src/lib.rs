//! # vlnbound-synth
//!
//! The embedded synthetic world: procedurally generated multi-room houses with real geometry
//! (wall slabs with door openings, furniture as oriented boxes sized from annotated scans), a
//! Matterport-like navigation graph, ideal observations by REVERIE's rule plus line of sight,
//! and R2R-style episodes with grammar-generated instructions.
//!
//! [`World::generate`] builds a world in memory from a [`SynthConfig`]; [`World::write`] writes
//! it in the real data's file formats, so every loader, plugin and the harness run on it
//! unchanged. One config gives a byte-identical world on every machine (ChaCha streams per
//! house and purpose; coordinates rounded to 1e-6 as they are generated).
#![deny(missing_docs)]

mod build;
mod catalog;
mod config;
mod error;
mod furnish;
pub mod geometry;
mod house;
mod instruct;
pub mod layout;
pub mod navgraph;
pub mod observe;
pub mod overlap;
mod paths;
mod rng;
mod sizes;
mod world;
mod write;

pub use config::{MAX_HOUSES, MAX_PATHS_PER_HOUSE, SynthConfig};
pub use error::SynthError;
pub use geometry::{Colliders, Door, HouseGeometry, Room};
pub use house::{CAMERA_HEIGHT_M, House, RayHit, Surface, Viewpoint};
pub use layout::RoomKind;
pub use paths::{MAX_PATH_M, MAX_PATH_VIEWPOINTS, MIN_PATH_M, MIN_PATH_VIEWPOINTS, SynthPath};
pub use sizes::{CategorySize, Quartiles, category_sizes};
pub use world::World;
pub use write::WRITTEN_SPLITS;
