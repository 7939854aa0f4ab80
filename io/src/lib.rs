//! # vlnbound-io
//!
//! The file helpers every crate that does I/O shares (core does none): the adapters, the LLM
//! cache and the harness use these, so each invariant has one implementation.
//!
//! - [`atomic`]: atomic writes (a temporary file in the same directory, then a rename), the
//!   harness's "writes are atomic or journaled" invariant.
//! - [`json`]: reading JSON with `file:line:column` errors, and Python's non-finite tokens.
//! - [`lock`]: exclusive directory locks (a run directory has one writer).
//! - [`par`]: a small parallel map over a slice with scoped threads (no pool dependency).
#![deny(missing_docs)]

pub mod atomic;
mod error;
pub mod json;
pub mod lock;
pub mod par;

pub use atomic::{write_atomic, write_json_atomic};
pub use error::IoError;
pub use json::{read_json, read_json_bytes};
pub use lock::{DirLock, LockError};
