//! Running experiments: episode selection, the parallel runner, the journal, resume, shards.

pub mod journal;
pub mod record;

pub use record::{ResultRecord, RunKey, TimingRecord};
