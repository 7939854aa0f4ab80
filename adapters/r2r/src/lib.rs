//! # vlnbound-r2r
//!
//! Real data for vlnbound: R2R episodes, Matterport3D connectivity graphs, predictions in the
//! R2R submission format, evaluation with the official semantics, data-directory checks, the
//! label tables, and per-scan object tables for the ideal observations. Every error names the
//! file and the item at fault.
//!
//! - [`connectivity`]: `mp3d/connectivity/<scan>_connectivity.json` into a [`NavGraph`](vlnbound_core::NavGraph).
//! - [`episodes`]: `r2r/R2R_<split>.json` into one [`Episode`](vlnbound_core::Episode) per instruction.
//! - [`predictions`]: the submission format, strict and official-lenient.
//! - [`dataset`]: a split with the graphs of its scans; [`resolve_data_dir`].
//! - [`evaluate`](mod@evaluate): scoring a submission as the official evaluation does.
//! - [`check`]: verifying a whole data directory.
//! - [`labels`]: the label tables (Matterport / ScanNet raw labels to NYU40 and mpcat40, class lists).
//! - [`objects`]: per-scan object tables (the ideal observations).
#![deny(missing_docs)]

pub mod check;
pub mod connectivity;
pub mod dataset;
pub mod episodes;
mod error;
pub mod evaluate;
pub mod labels;
pub mod objects;
pub mod predictions;

pub use dataset::{DATA_ENV, Dataset, resolve_data_dir};
pub use error::R2rError;
pub use evaluate::{Evaluation, evaluate};
pub use predictions::{Submission, read_predictions, read_submission, write_predictions};
