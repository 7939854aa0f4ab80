//! Running experiments: the world (episodes and scenes), the parallel runner, the journal,
//! resume and shards.

pub mod journal;
pub mod record;
pub mod synthetic;
pub mod world;

pub use record::{ResultRecord, RunKey, TimingRecord};
pub use world::World;
