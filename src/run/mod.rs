//! Running experiments: the world (episodes and scenes), module construction, the parallel
//! runner on the plugin host's executor, the crash-safe journal, resume, shards and merge.

mod envexpand;
pub mod frames;
mod job;
pub mod journal;
mod merge;
pub mod modules;
pub mod output;
mod progress;
pub mod record;
mod runner;
mod schedule;
pub mod synthetic;
pub mod visible;
pub mod world;

pub use merge::merge;
pub use output::{RunDir, RunManifest, Shard};
pub use record::{ResultRecord, RunKey, TimingRecord};
pub use runner::{RunOptions, RunReport, run};
pub use world::{ExperimentEpisodes, Geometry};
