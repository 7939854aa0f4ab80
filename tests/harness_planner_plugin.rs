//! A planner cdylib through the harness: `vlnbound run` with `[planner] plugin =
//! "follow-directions"` (examples/planner-plugin) on the synthetic world gives valid results in
//! which the plugin planned, several hops per call. Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use harness_common::{assert_valid_trajectories, bin, results, run, summary_arm};
use vlnbound_core::Split;

const LIB: &str = "libvlnbound_follow_directions.so";

fn require_plugin() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in [LIB, "libvlnbound_ideal_masking.so"] {
        assert!(
            dir.join(lib).exists(),
            "{lib} missing in {}: build it with `cargo build --workspace` (or `cargo build -p vlnbound-follow-directions`) before the tests",
            dir.display()
        );
    }
}

fn experiment(dir: &std::path::Path, planner_params: &str) -> std::path::PathBuf {
    let text = format!(
        r#"
[experiment]
name = "planner-plugin-test"
seeds = [0]
max_steps = 12
[dataset]
kind = "synthetic"
seed = 5
houses = 4
split = "val_unseen"
sample = 8
[vocabulary]
kind = "normalizing"
[planner]
plugin = "follow-directions"
params = {{ {planner_params} }}
[[arms]]
name = "ideal"
[[arms.perception]]
plugin = "ideal-masking"
params = {{ retention = 1.0 }}
"#
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_planner_plugin_plans_valid_episodes_through_the_harness() {
    require_plugin();
    let d = vlnbound_testkit::scratch_dir("harness", "planner-plugin");
    let exp = experiment(&d, "max_hops = 3");
    let out = d.join("out");
    run(&exp, &out);
    let lines = results(&out);
    assert_eq!(lines.len(), 8, "8 episodes x 1 arm x 1 seed");
    assert_valid_trajectories(&lines, 5, 4, Split::ValUnseen);
    let calls: u64 = lines.iter().map(|r| r["planner_calls"].as_u64().unwrap()).sum();
    let nodes: u64 = lines.iter().map(|r| r["time_nodes"].as_u64().unwrap()).sum();
    assert!(lines.iter().all(|r| r["planner_calls"].as_u64().unwrap() > 0), "the plugin planned every episode");
    // It went somewhere: trajectories longer than the start alone.
    assert!(lines.iter().any(|r| r["trajectory"].as_array().unwrap().len() > 2));
    // An offline planner: no tokens.
    assert!(lines.iter().all(|r| r["usage"]["prompt_tokens"] == 0 && r["usage"]["llm_calls"] == 0));
    let arm = summary_arm(&out, "ideal");
    let per_step = arm["planner"]["calls_per_step"].as_f64().unwrap();
    assert!((per_step - calls as f64 / nodes as f64).abs() < 1e-9, "{per_step} vs {calls}/{nodes}");

    // With one hop per subgoal the same planner is asked more often per step: the multi-hop
    // subgoals are what lowers the rate.
    let exp1 = experiment(&d, "max_hops = 1");
    let out1 = d.join("out1");
    run(&exp1, &out1);
    let lines1 = results(&out1);
    assert_valid_trajectories(&lines1, 5, 4, Split::ValUnseen);
    let per_step1 = summary_arm(&out1, "ideal")["planner"]["calls_per_step"].as_f64().unwrap();
    assert!(per_step < per_step1, "calls/step with 3 hops {per_step} vs 1 hop {per_step1}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_plugin_parameters_are_reported_before_any_episode() {
    require_plugin();
    let d = vlnbound_testkit::scratch_dir("harness", "planner-plugin-bad");
    let exp = experiment(&d, "max_hop = 3");
    let o = std::process::Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &d.join("out").to_string_lossy(), "-q"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("exp.toml:") && err.contains("follow-directions") && err.contains("max_hop"), "{err}");
    assert!(!d.join("out").join("results.jsonl").exists());
    let _ = std::fs::remove_dir_all(&d);
}
