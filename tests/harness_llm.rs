//! The `llm` planner through the harness: the real `vlnbound` binary runs a tiny synthetic
//! experiment with `[planner] kind = "llm"` against a real llama-server (started here from the
//! binary and weights `scripts/setup.sh` caches, or the one at `VLNBOUND_LLM_BASE_URL`).
//! Trajectories are valid and tokens are counted; a re-run into a second directory with the
//! same answer cache sends no request, every answer a cache hit, and gives the same results.
//!
//! Without the cached binary or weights the test prints a notice and passes, unless
//! `VLNBOUND_REQUIRE_LLM=1` (CI), which makes that a failure. Needs the cdylibs (`cargo build
//! --workspace`) for the perception plugin.

mod harness_common;
#[path = "../adapters/llm/tests/support/llama.rs"]
#[allow(dead_code)]
mod llama;

use harness_common::{assert_valid_trajectories, bin, results, run, summary_arm};
use vlnbound_core::Split;

fn experiment(dir: &std::path::Path, base_url: &str, cache: &std::path::Path) -> std::path::PathBuf {
    let text = format!(
        r#"
[experiment]
name = "llm-harness-test"
seeds = [0]
max_steps = 4
max_concurrent_llm = 1
[dataset]
kind = "synthetic"
seed = 3
houses = 2
split = "val_unseen"
sample = 2
[vocabulary]
kind = "normalizing"
[planner]
kind = "llm"
[planner.params.client]
base_url = "{base_url}"
temperature = 0.0
max_tokens = 24
constraint = "grammar"
timeout_s = 300.0
max_retries = 1
cache_dir = "{cache}"
[[arms]]
name = "ideal"
[[arms.perception]]
plugin = "ideal-masking"
params = {{ retention = 1.0 }}
"#,
        cache = cache.display()
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A result line without its `"usage":{...}` object (the one field a cached re-run changes:
/// it costs nothing).
fn without_usage(line: &str) -> String {
    let start = line.find("\"usage\":{").unwrap_or_else(|| panic!("no usage in {line}"));
    let end = start + line[start..].find('}').unwrap() + 1;
    format!("{}{}", &line[..start], &line[end..])
}

#[test]
fn the_llm_planner_runs_through_the_harness_and_a_cached_rerun_is_free_and_identical() {
    let dir = bin().parent().unwrap().to_path_buf();
    assert!(dir.join("libvlnbound_ideal_masking.so").exists(), "run `cargo build --workspace` before the tests");
    let Some(server) = llama::LlamaServer::start("harness_llm") else { return };
    let d = vlnbound_testkit::scratch_dir("harness", "llm");
    let cache = d.join("llm-cache");
    let exp = experiment(&d, &server.base_url, &cache);
    let (a, b) = (d.join("a"), d.join("b"));

    run(&exp, &a);
    let first = results(&a);
    assert_eq!(first.len(), 2, "2 episodes x 1 arm x 1 seed");
    assert_valid_trajectories(&first, 3, 2, Split::ValUnseen);
    for r in &first {
        let u = &r["usage"];
        let calls = r["planner_calls"].as_u64().unwrap();
        assert!(calls >= 1, "{r}");
        assert!(u["llm_calls"].as_u64().unwrap() >= calls, "every plan asked the server: {u}");
        assert!(u["prompt_tokens"].as_u64().unwrap() > 0 && u["completion_tokens"].as_u64().unwrap() > 0, "{u}");
        assert_eq!(u["cache_hits"], 0, "a fresh cache: {u}");
    }
    let arm = summary_arm(&a, "ideal");
    let requests: u64 = first.iter().map(|r| r["usage"]["llm_calls"].as_u64().unwrap()).sum();
    let tokens: u64 = first.iter().map(|r| r["usage"]["prompt_tokens"].as_u64().unwrap()).sum();
    assert_eq!(arm["planner"]["llm_calls"].as_u64(), Some(requests));
    assert_eq!(arm["planner"]["prompt_tokens"].as_u64(), Some(tokens));
    assert!(arm["planner"]["prompt_tokens_per_call"].as_f64().unwrap() <= 350.0, "{}", arm["planner"]);

    // Same config, same cache, a second directory: no request, all hits, the same results.
    run(&exp, &b);
    drop(server);
    let second = results(&b);
    for (x, y) in first.iter().zip(&second) {
        let u = &y["usage"];
        assert_eq!(
            (u["llm_calls"].as_u64(), u["prompt_tokens"].as_u64(), u["completion_tokens"].as_u64()),
            (Some(0), Some(0), Some(0)),
            "{u}"
        );
        assert_eq!(u["cache_hits"], x["usage"]["llm_calls"], "every request of the first run is a hit");
    }
    let arm_b = summary_arm(&b, "ideal");
    assert_eq!(arm_b["planner"]["llm_calls"].as_u64(), Some(0));
    assert_eq!(arm_b["planner"]["cache_hits"].as_u64(), Some(requests));
    let text = |p: &std::path::Path| std::fs::read_to_string(p.join("results.jsonl")).unwrap();
    let (ta, tb) = (text(&a), text(&b));
    assert_eq!(ta.lines().count(), tb.lines().count());
    for (la, lb) in ta.lines().zip(tb.lines()) {
        assert_eq!(without_usage(la), without_usage(lb), "results differ beyond the cost");
    }
    let _ = std::fs::remove_dir_all(&d);
}
