//! # vlnbound
//!
//! The harness and the command-line tool of vlnbound. See `ARCHITECTURE.md` for the crate map
//! and the data flow dataset -> perception -> graph -> planner -> navigator -> metrics.
#![deny(missing_docs)]

pub mod analysis;
pub mod config;
mod error;
pub mod exit;
pub mod plot;
pub mod report;
pub mod run;

pub use error::HarnessError;
