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
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use vlnbound_core::Prediction;
use vlnbound_io::{write_atomic, write_json_atomic};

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
        let bytes = std::fs::read(&p).map_err(|e| HarnessError::read(&p, e))?;
        serde_json::from_slice(&bytes)
            .map_err(|e| HarnessError::RunDir { path: p, message: format!("not a run manifest: {e}") })
    }
}

/// An arm name as a file name: anything but letters, digits, `.`, `_`, `-` becomes `_`.
pub fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
}

/// Orders records canonically: arm order of the experiment, then seed order, then episode order.
pub fn canonical_order<'a, T>(
    exp: &Experiment,
    episode_ids: &[String],
    records: &'a BTreeMap<RunKey, T>,
) -> Vec<&'a T> {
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

/// Records already serialized (as written to the journals), reused for the canonical files
/// so that nothing is serialized twice.
#[derive(Debug, Default)]
pub struct Lines {
    /// Result lines by key.
    pub results: BTreeMap<RunKey, Vec<u8>>,
    /// Timing lines by key.
    pub timing: BTreeMap<RunKey, Vec<u8>>,
}

/// The records in canonical order as JSON lines, taking the cached line of a key if there is
/// one (serialization is deterministic, so both give the same bytes).
fn lines_in_order<T: Serialize>(
    exp: &Experiment,
    ids: &[String],
    records: &BTreeMap<RunKey, T>,
    cached: &BTreeMap<RunKey, Vec<u8>>,
) -> Result<Vec<u8>, HarnessError> {
    let mut out = Vec::with_capacity(cached.values().map(Vec::len).sum::<usize>() + 1024);
    for arm in &exp.arms {
        for &seed in &exp.seeds {
            for id in ids {
                let key = RunKey { arm: arm.name.clone(), seed, instr_id: id.clone() };
                match (cached.get(&key), records.get(&key)) {
                    (Some(line), _) => out.extend_from_slice(line),
                    (None, Some(r)) => out.extend_from_slice(&super::journal::json_line(r)?),
                    (None, None) => {}
                }
            }
        }
    }
    Ok(out)
}

/// Writes the canonical results, timings, predictions and summary of a complete run.
pub fn write_outputs(
    dir: &RunDir,
    exp: &Experiment,
    episode_ids: &[String],
    results: &BTreeMap<RunKey, ResultRecord>,
    timings: &BTreeMap<RunKey, TimingRecord>,
    lines: &Lines,
    analysis: &Analysis,
) -> Result<(), HarnessError> {
    let bytes = lines_in_order(exp, episode_ids, results, &lines.results)?;
    write_atomic(&dir.results(), &bytes)?;
    let bytes = lines_in_order(exp, episode_ids, timings, &lines.timing)?;
    write_atomic(&dir.timing(), &bytes)?;
    for arm in &exp.arms {
        for &seed in &exp.seeds {
            let preds: Vec<Prediction> = episode_ids
                .iter()
                .filter_map(|id| results.get(&RunKey { arm: arm.name.clone(), seed, instr_id: id.clone() }))
                .map(ResultRecord::prediction)
                .collect();
            let p = dir.predictions(&arm.name, seed);
            // Compact, as R2R submissions usually are (and several times faster to write).
            let bytes = serde_json::to_vec(&preds).map_err(|e| HarnessError::Other(e.to_string()))?;
            write_atomic(&p, &bytes)?;
        }
    }
    Ok(write_json_atomic(&dir.summary(), analysis)?)
}
