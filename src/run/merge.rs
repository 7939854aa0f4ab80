//! `vlnbound merge`: joins the shard directories of one experiment into one run directory,
//! identical to what an unsharded run writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vlnbound_io::write_json_atomic;

use super::journal::{Journal, dedup_by_key};
use super::output::{Lines, RunDir, canonical_order, write_outputs};
use super::{ResultRecord, RunKey, TimingRecord};
use crate::HarnessError;
use crate::analysis::{Analysis, analyse};

/// Merges complete shard directories into `out`; returns the analysis and the failed episode
/// runs per arm.
pub fn merge(shards: &[PathBuf], out: &Path) -> Result<(Analysis, Vec<crate::exit::ArmFailures>), HarnessError> {
    let bad = |p: &Path, m: String| HarnessError::RunDir { path: p.to_path_buf(), message: m };
    // Writing into a shard would replace its journal while it is being read (issue 25): refuse
    // an output that is one of the inputs, however it is spelled.
    if let Ok(out_real) = out.canonicalize()
        && let Some(d) = shards.iter().find(|d| d.canonicalize().is_ok_and(|d| d == out_real))
    {
        return Err(bad(
            out,
            format!("is one of the shards being merged ({}): write the merge elsewhere", d.display()),
        ));
    }
    let mut manifests = Vec::new();
    for d in shards {
        let rd = RunDir { dir: d.clone() };
        let m = rd.read_manifest()?;
        let Some(shard) = m.shard else {
            return Err(bad(d, "is not a shard (run.json has no shard); nothing to merge".into()));
        };
        manifests.push((rd, m, shard));
    }
    let (_, first, first_shard) =
        manifests.first().ok_or_else(|| HarnessError::Other("no shard directory given".into()))?;
    let (first, count) = (first.clone(), first_shard.count);
    let mut seen = BTreeMap::new();
    for (rd, m, s) in &manifests {
        if m.config_hash != first.config_hash || m.episode_hash != first.episode_hash || s.count != count {
            return Err(bad(
                &rd.dir,
                format!(
                    "belongs to another run than {} (config, episodes or shard count differ)",
                    manifests[0].0.dir.display()
                ),
            ));
        }
        if let Some(other) = seen.insert(s.index, rd.dir.clone()) {
            return Err(bad(&rd.dir, format!("shard {}/{count} is also in {}", s.index, other.display())));
        }
    }
    let missing: Vec<String> = (0..count).filter(|i| !seen.contains_key(i)).map(|i| format!("{i}/{count}")).collect();
    if !missing.is_empty() {
        return Err(HarnessError::Other(format!(
            "missing shard(s) {}: every shard of the run must be given",
            missing.join(", ")
        )));
    }
    let mut results = Vec::new();
    let mut timings = Vec::new();
    for (rd, _, s) in &manifests {
        if !rd.results().exists() {
            return Err(bad(
                &rd.dir,
                format!(
                    "shard {}/{count} is not finished (no results.jsonl); finish it with `vlnbound run --resume --shard {}/{count}`",
                    s.index, s.index
                ),
            ));
        }
        results.extend(Journal::reopen::<ResultRecord>(&rd.results())?.1);
        timings.extend(Journal::reopen::<TimingRecord>(&rd.timing())?.1);
    }
    let exp = &first.experiment;
    let ids_doc: serde_json::Value = {
        let p = manifests[0].0.episodes();
        let bytes = std::fs::read(&p).map_err(|e| HarnessError::read(&p, e))?;
        serde_json::from_slice(&bytes).map_err(|e| bad(&p, e.to_string()))?
    };
    let ids: Vec<String> = ids_doc["instr_ids"]
        .as_array()
        .map(|a| a.iter().filter_map(|v| v.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let results: BTreeMap<RunKey, ResultRecord> = dedup_by_key(results, ResultRecord::key);
    let timings: BTreeMap<RunKey, TimingRecord> =
        dedup_by_key(timings, |t| RunKey { arm: t.arm.clone(), seed: t.seed, instr_id: t.instr_id.clone() });
    let expected = ids.len() * exp.arms.len() * exp.seeds.len();
    if results.len() != expected {
        return Err(HarnessError::Other(format!(
            "the shards hold {} episode runs, the run has {expected}",
            results.len()
        )));
    }
    let out_dir = RunDir { dir: out.to_path_buf() };
    std::fs::create_dir_all(out.join("preds")).map_err(|e| HarnessError::write(out, e))?;
    let _lock = vlnbound_io::DirLock::try_acquire(out, "vlnbound merge")?;
    // A merge killed between create and rename left temporaries; those of dead processes go.
    let stale = vlnbound_io::atomic::remove_temporaries_of_dead_processes(out)?
        + vlnbound_io::atomic::remove_temporaries_of_dead_processes(&out.join("preds"))?;
    if stale > 0 {
        tracing::info!(files = stale, "removed temporary files of an interrupted merge");
    }
    let mut manifest = first.clone();
    manifest.shard = None;
    write_json_atomic(&out_dir.manifest(), &manifest).map_err(|e| bad(&out_dir.manifest(), e.to_string()))?;
    write_json_atomic(&out_dir.episodes(), &ids_doc).map_err(|e| bad(&out_dir.episodes(), e.to_string()))?;
    let all: Vec<&ResultRecord> = canonical_order(exp, &ids, &results);
    let analysis = analyse(exp, &all, ids.len(), &manifest.episode_hash);
    write_outputs(&out_dir, exp, &ids, &results, &timings, &Lines::default(), &analysis)?;
    Ok((analysis, super::runner::arm_failures(exp, &all)))
}
