//! The `llm` planner against a real llama-server (Gemma 3 270M, from scripts/setup.sh):
//! constrained decisions with both constraint modes, token counts from the server's `usage`,
//! the prompt-size target, and a cached re-run that costs nothing.

mod support;

use support::llama::LlamaServer;
use support::{context, planner_input, temp_dir};
use vlnbound_core::{Decision, Planner};
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig, prompt};

/// The prompt-size target of the planner (chat template included).
const PROMPT_TOKEN_TARGET: u64 = 350;

#[test]
fn real_server_gives_constrained_decisions_with_token_counts() {
    let Some(server) = LlamaServer::start("real_server") else { return };
    let cache = temp_dir("real-server-cache");
    let input = planner_input();
    let ctx = context();
    let offered = prompt::options_for(&input, &ctx.instruction, &LlmPlannerConfig::default());
    for mode in [ConstraintMode::JsonSchema, ConstraintMode::Grammar] {
        let cfg = LlmPlannerConfig {
            client: LlmConfig {
                base_url: server.base_url.clone(),
                timeout_s: 300.0,
                max_retries: 1,
                constraint: mode,
                cache_dir: Some(cache.clone()),
                ..LlmConfig::default()
            },
            ..LlmPlannerConfig::default()
        };
        let mut planner = LlmPlanner::new(cfg.clone()).unwrap();
        planner.reset(&ctx).unwrap();
        let out = planner.plan(&input).unwrap();
        let u = out.usage;
        let e = planner.episode_usage();
        eprintln!(
            "{mode:?}: decision {:?}; prompt {} tokens, completion {} tokens, {} calls, {:.2} s",
            out.decision, u.prompt_tokens, u.completion_tokens, u.llm_calls, e.latency_s
        );
        assert!(!u.fallback, "{mode:?}: the constrained answer must parse: {:?}", planner.fallbacks());
        assert_eq!((u.llm_calls, u.cache_hits), (1, 0), "{mode:?}: one request, answered first time");
        assert!(u.prompt_tokens > 0 && u.completion_tokens > 0, "{mode:?}: {u:?}");
        assert!(u.prompt_tokens <= PROMPT_TOKEN_TARGET, "{mode:?}: prompt of {} tokens", u.prompt_tokens);
        // The decision is one of the offered options.
        let allowed: Vec<Decision> =
            offered.actions().iter().map(|a| vlnbound_llm::planner::to_decision(a, &input, 3)).collect();
        assert!(allowed.contains(&out.decision), "{mode:?}: {:?} not offered", out.decision);

        // The same call again, from a new planner: served by the cache, identical, free.
        let mut again = LlmPlanner::new(cfg).unwrap();
        again.reset(&ctx).unwrap();
        let out2 = again.plan(&input).unwrap();
        assert_eq!(out2.decision, out.decision);
        assert_eq!((out2.usage.llm_calls, out2.usage.cache_hits, out2.usage.prompt_tokens), (0, 1, 0));
    }
    let _ = std::fs::remove_dir_all(&cache);
}
