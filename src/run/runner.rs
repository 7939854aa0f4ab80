//! `vlnbound run`: every arm on the identical episode list, in parallel, crash-safe.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use vlnbound_agent::LoopConfig;
use vlnbound_io::write_json_atomic;
use vlnbound_plugin_host::{ExecOptions, Executor};

use super::frames::SensorFrames;
use super::job::{JobContext, WorkItem};
use super::journal::json_line;
use super::journal::{Journal, dedup_by_key};
use super::modules::ModuleFactory;
use super::output::{Lines, RunDir, RunManifest, Shard, config_hash, write_outputs};
use super::progress::Progress;
use super::schedule::Finished;
use super::{ExperimentEpisodes, ResultRecord, RunKey, TimingRecord};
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
    /// Failed episode runs per arm (resumed records included), in experiment order.
    pub arm_failures: Vec<crate::exit::ArmFailures>,
}

/// Runs `exp`, in phases: load the world and the modules, prepare the run directory, open the
/// journals (reading back a resumed run), list the work, run it, analyse and write the outputs.
pub fn run(exp: &Experiment, opts: &RunOptions) -> Result<RunReport, HarnessError> {
    let started = Instant::now();
    let dir = opts.output_dir.clone().unwrap_or_else(|| match opts.shard {
        Some(s) => exp.output_dir.join(format!("shard-{}-of-{}", s.index, s.count)),
        None => exp.output_dir.clone(),
    });
    let run_dir = RunDir { dir: dir.clone() };
    // A directory that holds results is refused before the world is loaded and the turns are
    // rendered (issue 25: after 17.7 s); `prepare_dir` checks again under the lock.
    if !opts.resume && has_results(&run_dir) {
        return Err(already_holds_results(&dir));
    }
    let (world, factory) = load(exp, opts, started)?;
    let manifest = RunManifest {
        vlnbound_version: env!("CARGO_PKG_VERSION").to_string(),
        experiment: exp.clone(),
        config_hash: config_hash(exp),
        episode_hash: world.episode_hash(),
        source: world.source.clone(),
        episodes: world.episodes.len(),
        shard: opts.shard,
    };
    // Held until this function returns: one writer per run directory.
    let _lock = prepare_dir(&run_dir, &manifest, opts.resume, &exp.source)?;
    let shard_ids = write_episode_list(&run_dir, &world, &manifest, opts.shard)?;
    let mut ledger = Ledger::open(&run_dir, exp.record_steps, opts.resume)?;
    let work = WorkList::new(exp, &world, &shard_ids, &ledger.results);
    let skipped = ledger.results.len();
    let loop_config = LoopConfig { max_steps: exp.max_steps, ..LoopConfig::default() };
    let ctx = Arc::new(JobContext::new(Arc::new(exp.clone()), world.clone(), factory, loop_config));
    let workers = match opts.workers.unwrap_or(exp.workers) {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let names: Vec<String> = exp.arms.iter().map(|a| a.name.clone()).collect();
    let mut progress = Progress::new(&names, &work.per_arm, &work.already, exp.call_timeout, opts.quiet);
    let episodes_started = Instant::now();
    let ran = work.todo.len();
    execute(&ctx, &world, workers, work.todo, &mut ledger, &mut progress)?;
    progress.close();
    let episodes_s = episodes_started.elapsed().as_secs_f64();
    tracing::info!("{ran} episode runs in {episodes_s:.3} s");
    let (analysis, arm_failures) = finish(exp, &run_dir, &shard_ids, &manifest, &ledger, started)?;
    let failed = arm_failures.iter().map(|a| a.failed).sum();
    let wall_s = started.elapsed().as_secs_f64();
    // Freeing a large run (records, lines, scenes, plugin caches) takes a noticeable fraction
    // of a fast sweep; nothing waits for it, so it happens off the caller's thread.
    let _ = std::thread::Builder::new().name("vlnbound-free".into()).spawn(move || drop((ledger, ctx, world)));
    Ok(RunReport { dir, ran, skipped, failed, wall_s, episodes_s, analysis, arm_failures })
}

/// Loads the episodes and scenes, then finds and checks every module: plugins and parameters
/// are checked before the run directory is touched.
fn load(
    exp: &Experiment,
    opts: &RunOptions,
    started: Instant,
) -> Result<(Arc<ExperimentEpisodes>, Arc<ModuleFactory>), HarnessError> {
    let mut world = ExperimentEpisodes::load(&exp.dataset, opts.data_dir.as_deref())?;
    let mut factory = ModuleFactory::new(exp)?;
    let users = factory.frame_users();
    let spec = exp.sensor.clone().unwrap_or_default();
    let frames = match users.first() {
        Some((arm, plugin)) => {
            // Every scene must have geometry: refused here, before the run directory is touched.
            let who = format!("{}: arm `{}` (plugin `{plugin}`)", exp.source.display(), exp.arms[*arm].name);
            Some(SensorFrames::new(&spec.config, spec.cache_mb << 20, &world, &who)?)
        }
        None => None,
    };
    if let Some(min_pixels) = exp.sensor_visible_min_pixels {
        let (sensed, cmp) = world.with_sensor_visible(&spec.config, min_pixels, frames.as_ref())?;
        world = sensed;
        tracing::info!(
            viewpoints = cmp.viewpoints,
            table_pairs = cmp.table_pairs,
            sensor_pairs = cmp.sensor_pairs,
            common_pairs = cmp.common_pairs,
            "ideal observations from the sensor (at least {min_pixels} px)"
        );
    }
    let world = Arc::new(world);
    tracing::info!(
        episodes = world.episodes.len(),
        scenes = world.scenes.len(),
        "loaded {} in {:.3} s",
        world.source,
        started.elapsed().as_secs_f64()
    );
    if let Some(frames) = frames {
        tracing::info!(arms = users.len(), scenes = world.scenes.len(), "sensor frames for the arms that read them");
        factory.attach_frames(Arc::new(frames));
    }
    let factory = Arc::new(factory);
    tracing::info!("modules ready at {:.3} s", started.elapsed().as_secs_f64());
    Ok((world, factory))
}

/// Writes `episodes.json` (the whole canonical list, whatever the shard); returns the ids of
/// the shard's episodes.
fn write_episode_list(
    run_dir: &RunDir,
    world: &ExperimentEpisodes,
    manifest: &RunManifest,
    shard: Option<Shard>,
) -> Result<Vec<String>, HarnessError> {
    let ids: Vec<String> = world.episodes.iter().map(|e| e.instr_id.clone()).collect();
    let episodes_doc =
        serde_json::json!({"split": world.split, "episode_hash": manifest.episode_hash, "instr_ids": ids});
    write_json_atomic(&run_dir.episodes(), &episodes_doc)
        .map_err(|e| HarnessError::RunDir { path: run_dir.episodes(), message: e.to_string() })?;
    Ok(ids.into_iter().enumerate().filter(|(i, _)| shard.is_none_or(|s| s.contains(*i))).map(|(_, id)| id).collect())
}

/// The run's journals and the records they hold: read back on resume, then appended to as
/// items finish.
struct Ledger {
    journal: Journal,
    timing_journal: Journal,
    steps_journal: Option<Journal>,
    results: BTreeMap<RunKey, ResultRecord>,
    timings: BTreeMap<RunKey, TimingRecord>,
    /// The lines as journaled, reused for the final files.
    lines: Lines,
}

impl Ledger {
    /// Creates the journals, or reopens them (keeping the finished records) when resuming.
    fn open(run_dir: &RunDir, record_steps: bool, resume: bool) -> Result<Self, HarnessError> {
        let (journal, old): (Journal, Vec<ResultRecord>) = if resume {
            Journal::reopen(&run_dir.journal())?
        } else {
            (Journal::create(&run_dir.journal())?, Vec::new())
        };
        let (timing_journal, old_t): (Journal, Vec<TimingRecord>) = if resume {
            Journal::reopen(&run_dir.timing_journal())?
        } else {
            (Journal::create(&run_dir.timing_journal())?, Vec::new())
        };
        let steps_journal = if record_steps {
            Some(if resume {
                Journal::reopen::<serde_json::Value>(&run_dir.steps())?.0
            } else {
                Journal::create(&run_dir.steps())?
            })
        } else {
            None
        };
        Ok(Self {
            journal,
            timing_journal,
            steps_journal,
            results: dedup_by_key(old, ResultRecord::key),
            timings: dedup_by_key(old_t, |t| RunKey { arm: t.arm.clone(), seed: t.seed, instr_id: t.instr_id.clone() }),
            lines: Lines::default(),
        })
    }

    /// Commits items that finished together: one write per journal, flushed before the
    /// scheduler waits for more.
    fn commit(&mut self, batch: Vec<Finished>, progress: &mut Progress) -> Result<(), HarnessError> {
        for Finished { item, output: out } in batch {
            let (rline, tline) = (json_line(&out.result)?, json_line(&out.timing)?);
            self.journal.push_line(&rline);
            self.timing_journal.push_line(&tline);
            self.lines.results.insert(out.result.key(), rline);
            self.lines.timing.insert(out.result.key(), tline);
            if let (Some(j), Some(steps)) = (self.steps_journal.as_mut(), &out.steps) {
                j.push(&serde_json::json!({"arm": out.result.arm, "seed": out.result.seed, "instr_id": out.result.instr_id, "steps": steps}))?;
            }
            let timed_out = out.result.failure.as_deref().is_some_and(vlnbound_plugin_host::is_timeout);
            progress.finish(item.arm, out.result.metrics.success, timed_out);
            self.timings.insert(out.result.key(), out.timing);
            self.results.insert(out.result.key(), out.result);
        }
        self.journal.flush()?;
        self.timing_journal.flush()?;
        if let Some(j) = self.steps_journal.as_mut() {
            j.flush()?;
        }
        Ok(())
    }
}

/// What is left to run, and what a resumed run already holds, per arm.
struct WorkList {
    /// Episode-major, so that a worker's scene and instruction caches stay warm.
    todo: Vec<WorkItem>,
    /// Episode runs of each arm in this shard.
    per_arm: Vec<usize>,
    /// Finished runs of each arm and their successes.
    already: Vec<(usize, usize)>,
}

impl WorkList {
    fn new(
        exp: &Experiment,
        world: &ExperimentEpisodes,
        shard_ids: &[String],
        done: &BTreeMap<RunKey, ResultRecord>,
    ) -> Self {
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
                    match done.get(&key).filter(|r| !r.not_run()) {
                        Some(r) => {
                            already[a].0 += 1;
                            already[a].1 += r.metrics.success as usize;
                        }
                        None => todo.push(WorkItem { episode: e, arm: a, seed }),
                    }
                }
            }
        }
        Self { todo, per_arm, already }
    }
}

/// Runs `todo` on a fresh executor of `workers` threads, committing results as they arrive.
fn execute(
    ctx: &Arc<JobContext>,
    world: &ExperimentEpisodes,
    workers: usize,
    todo: Vec<WorkItem>,
    ledger: &mut Ledger,
    progress: &mut Progress,
) -> Result<(), HarnessError> {
    let executor = Executor::new(ExecOptions { workers, ..ExecOptions::default() })
        .map_err(|e| HarnessError::Plugin(e.to_string()))?;
    // Results are committed in groups: everything that arrived while the last group was
    // written goes out in one write per journal.
    super::schedule::run_chunked(&executor, ctx, world, todo, |batch| ledger.commit(batch, progress))
}

/// Analyses the whole run (resumed records included) and writes its outputs; returns the
/// analysis and the failed episode runs per arm.
fn finish(
    exp: &Experiment,
    run_dir: &RunDir,
    shard_ids: &[String],
    manifest: &RunManifest,
    ledger: &Ledger,
    started: Instant,
) -> Result<(Analysis, Vec<crate::exit::ArmFailures>), HarnessError> {
    let all: Vec<&ResultRecord> = super::output::canonical_order(exp, shard_ids, &ledger.results);
    let analysis = analyse(exp, &all, shard_ids.len(), &manifest.episode_hash);
    std::fs::create_dir_all(run_dir.dir.join("preds")).map_err(|e| HarnessError::write(&run_dir.dir, e))?;
    tracing::info!("analyses at {:.3} s", started.elapsed().as_secs_f64());
    write_outputs(run_dir, exp, shard_ids, &ledger.results, &ledger.timings, &ledger.lines, &analysis)?;
    tracing::info!("outputs written at {:.3} s", started.elapsed().as_secs_f64());
    Ok((analysis, arm_failures(exp, &all)))
}

/// Failed episode runs per arm of `records` (in canonical order, so `first_reason` is the
/// first failure a reader of `results.jsonl` meets), in experiment order.
pub(crate) fn arm_failures(exp: &Experiment, records: &[&ResultRecord]) -> Vec<crate::exit::ArmFailures> {
    let index: BTreeMap<&str, usize> = exp.arms.iter().enumerate().map(|(i, a)| (a.name.as_str(), i)).collect();
    let mut out: Vec<crate::exit::ArmFailures> = exp
        .arms
        .iter()
        .map(|a| crate::exit::ArmFailures {
            arm: a.name.clone(),
            failed: 0,
            total: 0,
            first_reason: String::new(),
            stopped: None,
        })
        .collect();
    // One pass over the records (a sweep has many arms and many records).
    for r in records {
        let Some(a) = index.get(r.arm.as_str()).map(|&i| &mut out[i]) else { continue };
        a.total += 1;
        if !r.failed() {
            continue;
        }
        a.failed += 1;
        if a.failed == 1 {
            a.first_reason = r.failure.clone().unwrap_or_default();
        }
        // A stopped arm is named by what stopped it: the breaker's note on a skipped run.
        if a.stopped.is_none() && r.not_run() {
            a.stopped = r.failure.clone();
        }
    }
    out
}

/// Creates and locks the run directory, or checks that a resumed one holds this experiment.
/// The lock is taken before anything is checked, so two runs started together cannot both
/// find the directory empty.
/// Whether a run directory holds results (a journal or a finished `results.jsonl`).
fn has_results(run_dir: &RunDir) -> bool {
    run_dir.journal().exists() || run_dir.results().exists()
}

fn already_holds_results(dir: &std::path::Path) -> HarnessError {
    HarnessError::RunDir {
        path: dir.to_path_buf(),
        message: "already holds results; pass --resume to continue it, or remove it (or set another output_dir) to start afresh".into(),
    }
}

fn prepare_dir(
    run_dir: &RunDir,
    manifest: &RunManifest,
    resume: bool,
    source: &std::path::Path,
) -> Result<vlnbound_io::DirLock, HarnessError> {
    let dir = &run_dir.dir;
    std::fs::create_dir_all(dir).map_err(|e| HarnessError::write(dir, e))?;
    let verb = if resume { "run --resume" } else { "run" };
    let lock = vlnbound_io::DirLock::try_acquire(dir, &format!("vlnbound {verb} {}", source.display()))?;
    let has_results = has_results(run_dir);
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
            return Err(already_holds_results(dir));
        }
    } else if resume && has_results {
        return Err(HarnessError::RunDir {
            path: dir.clone(),
            message: "has results but no run.json; cannot resume".into(),
        });
    }
    if resume {
        // A kill during the final writes leaves temporaries beside the outputs.
        let stale = vlnbound_io::atomic::remove_stale_temporaries(dir)?
            + vlnbound_io::atomic::remove_stale_temporaries(&dir.join("preds"))?;
        if stale > 0 {
            tracing::info!(files = stale, "removed stale temporary files of an interrupted run");
        }
    }
    write_json_atomic(&run_dir.manifest(), manifest)?;
    Ok(lock)
}
