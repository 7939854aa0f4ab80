//! `vlnbound run`: every arm on the identical episode list, in parallel, crash-safe.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use vlnbound_agent::LoopConfig;
use vlnbound_plugin_host::{ExecOptions, Executor};
use vlnbound_r2r::json::write_json_atomic;

use super::job::{JobContext, WorkItem};
use super::journal::json_line;
use super::journal::{Journal, dedup_by_key};
use super::modules::Runtime;
use super::output::{Lines, RunDir, RunManifest, Shard, config_hash, write_outputs};
use super::progress::Progress;
use super::schedule::Event;
use super::{ResultRecord, RunKey, TimingRecord, World};
use crate::HarnessError;
use crate::analysis::{Analysis, analyse};
use crate::config::Experiment;

/// How to run an experiment.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Continue a run directory, skipping finished episodes.
    pub resume: bool,
    /// Run only this slice of the episodes.
    pub shard: Option<Shard>,
    /// Data directory (overrides the experiment and `$VLNBOUND_DATA`).
    pub data_dir: Option<PathBuf>,
    /// Output directory (default: the experiment's, with `shard-<i>-of-<n>` for a shard).
    pub output_dir: Option<PathBuf>,
    /// Worker threads (overrides the experiment; 0 = all cores).
    pub workers: Option<usize>,
    /// No progress output.
    pub quiet: bool,
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// The run directory.
    pub dir: PathBuf,
    /// Episode runs executed now.
    pub ran: usize,
    /// Episode runs found finished (resume).
    pub skipped: usize,
    /// Episode runs that failed in a module or timed out (all of them, not only new ones).
    pub failed: usize,
    /// Wall time of this invocation, seconds (loading included).
    pub wall_s: f64,
    /// Wall time of the episode runs alone, seconds.
    pub episodes_s: f64,
    /// The analyses of the whole run.
    pub analysis: Analysis,
}

/// Runs `exp`.
pub fn run(exp: &Experiment, opts: &RunOptions) -> Result<RunReport, HarnessError> {
    let started = Instant::now();
    let world = Arc::new(World::load(&exp.dataset, opts.data_dir.as_deref())?);
    tracing::info!(
        episodes = world.episodes.len(),
        scenes = world.scenes.len(),
        "loaded {} in {:.3} s",
        world.source,
        started.elapsed().as_secs_f64()
    );
    // Plugins and parameters are checked before the run directory is touched.
    let runtime = Arc::new(Runtime::new(exp)?);
    tracing::info!("modules ready at {:.3} s", started.elapsed().as_secs_f64());
    let dir = opts.output_dir.clone().unwrap_or_else(|| match opts.shard {
        Some(s) => exp.output_dir.join(format!("shard-{}-of-{}", s.index, s.count)),
        None => exp.output_dir.clone(),
    });
    let run_dir = RunDir { dir: dir.clone() };
    let manifest = RunManifest {
        vlnbound_version: env!("CARGO_PKG_VERSION").to_string(),
        experiment: exp.clone(),
        config_hash: config_hash(exp),
        episode_hash: world.episode_hash(),
        source: world.source.clone(),
        episodes: world.episodes.len(),
        shard: opts.shard,
    };
    prepare_dir(&run_dir, &manifest, opts.resume)?;
    let ids: Vec<String> = world.episodes.iter().map(|e| e.instr_id.clone()).collect();
    let episodes_doc =
        serde_json::json!({"split": world.split, "episode_hash": manifest.episode_hash, "instr_ids": ids});
    write_json_atomic(&run_dir.episodes(), &episodes_doc)
        .map_err(|e| HarnessError::RunDir { path: run_dir.episodes(), message: e.to_string() })?;
    let shard_ids: Vec<String> = ids
        .iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, id)| id.clone())
        .collect();

    let (mut journal, old): (Journal, Vec<ResultRecord>) = if opts.resume {
        Journal::reopen(&run_dir.journal())?
    } else {
        (Journal::create(&run_dir.journal())?, Vec::new())
    };
    let (mut tjournal, old_t): (Journal, Vec<TimingRecord>) = if opts.resume {
        Journal::reopen(&run_dir.timing_journal())?
    } else {
        (Journal::create(&run_dir.timing_journal())?, Vec::new())
    };
    let mut steps_journal = if exp.record_steps {
        Some(if opts.resume {
            Journal::reopen::<serde_json::Value>(&run_dir.steps())?.0
        } else {
            Journal::create(&run_dir.steps())?
        })
    } else {
        None
    };
    let mut results: BTreeMap<RunKey, ResultRecord> = dedup_by_key(old, ResultRecord::key);
    let mut timings: BTreeMap<RunKey, TimingRecord> =
        dedup_by_key(old_t, |t| RunKey { arm: t.arm.clone(), seed: t.seed, instr_id: t.instr_id.clone() });

    // Work list: episode-major, so that a worker's scene and instruction caches stay warm.
    let wanted: BTreeSet<&str> = shard_ids.iter().map(String::as_str).collect();
    let mut todo = Vec::new();
    let mut per_arm = vec![0usize; exp.arms.len()];
    let mut already = vec![(0usize, 0usize); exp.arms.len()];
    for (e, ep) in world.episodes.iter().enumerate() {
        if !wanted.contains(ep.instr_id.as_str()) {
            continue;
        }
        for (a, arm) in exp.arms.iter().enumerate() {
            for &seed in &exp.seeds {
                per_arm[a] += 1;
                let key = RunKey { arm: arm.name.clone(), seed, instr_id: ep.instr_id.clone() };
                match results.get(&key) {
                    Some(r) => {
                        already[a].0 += 1;
                        already[a].1 += r.metrics.success as usize;
                    }
                    None => todo.push(WorkItem { episode: e, arm: a, seed }),
                }
            }
        }
    }
    let skipped = results.len();
    let loop_config = LoopConfig { max_steps: exp.max_steps, ..LoopConfig::default() };
    let ctx = Arc::new(JobContext::new(Arc::new(exp.clone()), world.clone(), runtime, loop_config));
    let workers = match opts.workers.unwrap_or(exp.workers) {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let names: Vec<String> = exp.arms.iter().map(|a| a.name.clone()).collect();
    let mut progress = Progress::new(&names, &per_arm, &already, opts.quiet);
    let episodes_started = Instant::now();
    let ran = todo.len();
    let mut lines = Lines::default();
    {
        let executor = Executor::new(ExecOptions { workers, ..ExecOptions::default() })
            .map_err(|e| HarnessError::Plugin(e.to_string()))?;
        // Results are committed in groups: everything that arrived while the last group was
        // written goes out in one write per journal, flushed before waiting for more.
        super::schedule::run_chunked(&executor, &ctx, &world, todo, |events| -> Result<(), HarnessError> {
            for Event::Done(item, out) in events {
                let (rline, tline) = (json_line(&out.result)?, json_line(&out.timing)?);
                journal.push_line(&rline);
                tjournal.push_line(&tline);
                lines.results.insert(out.result.key(), rline);
                lines.timing.insert(out.result.key(), tline);
                if let (Some(j), Some(steps)) = (steps_journal.as_mut(), &out.steps) {
                    j.push(&serde_json::json!({"arm": out.result.arm, "seed": out.result.seed, "instr_id": out.result.instr_id, "steps": steps}))?;
                }
                progress.finish(item.arm, out.result.metrics.success);
                timings.insert(out.result.key(), out.timing);
                results.insert(out.result.key(), out.result);
            }
            journal.flush()?;
            tjournal.flush()?;
            if let Some(j) = steps_journal.as_mut() {
                j.flush()?;
            }
            Ok(())
        })?;
    }
    progress.close();
    let episodes_s = episodes_started.elapsed().as_secs_f64();
    tracing::info!("{ran} episode runs in {episodes_s:.3} s");
    let all: Vec<&ResultRecord> = super::output::canonical_order(exp, &shard_ids, &results);
    let analysis = analyse(exp, &all, shard_ids.len(), &manifest.episode_hash);
    std::fs::create_dir_all(run_dir.dir.join("preds")).map_err(|e| HarnessError::io(&run_dir.dir, e))?;
    tracing::info!("analyses at {:.3} s", started.elapsed().as_secs_f64());
    write_outputs(&run_dir, exp, &shard_ids, &results, &timings, &lines, &analysis)?;
    tracing::info!("outputs written at {:.3} s", started.elapsed().as_secs_f64());
    let failed = all.iter().filter(|r| r.failed()).count();
    drop(all);
    let wall_s = started.elapsed().as_secs_f64();
    // Freeing a large run (records, lines, scenes, plugin caches) takes a noticeable fraction
    // of a fast sweep; nothing waits for it, so it happens off the caller's thread.
    let _ = std::thread::Builder::new()
        .name("vlnbound-free".into())
        .spawn(move || drop((results, timings, lines, ctx, world)));
    Ok(RunReport { dir, ran, skipped, failed, wall_s, episodes_s, analysis })
}

/// Creates the run directory, or checks that a resumed one holds this experiment.
fn prepare_dir(run_dir: &RunDir, manifest: &RunManifest, resume: bool) -> Result<(), HarnessError> {
    let dir = &run_dir.dir;
    let has_results = run_dir.journal().exists() || run_dir.results().exists();
    if run_dir.manifest().exists() {
        let old = run_dir.read_manifest()?;
        let same = old.config_hash == manifest.config_hash
            && old.episode_hash == manifest.episode_hash
            && old.shard == manifest.shard;
        if resume && !same {
            return Err(HarnessError::RunDir {
                path: dir.clone(),
                message: "holds a different experiment (config, episode list or shard changed); resume needs the same one — use another output directory".into(),
            });
        }
        if !resume && has_results {
            return Err(HarnessError::RunDir {
                path: dir.clone(),
                message: "already holds results; pass --resume to continue it, or remove it (or set another output_dir) to start afresh".into(),
            });
        }
    } else if resume && has_results {
        return Err(HarnessError::RunDir {
            path: dir.clone(),
            message: "has results but no run.json; cannot resume".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| HarnessError::io(dir, e))?;
    let rd = |p: &std::path::Path, e: vlnbound_r2r::R2rError| HarnessError::RunDir {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    write_json_atomic(&run_dir.manifest(), manifest).map_err(|e| rd(&run_dir.manifest(), e))?;
    Ok(())
}
