//! Offline planners: `landmark` (the default), `random-walk` and the reference-path `oracle`.

mod baselines;
pub mod instruction;
pub mod label_ids;
pub mod landmark;
pub mod lexicon;

pub use baselines::{OraclePlanner, RandomWalkConfig, RandomWalkPlanner};
pub use landmark::{LandmarkConfig, LandmarkPlanner, PlanCache};
