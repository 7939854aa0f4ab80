//! A real-server transcript, replayed: `tests/data/transcript_synth0.json` holds every request
//! the `llm` planner sent to Gemma 3 270M on llama-server during one synthetic val_unseen
//! episode, with the server's answers. Replaying the answers through the scripted server must
//! reproduce the requests byte for byte (prompt, options, grammar) and the episode exactly, so
//! any change to the prompt, the options or the decision structure shows up here.
//!
//! Re-record (after an intended change) with a real server:
//! `VLNBOUND_RECORD_TRANSCRIPT=1 cargo test -p vlnbound-llm --test transcript_replay -- --nocapture`.

mod support;

use std::path::PathBuf;

use serde_json::{Value, json};
use support::episode::{first_val_unseen, run_ideal};
use support::llama::LlamaServer;
use support::{RecordingProxy, Reply, ScriptedServer};
use vlnbound_agent::{EpisodeRecord, LoopConfig};
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig};

fn transcript_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/transcript_synth0.json")
}

/// The default planner (as the harness builds it), grammar-constrained, against `base_url`.
fn run(base_url: &str) -> (EpisodeRecord, LlmPlanner) {
    let (ctx, scene, _) = first_val_unseen();
    let cfg = LlmPlannerConfig {
        client: LlmConfig {
            base_url: base_url.to_string(),
            timeout_s: 300.0,
            max_retries: 0,
            max_tokens: 24,
            constraint: ConstraintMode::Grammar,
            ..LlmConfig::default()
        },
        ..LlmPlannerConfig::default()
    };
    let mut planner = LlmPlanner::new(cfg).unwrap();
    let rec = run_ideal(&ctx, &scene, &mut planner, &LoopConfig { max_steps: 15, ..LoopConfig::default() });
    (rec, planner)
}

fn viewpoints(rec: &EpisodeRecord) -> Vec<String> {
    rec.trajectory.iter().map(|p| p.viewpoint.clone()).collect()
}

#[test]
fn record_a_real_server_transcript() {
    if std::env::var_os("VLNBOUND_RECORD_TRANSCRIPT").is_none() {
        return;
    }
    let Some(server) = LlamaServer::start("transcript_replay") else { return };
    let proxy = RecordingProxy::start(&server.base_url);
    let (rec, _) = run(&proxy.base_url);
    assert!(!rec.failed(), "{:?}", rec.outcome);
    let turns: Vec<Value> = proxy
        .exchanges()
        .into_iter()
        .map(|e| {
            // What varies per run or machine (ids, clock, the server's model path) is left out.
            let mut response = e.response;
            if let Some(o) = response.as_object_mut() {
                for k in ["id", "created", "model", "system_fingerprint"] {
                    o.remove(k);
                }
            }
            json!({"request": e.request, "response": response})
        })
        .collect();
    let doc = json!({
        "about": "Gemma 3 270M (Q4_K_M) on llama-server, temperature 0, grammar-constrained; \
                  the default llm planner on synthetic world seed 0, first val_unseen episode.",
        "outcome": format!("{:?}", rec.outcome),
        "trajectory": viewpoints(&rec),
        "turns": turns,
    });
    std::fs::create_dir_all(transcript_path().parent().unwrap()).unwrap();
    std::fs::write(transcript_path(), serde_json::to_string_pretty(&doc).unwrap() + "\n").unwrap();
    eprintln!("recorded {} turns, outcome {:?}", doc["turns"].as_array().unwrap().len(), rec.outcome);
}

#[test]
fn a_recorded_transcript_replays_exactly() {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(transcript_path()).unwrap()).unwrap();
    let turns = doc["turns"].as_array().unwrap();
    let script: Vec<Reply> = turns
        .iter()
        .map(|t| {
            let r = &t["response"];
            Reply::answer(
                r["choices"][0]["message"]["content"].as_str().unwrap(),
                r["usage"]["prompt_tokens"].as_u64().unwrap(),
                r["usage"]["completion_tokens"].as_u64().unwrap(),
            )
        })
        .collect();
    let server = ScriptedServer::start(script);
    let (rec, planner) = run(&server.base_url);
    let received = server.received();
    assert_eq!(received.len(), turns.len(), "as many requests as recorded");
    for (i, (got, want)) in received.iter().zip(turns).enumerate() {
        // The model name and URL are the run's; everything the planner writes must match.
        for key in ["messages", "grammar", "temperature", "max_tokens", "seed"] {
            assert_eq!(got.body[key], want["request"][key], "request {i}: `{key}` differs");
        }
    }
    assert_eq!(format!("{:?}", rec.outcome), doc["outcome"].as_str().unwrap());
    let want: Vec<String> = serde_json::from_value(doc["trajectory"].clone()).unwrap();
    assert_eq!(viewpoints(&rec), want);
    let sum = |k: &str| turns.iter().map(|t| t["response"]["usage"][k].as_u64().unwrap()).sum::<u64>();
    let usage = planner.episode_usage();
    assert_eq!((usage.prompt_tokens, usage.completion_tokens), (sum("prompt_tokens"), sum("completion_tokens")));
    assert_eq!((usage.reasks, usage.fallbacks), (0, 0), "the real model's answers were all valid");
}
