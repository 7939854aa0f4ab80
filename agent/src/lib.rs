//! # vlnbound-agent
//!
//! The navigation agent of vlnbound, written against the core traits only:
//!
//! - [`episode`]: the episode loop ([`run_episode`], [`LoopWorkspace`]) that drives perception,
//!   vocabulary mapping, the temporal-object graph, the slow planner and the fast navigator.
//! - [`navigator`]: the fast navigator's geometry-aware skills (Approach, Through, MoveTo) and
//!   the projection onto the nearest navigable viewpoint.
//! - [`planner`]: offline planners: `landmark` (instruction parsing, the default), `random-walk`
//!   and the reference-path `oracle`.
//! - [`perception`]: ideal perception and the [`PerceptionChain`] that stacks stages.
//! - [`mapper`]: the fallback [`NormalizingMapper`] and the loop's label cache.
//! - [`order`]: the canonical order of detections, which makes every module's decisions
//!   independent of the order perception returns its detections in.
//! - [`scene`]: a scan's graph and object table with per-viewpoint data precomputed.
#![deny(missing_docs)]

pub mod episode;
mod error;
pub mod mapper;
pub mod navigator;
pub mod order;
pub mod perception;
pub mod planner;
pub mod scene;

pub use episode::{EpisodeOutcome, EpisodeRecord, LoopConfig, LoopWorkspace, Modules, run_episode};
pub use error::AgentError;
pub use mapper::NormalizingMapper;
pub use navigator::{NavigatorConfig, SkillNavigator};
pub use perception::{IdealPerception, PerceptionChain};
pub use scene::Scene;
