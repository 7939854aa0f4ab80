//! The plugin SDK: the versioned C ABI, serialization across it, and the export macro.
//!
//! Plugins depend on this crate only; it re-exports the core model as [`core`].

pub use vlnbound_core as core;
