//! Shared by `harness_llm`, `harness_planner_plugin` and `harness_audit`: run the real `vlnbound` binary on a
//! synthetic experiment, read its results back, and check every trajectory against the world.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use vlnbound_core::Split;
use vlnbound_core::metrics::validate_trajectory;
use vlnbound_synth::{SynthConfig, World};

pub fn bin() -> PathBuf {
    vlnbound_testkit::vlnbound_bin!()
}

/// `vlnbound run <exp> --out <out> -q`; panics with stderr on failure.
pub fn run(exp: &Path, out: &Path) {
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "vlnbound run {} failed:\n{}", exp.display(), String::from_utf8_lossy(&o.stderr));
}

/// `vlnbound run <exp> --out <out> -q` whose arms `failed` fail beyond the allowed share: exit
/// code 3 (`vlnbound::exit::ARMS_FAILED`) after every output is written, each arm named.
pub fn run_with_failed_arms(exp: &Path, out: &Path, failed: &[&str]) {
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(vlnbound::exit::ARMS_FAILED.into()), "vlnbound run {}:\n{err}", exp.display());
    for arm in failed {
        assert!(err.contains(&format!("arm `{arm}`: ")), "arm `{arm}` is not named: {err}");
    }
}

/// The lines of `results.jsonl`.
pub fn results(out: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    text.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// `summary.json`, and the arm named `arm` in it.
pub fn summary_arm(out: &Path, arm: &str) -> serde_json::Value {
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    s["arms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == arm)
        .unwrap_or_else(|| panic!("no arm `{arm}` in {s}"))
        .clone()
}

/// Checks every result line's trajectory with the official rules (starts at the reference
/// start, moves along graph edges) on the synthetic world of `seed` and `houses`.
pub fn assert_valid_trajectories(results: &[serde_json::Value], seed: u64, houses: u32, split: Split) {
    let world = World::generate(&SynthConfig { seed, houses, ..SynthConfig::default() }).unwrap();
    let episodes = world.episodes(split);
    for r in results {
        let id = r["instr_id"].as_str().unwrap();
        assert_ne!(r["outcome"], "failed", "{id}: {}", r["failure"]);
        let ep =
            episodes.iter().find(|e| e.instr_id == id).unwrap_or_else(|| panic!("{id} is not a {split:?} episode"));
        let graph = world.graph(&ep.scan).unwrap();
        let reference: Vec<_> = ep.path.iter().map(|v| graph.require(v).unwrap()).collect();
        let nodes: Vec<_> = r["trajectory"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| graph.require(p[0].as_str().unwrap()).unwrap())
            .collect();
        validate_trajectory(graph, id, &reference, &nodes).unwrap_or_else(|e| panic!("{id}: invalid trajectory: {e}"));
        assert!(r["time_nodes"].as_u64().unwrap() >= 1);
    }
}
