//! # vlnbound-core
//!
//! The core model of vlnbound: everything the harness, the adapters and the plugins share, with
//! no I/O and few dependencies (nalgebra, serde, thiserror).
//!
//! - [`geometry`]: oriented and axis-aligned boxes and their exact 3D IoU.
//! - [`graph`]: the navigation graph (viewpoints, Euclidean edges, cached shortest paths).
//! - [`episode`]: episodes, trajectories and predictions.
//! - [`objects`]: per-scan object tables (the ideal observations).
//! - [`perception`]: what a perception module receives (ideal objects or sensor frames) and returns.
//! - [`bipartite`]: the temporal-object bipartite graph and its matching scores (Algorithm 1).
//! - [`metrics`]: the R2R metrics (NE, SR, OSR, TL, SPL, nDTW, SDTW, CLS).
//! - [`text`]: label and instruction normalisation shared by every module.
//! - [`tsv`]: the tab-separated table reader (label tables, vocabulary tables).
//! - [`hash`]: stable FNV-1a hashing (RNG seeds from explicit inputs, fast string-keyed maps).
//! - [`heading`]: heading arithmetic in the Matterport convention (wrap-around, differences).
//! - [`modules`]: the traits the system turns on: [`Perception`], [`Planner`], [`Navigator`],
//!   [`VocabularyMapper`].
//!
//! Frames and units: positions are in the Matterport world frame (metres, z up); headings are
//! radians, measured clockwise from the +y axis as in the Matterport3D simulator
//! (`heading = atan2(dx, dy)`).
#![deny(missing_docs)]

pub mod bipartite;
pub mod episode;
mod error;
pub mod geometry;
pub mod graph;
pub mod hash;
pub mod heading;
pub mod metrics;
pub mod modules;
pub mod objects;
pub mod perception;
pub mod text;
pub mod tsv;

pub use bipartite::{MatchScores, TemporalObjectGraph};
pub use episode::{Episode, Prediction, Split, Trajectory, TrajectoryPoint};
pub use error::CoreError;
pub use geometry::{Aabb, OrientedBox};
pub use graph::NavGraph;
pub use heading::heading_of;
pub use modules::{
    Candidate, Decision, EpisodeContext, FrameSource, ModuleError, Navigator, NavigatorInput, NavigatorOutput,
    Perception, Planner, PlannerInput, Skill, Subgoal, VocabularyMapper,
};
pub use objects::{BoxProvenance, ObjectTable, SceneObject};
pub use perception::{Detection, Frames, Observation, PerceptionInput, SensorFrame};
