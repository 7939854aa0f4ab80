//! # vlnbound-vocab-mapper
//!
//! The `vocab-mapper` vocabulary plugin: maps detector vocabularies (ScanNet20, ScanNet200,
//! NYU40, mpcat40, raw Matterport categories) and instruction words onto the navigation
//! vocabulary, the ~100 object terms a navigator looks for (door, stairs, table, sofa, ...).
//!
//! - [`tables`]: the tables, embedded from `data/` at build time (the `.so` is self-contained).
//! - [`core_vocabulary`]: the terms ranked by R2R train mentions, for the `core_k` parameter.
//! - [`VocabMapper`]: the [`VocabularyMapper`](vlnbound_plugin_sdk::core::VocabularyMapper),
//!   exported as a plugin.
//!
//! See README.md for the vocabularies, the rules and how the tables are derived.
#![deny(missing_docs)]

pub mod core_vocabulary;
mod mapper;
pub mod tables;

pub use mapper::{PLUGIN_NAME, Params, TABLE_VOCABULARIES, Unknown, VOCABULARIES, VocabMapper, manifest};

vlnbound_plugin_sdk::export_vocabulary!(VocabMapper);
