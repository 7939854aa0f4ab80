//! # vlnbound-r2r
//!
//! Real data for vlnbound: R2R episodes, Matterport3D connectivity graphs, predictions in the
//! R2R submission format, the label tables, and per-scan object tables for the ideal
//! observations. Every error names the file and the item at fault.
#![deny(missing_docs)]

pub mod connectivity;
mod error;

pub use error::R2rError;
