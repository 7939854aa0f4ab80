//! The run directory: its manifest and the canonical result files.
//!
//! ```text
//! <dir>/run.json              what ran: resolved experiment, config and episode hashes, shard
//! <dir>/episodes.json         the ordered instruction ids
//! <dir>/results.partial.jsonl journal, completion order (resume reads it)
//! <dir>/timing.partial.jsonl  journal of latencies
//! <dir>/results.jsonl         canonical: arm order, then seed, then episode order
//! <dir>/timing.jsonl          the same order, latencies only
//! <dir>/steps.jsonl           per-step records (with `record_steps = true`)
//! <dir>/preds/<arm>.seed<k>.json  R2R submissions
//! <dir>/summary.json          the analyses
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use vlnbound_core::Prediction;
use vlnbound_r2r::json::{write_atomic, write_json_atomic};

use super::{ResultRecord, RunKey, TimingRecord};
use crate::HarnessError;
use crate::analysis::Analysis;
use crate::config::Experiment;

/// A deterministic slice of the episodes: those whose index `i` has `i % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected i/n, e.g. 0/4"))?;
        let index: usize = i.trim().parse().map_err(|_| format!("`{s}`: `{i}` is not a shard index"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("`{s}`: `{n}` is not a shard count"))?;
        if count == 0 || index >= count {
            return Err(format!("`{s}`: expected 0 <= i < n"));
        }
        Ok(Self { index, count })
    }
}

impl Shard {
    /// Whether episode `i` belongs to this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// `run.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunManifest {
    /// The vlnbound version that wrote it.
    pub vlnbound_version: String,
    /// The fully resolved experiment.
    pub experiment: Experiment,
    /// SHA-256 of the resolved experiment (source path and output directory excluded).
    pub config_hash: String,
    /// SHA-256 of the split and the ordered instruction ids.
    pub episode_hash: String,
    /// Where the episodes came from.
    pub source: String,
    /// Episodes in the (unsharded) list.
    pub episodes: usize,
    /// The shard this directory holds, if any.
    pub shard: Option<Shard>,
}

/// The hash that decides whether two runs are the same experiment.
pub fn config_hash(exp: &Experiment) -> String {
    let mut v = serde_json::to_value(exp).unwrap_or(serde_json::Value::Null);
    if let Some(o) = v.as_object_mut() {
        o.remove("source");
        o.remove("output_dir");
    }
    let bytes = serde_json::to_vec(&v).unwrap_or_default();
    Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Paths inside a run directory.
#[derive(Debug, Clone)]
pub struct RunDir {
    /// The directory.
    pub dir: PathBuf,
}

impl RunDir {
    /// `run.json`.
    pub fn manifest(&self) -> PathBuf {
        self.dir.join("run.json")
    }
    /// `episodes.json`.
    pub fn episodes(&self) -> PathBuf {
        self.dir.join("episodes.json")
    }
    /// The results journal.
    pub fn journal(&self) -> PathBuf {
        self.dir.join("results.partial.jsonl")
    }
    /// The timing journal.
    pub fn timing_journal(&self) -> PathBuf {
        self.dir.join("timing.partial.jsonl")
    }
    /// Canonical results.
    pub fn results(&self) -> PathBuf {
        self.dir.join("results.jsonl")
    }
    /// Canonical timings.
    pub fn timing(&self) -> PathBuf {
        self.dir.join("timing.jsonl")
    }
    /// Per-step records.
    pub fn steps(&self) -> PathBuf {
        self.dir.join("steps.jsonl")
    }
    /// The analyses.
    pub fn summary(&self) -> PathBuf {
        self.dir.join("summary.json")
    }
    /// The predictions of one arm and seed.
    pub fn predictions(&self, arm: &str, seed: u64) -> PathBuf {
        self.dir.join("preds").join(format!("{}.seed{seed}.json", file_safe(arm)))
    }

    /// Reads `run.json`.
    pub fn read_manifest(&self) -> Result<RunManifest, HarnessError> {
        let p = self.manifest();
        let bytes = std::fs::read(&p).map_err(|e| HarnessError::io(&p, e))?;
        serde_json::from_slice(&bytes).map_err(|e| HarnessError::RunDir { path: p, message: format!("not a run manifest: {e}") })
    }
}

/// An arm name as a file name: anything but letters, digits, `.`, `_`, `-` becomes `_`.
pub fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
}

/// Orders records canonically: arm order of the experiment, then seed order, then episode order.
pub fn canonical_order<'a, T>(exp: &Experiment, episode_ids: &[String], records: &'a BTreeMap<RunKey, T>) -> Vec<&'a T> {
    let mut out = Vec::with_capacity(records.len());
    for arm in &exp.arms {
        for &seed in &exp.seeds {
            for id in episode_ids {
                let key = RunKey { arm: arm.name.clone(), seed, instr_id: id.clone() };
                if let Some(r) = records.get(&key) {
                    out.push(r);
                }
            }
        }
    }
    out
}

/// Writes the canonical results, timings, predictions and summary of a complete run.
pub fn write_outputs(
    dir: &RunDir,
    exp: &Experiment,
    episode_ids: &[String],
    results: &BTreeMap<RunKey, ResultRecord>,
    timings: &BTreeMap<RunKey, TimingRecord>,
    analysis: &Analysis,
) -> Result<(), HarnessError> {
    let io = |p: &Path, e: vlnbound_r2r::R2rError| HarnessError::RunDir { path: p.to_path_buf(), message: e.to_string() };
    let ordered = canonical_order(exp, episode_ids, results);
    let bytes = super::journal::to_json_lines(ordered.iter().copied())?;
    write_atomic(&dir.results(), &bytes).map_err(|e| io(&dir.results(), e))?;
    let ordered_t = canonical_order(exp, episode_ids, timings);
    let bytes = super::journal::to_json_lines(ordered_t.iter().copied())?;
    write_atomic(&dir.timing(), &bytes).map_err(|e| io(&dir.timing(), e))?;
    for arm in &exp.arms {
        for &seed in &exp.seeds {
            let preds: Vec<Prediction> = episode_ids
                .iter()
                .filter_map(|id| results.get(&RunKey { arm: arm.name.clone(), seed, instr_id: id.clone() }))
                .map(ResultRecord::prediction)
                .collect();
            let p = dir.predictions(&arm.name, seed);
            write_json_atomic(&p, &preds).map_err(|e| io(&p, e))?;
        }
    }
    write_json_atomic(&dir.summary(), analysis).map_err(|e| io(&dir.summary(), e))
}
