//! The `llm` planner on real R2R val_unseen episodes through a local llama-server: cost per call
//! and per step, the slow/fast trigger rate, wall time, and a cached re-run; the landmark planner
//! on the same episodes as the baseline (SR and calls per step), measured in the same run.
//!
//! ```sh
//! eval "$(bash scripts/setup.sh)"            # llama-server and Gemma 3 270M (cached)
//! VLNBOUND_DATA=/path/to/data cargo bench -p vlnbound-llm --bench llm_episodes
//! ```
//!
//! The sample is fixed: 20 episodes of val_unseen in file order, every `floor(N / 20)`-th
//! (indices 0, 117, 234, ... of 2349), ideal perception, the normalising mapper, the skill
//! navigator, `LoopConfig::default()` (15 moves, 1-hop V_nav, 3-hop routes). Knobs:
//! `LLM_BENCH_EPISODES` (default 20), `LLM_BENCH_ONE_HOP=1` adds an arm with `max_move_hops = 1`
//! (every `go` one hop: the old trigger rate), `LLM_BENCH_TRACE=1` prints every step's plans and
//! move, `LLM_BENCH_CACHE=DIR` keeps the answer cache there (default: a temporary directory,
//! removed afterwards, so the first run always reaches the server). The server is the one at `VLNBOUND_LLM_BASE_URL`,
//! or one started here with 1 thread (`VLNBOUND_LLM_THREADS`). Without the data, the binary or
//! the weights the bench prints a notice and exits.
//!
//! Targets: at most 350 prompt tokens per call, at most 0.5 planner calls per time node.

#[path = "../tests/support/llama.rs"]
#[allow(dead_code)]
mod llama;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use vlnbound_agent::planner::{LandmarkConfig, LandmarkPlanner};
use vlnbound_agent::{
    EpisodeRecord, IdealPerception, LoopConfig, LoopWorkspace, Modules, NormalizingMapper, Scene, SkillNavigator,
};
use vlnbound_core::metrics::{score_episode, validate_trajectory};
use vlnbound_core::{EpisodeContext, Planner, Split};
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig};
use vlnbound_r2r::Dataset;
use vlnbound_r2r::objects::{ObjectSources, TableOptions};

const PROMPT_TOKENS_PER_CALL_TARGET: f64 = 350.0;
const CALLS_PER_STEP_TARGET: f64 = 0.5;

struct Sample {
    dataset: Dataset,
    scenes: BTreeMap<String, Scene>,
    contexts: Vec<EpisodeContext>,
}

fn load(dir: &std::path::Path, n: usize) -> Sample {
    let dataset = Dataset::load(dir, Split::ValUnseen).expect("val_unseen loads");
    let stride = (dataset.episodes().len() / n).max(1);
    let contexts: Vec<EpisodeContext> =
        dataset.episodes().iter().step_by(stride).take(n).map(|e| e.context(0)).collect();
    let sources = ObjectSources::load(dir).expect("label tables load");
    let mut scenes = BTreeMap::new();
    for ctx in &contexts {
        if !scenes.contains_key(&ctx.scan) {
            let graph = dataset.graph(&ctx.scan).expect("scan graph").clone();
            let (table, _) = sources.table(dir, &ctx.scan, &TableOptions::default()).expect("object table loads");
            scenes.insert(ctx.scan.clone(), Scene::new(graph, table).expect("scene"));
        }
    }
    Sample { dataset, scenes, contexts }
}

/// One episode's figures.
struct Row {
    success: bool,
    calls: u32,
    time_nodes: u32,
    llm_calls: u32,
    cache_hits: u32,
    prompt_tokens: u64,
    completion_tokens: u64,
    fallback: bool,
    wall_s: f64,
    /// Prompt and completion tokens of every request that reached the server.
    per_call: Vec<(u64, u64)>,
    record: EpisodeRecord,
}

fn run(sample: &Sample, planner: &mut dyn Planner) -> Vec<Row> {
    let mut ws = LoopWorkspace::new();
    let mut navigator = SkillNavigator::default();
    let mut perception = IdealPerception::default();
    let config = LoopConfig::default();
    sample
        .contexts
        .iter()
        .map(|ctx| {
            let scene = &sample.scenes[&ctx.scan];
            let start = Instant::now();
            let modules = Modules {
                perception: &mut perception,
                mapper: &NormalizingMapper,
                planner: &mut *planner,
                navigator: &mut navigator,
            };
            let rec = ws.run_episode(ctx, scene, modules, &config);
            let wall_s = start.elapsed().as_secs_f64();
            assert!(!rec.failed(), "{}: {:?}", ctx.instr_id, rec.outcome);
            let i = sample.dataset.episode_index(&ctx.instr_id).expect("known episode");
            let graph = scene.graph();
            let nodes = rec.trajectory_nodes(graph).expect("known viewpoints");
            let reference = sample.dataset.reference(i);
            validate_trajectory(graph, &ctx.instr_id, reference, &nodes).expect("valid for the official evaluation");
            let per_call = rec
                .steps
                .iter()
                .flat_map(|s| s.plans.iter())
                .filter(|p| p.usage.llm_calls > 0)
                .map(|p| {
                    (
                        p.usage.prompt_tokens / p.usage.llm_calls as u64,
                        p.usage.completion_tokens / p.usage.llm_calls as u64,
                    )
                })
                .collect();
            Row {
                success: score_episode(graph, reference, &nodes).success,
                calls: rec.planner_calls,
                time_nodes: rec.steps.len() as u32,
                llm_calls: rec.usage.llm_calls,
                cache_hits: rec.usage.cache_hits,
                prompt_tokens: rec.usage.prompt_tokens,
                completion_tokens: rec.usage.completion_tokens,
                fallback: rec.usage.fallback,
                wall_s,
                per_call,
                record: rec.without_timing(),
            }
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn report(name: &str, rows: &[Row]) -> (f64, f64) {
    let n = rows.len();
    let sr = rows.iter().filter(|r| r.success).count() as f64 / n as f64;
    let calls: u32 = rows.iter().map(|r| r.calls).sum();
    let nodes: u32 = rows.iter().map(|r| r.time_nodes).sum();
    let calls_per_step = calls as f64 / nodes as f64;
    let per_call_prompt: Vec<f64> = rows.iter().flat_map(|r| r.per_call.iter().map(|c| c.0 as f64)).collect();
    let per_call_completion: Vec<f64> = rows.iter().flat_map(|r| r.per_call.iter().map(|c| c.1 as f64)).collect();
    let max_prompt = per_call_prompt.iter().copied().fold(0.0, f64::max);
    let llm_calls: u32 = rows.iter().map(|r| r.llm_calls).sum();
    let hits: u32 = rows.iter().map(|r| r.cache_hits).sum();
    let prompt: u64 = rows.iter().map(|r| r.prompt_tokens).sum();
    let completion: u64 = rows.iter().map(|r| r.completion_tokens).sum();
    println!(
        "{name}: {n} episodes, SR {:.1}% ({} successes), {} planner calls over {} time nodes",
        100.0 * sr,
        rows.iter().filter(|r| r.success).count(),
        calls,
        nodes
    );
    println!(
        "  calls/step {:.3} (arm total; median per episode {:.3}), calls/episode median {:.1}",
        calls_per_step,
        median(rows.iter().map(|r| r.calls as f64 / r.time_nodes as f64).collect()),
        median(rows.iter().map(|r| r.calls as f64).collect())
    );
    println!(
        "  requests {llm_calls}, cache hits {hits}, prompt tokens {prompt}, completion tokens {completion}, fallbacks in {} episodes",
        rows.iter().filter(|r| r.fallback).count()
    );
    if !per_call_prompt.is_empty() {
        println!(
            "  prompt tokens/call median {:.0} (max {:.0}), completion tokens/call median {:.0}, prompt tokens/step median {:.0} (arm {:.0})",
            median(per_call_prompt),
            max_prompt,
            median(per_call_completion),
            median(rows.iter().map(|r| r.prompt_tokens as f64 / r.time_nodes as f64).collect()),
            prompt as f64 / nodes as f64
        );
    }
    println!(
        "  wall/episode median {:.2} ms (total {:.2} s)",
        1e3 * median(rows.iter().map(|r| r.wall_s).collect()),
        rows.iter().map(|r| r.wall_s).sum::<f64>()
    );
    (calls_per_step, max_prompt)
}

fn llm_config(base_url: &str, cache: PathBuf, max_move_hops: usize) -> LlmPlannerConfig {
    LlmPlannerConfig {
        client: LlmConfig {
            base_url: base_url.to_string(),
            max_tokens: 24,
            constraint: ConstraintMode::Grammar,
            timeout_s: 300.0,
            max_retries: 1,
            cache_dir: Some(cache),
            ..LlmConfig::default()
        },
        max_move_hops,
        ..LlmPlannerConfig::default()
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument other than ours means "not this bench".
    if std::env::args().skip(1).any(|a| !a.starts_with('-') && a != "llm_episodes") {
        return;
    }
    let Some(dir) = std::env::var_os("VLNBOUND_DATA").map(PathBuf::from).filter(|d| d.is_dir()) else {
        eprintln!("notice: VLNBOUND_DATA is not set; skipping the llm_episodes bench");
        return;
    };
    let n: usize = std::env::var("LLM_BENCH_EPISODES").ok().and_then(|v| v.parse().ok()).unwrap_or(20);
    let sample = load(&dir, n);
    println!(
        "sample: {} val_unseen episodes: {}",
        sample.contexts.len(),
        sample.contexts.iter().map(|c| c.instr_id.as_str()).collect::<Vec<_>>().join(" ")
    );

    // Baseline, same episodes, same run.
    let mut landmark =
        LandmarkPlanner::new(LandmarkConfig::default(), Arc::new(NormalizingMapper)).expect("landmark config");
    let base = run(&sample, &mut landmark);
    report("landmark (baseline)", &base);

    let Some(server) = llama::LlamaServer::start("llm_episodes") else { return };
    let kept = std::env::var_os("LLM_BENCH_CACHE").map(PathBuf::from);
    let cache =
        kept.clone().unwrap_or_else(|| std::env::temp_dir().join(format!("vlnbound-llm-bench-{}", std::process::id())));
    if kept.is_none() {
        let _ = std::fs::remove_dir_all(&cache);
    }
    let trace = std::env::var("LLM_BENCH_TRACE").is_ok_and(|v| v == "1");
    let mut arms = vec![("llm", 3usize)];
    if std::env::var("LLM_BENCH_ONE_HOP").is_ok_and(|v| v == "1") {
        arms.push(("llm, max_move_hops = 1", 1));
    }
    for (name, hops) in arms {
        let cfg = llm_config(&server.base_url, cache.join(format!("hops{hops}")), hops);
        let mut planner = LlmPlanner::new(cfg.clone()).expect("llm config");
        let rows = run(&sample, &mut planner);
        if trace {
            rows.iter().for_each(|r| print_trace(&r.record));
        }
        let (calls_per_step, max_prompt) = report(name, &rows);
        println!(
            "  targets: prompt tokens/call <= {PROMPT_TOKENS_PER_CALL_TARGET} ({}), calls/step <= {CALLS_PER_STEP_TARGET} ({})",
            if max_prompt <= PROMPT_TOKENS_PER_CALL_TARGET { "met" } else { "MISSED" },
            if calls_per_step <= CALLS_PER_STEP_TARGET { "met" } else { "MISSED" }
        );
        println!("  calls/step vs landmark: {:.2}x", calls_per_step / report_calls(&base));

        // Re-run from the cache: every answer a hit, no tokens, the same episodes.
        let mut again = LlmPlanner::new(cfg).expect("llm config");
        let rerun = run(&sample, &mut again);
        report(&format!("{name}, cached re-run"), &rerun);
        let requests: u32 = rerun.iter().map(|r| r.llm_calls).sum();
        let tokens: u64 = rerun.iter().map(|r| r.prompt_tokens + r.completion_tokens).sum();
        let hits: u32 = rerun.iter().map(|r| r.cache_hits).sum();
        let first: u32 = rows.iter().map(|r| r.llm_calls).sum();
        let same = rows
            .iter()
            .zip(&rerun)
            .all(|(a, b)| a.record.trajectory == b.record.trajectory && a.record.outcome == b.record.outcome);
        println!(
            "  re-run: {requests} requests, {tokens} tokens, {hits} cache hits of {first} first-run requests, identical episodes: {same}"
        );
        assert!(requests == 0 && tokens == 0 && hits == first && same, "the cached re-run must be free and identical");
    }
    drop(server);
    if kept.is_none() {
        let _ = std::fs::remove_dir_all(&cache);
    }
}

fn print_trace(rec: &EpisodeRecord) {
    println!("{} ({:?}):", rec.instr_id, rec.outcome);
    for s in &rec.steps {
        let plans: Vec<String> = s.plans.iter().map(|p| format!("{:?} -> {:?}", p.reason, p.decision)).collect();
        println!("  t{} {}: [{}] {:?}", s.t, s.viewpoint, plans.join("; "), s.action);
    }
}

fn report_calls(rows: &[Row]) -> f64 {
    let calls: u32 = rows.iter().map(|r| r.calls).sum();
    let nodes: u32 = rows.iter().map(|r| r.time_nodes).sum();
    calls as f64 / nodes as f64
}
