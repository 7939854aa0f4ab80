//! A full synthetic val_unseen episode driven by the `llm` planner on a real llama-server:
//! the trajectory is valid for the official evaluation, tokens are counted, and a re-run from
//! the cache sends no request and reproduces the episode exactly.

mod support;

use support::episode::{first_val_unseen, run_ideal};
use support::llama::LlamaServer;
use support::temp_dir;
use vlnbound_agent::LoopConfig;
use vlnbound_core::metrics::validate_trajectory;
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig};

#[test]
fn a_val_unseen_episode_with_the_llm_planner() {
    let Some(server) = LlamaServer::start("episode_real_server") else { return };
    let (ctx, scene, path) = first_val_unseen();
    let cache = temp_dir("episode-cache");
    let cfg = LlmPlannerConfig {
        client: LlmConfig {
            base_url: server.base_url.clone(),
            timeout_s: 300.0,
            max_retries: 1,
            constraint: ConstraintMode::Grammar,
            cache_dir: Some(cache.clone()),
            ..LlmConfig::default()
        },
        ..LlmPlannerConfig::default()
    };
    // Few steps: each call takes seconds on two CPU cores.
    let loop_cfg = LoopConfig { max_steps: 6, ..LoopConfig::default() };
    let run = || {
        let mut planner = LlmPlanner::new(cfg.clone()).unwrap();
        let rec = run_ideal(&ctx, &scene, &mut planner, &loop_cfg);
        (rec, planner.episode_usage(), planner.client_stats())
    };

    let (rec, usage, stats) = run();
    eprintln!("instruction: {}", ctx.instruction);
    eprintln!("outcome {:?}, {} viewpoints, {} planner calls", rec.outcome, rec.trajectory.len(), rec.planner_calls);
    eprintln!(
        "usage {:?}; per call: {:.0} prompt tokens, {:.1} completion tokens, {:.2} s",
        usage,
        usage.prompt_tokens as f64 / usage.llm_calls.max(1) as f64,
        usage.completion_tokens as f64 / usage.llm_calls.max(1) as f64,
        usage.latency_s / usage.llm_calls.max(1) as f64
    );
    assert!(!rec.failed(), "{:?}", rec.outcome);
    let graph = scene.graph();
    let reference: Vec<_> = path.iter().map(|v| graph.require(v).unwrap()).collect();
    let nodes = rec.trajectory_nodes(graph).unwrap();
    validate_trajectory(graph, &ctx.instr_id, &reference, &nodes).unwrap();
    assert!(rec.planner_calls >= 1);
    assert!(usage.llm_calls >= rec.planner_calls, "every plan asked the server at least once");
    assert!(rec.usage.prompt_tokens > 0 && rec.usage.completion_tokens > 0, "{:?}", rec.usage);
    assert_eq!(rec.usage.prompt_tokens, usage.prompt_tokens, "the loop and the planner agree on tokens");
    assert_eq!(stats.retries, 0, "a healthy local server needs no retry");

    // Re-run from the cache: no request, zero tokens, the same episode.
    let (rec2, usage2, stats2) = run();
    assert_eq!(stats2.requests, 0);
    assert_eq!((usage2.prompt_tokens, usage2.completion_tokens, usage2.llm_calls), (0, 0, 0));
    assert_eq!(usage2.cache_hits, usage.llm_calls);
    assert_eq!(rec2.trajectory, rec.trajectory);
    assert_eq!(rec2.outcome, rec.outcome);
    drop(server);
    let _ = std::fs::remove_dir_all(&cache);
}
