//! Sensor frames in the loop: an arm whose plugin reads frames gets a rendered turn at every
//! viewpoint (the `fixture-frames` plugin checks count, pose and depth, and fails the episode
//! otherwise), an ideal arm beside it needs none, bad `[sensor]` values are named with their
//! position, and an arm that needs frames on a scan without geometry is refused before the run.
//! Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness_common::{assert_valid_trajectories, bin, results, run, run_with_failed_arms};
use vlnbound_core::Split;

/// A plugin directory holding the misbehaving library under its `fixture_frames` file name.
fn frames_plugin_dir(dir: &Path) -> PathBuf {
    let plugins = dir.join("plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    let lib = |n: &str| format!("{}{n}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let from = bin().parent().unwrap().join(lib("vlnbound_fixture_misbehaving"));
    assert!(from.is_file(), "{} missing: run `cargo build --workspace` before the tests", from.display());
    std::fs::copy(&from, plugins.join(lib("fixture_frames"))).unwrap();
    plugins
}

fn experiment(dir: &Path, dataset: &str, sensor: &str) -> PathBuf {
    let plugins = frames_plugin_dir(dir);
    let text = format!(
        r#"
[experiment]
name = "frames-test"
plugin_dirs = ["{}"]
[dataset]
{dataset}
[sensor]
{sensor}
[[arms]]
name = "reads-frames"
role = "real"
[[arms.perception]]
plugin = "fixture-frames"
params = {{ frames = 8 }}
[[arms]]
name = "ideal"
[[arms.perception]]
plugin = "ideal-masking"
params = {{ retention = 1.0 }}
"#,
        plugins.display()
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const SYNTHETIC: &str = "kind = \"synthetic\"\nseed = 5\nhouses = 3\nsplit = \"val_unseen\"\nsample = 12";
const SMALL_SENSOR: &str = "width = 32\nheight = 24\nframes_per_turn = 8\ncache_mb = 4";

#[test]
fn an_arm_that_reads_frames_gets_a_rendered_turn_at_every_viewpoint() {
    let dir = vlnbound_testkit::TempDir::new("harness", "frames");
    let exp = experiment(&dir.0, SYNTHETIC, SMALL_SENSOR);
    let out = dir.0.join("run");
    run(&exp, &out);
    let lines = results(&out);
    assert_eq!(lines.len(), 24, "12 episodes x 2 arms");
    // The fixture fails an episode on a missing, short or misplaced turn: none failed.
    assert_valid_trajectories(&lines, 5, 3, Split::ValUnseen);
    let frames_arm: Vec<_> = lines.iter().filter(|r| r["arm"] == "reads-frames").collect();
    assert_eq!(frames_arm.len(), 12);
    // The resolved sensor settings are written with the run.
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(manifest["experiment"]["sensor"]["config"]["frames_per_turn"], 8, "{manifest}");
}

#[test]
fn a_turn_of_the_wrong_size_fails_the_episode_with_the_plugin_named() {
    let dir = vlnbound_testkit::TempDir::new("harness", "frames-short");
    let exp = experiment(&dir.0, SYNTHETIC, "width = 32\nheight = 24\nframes_per_turn = 4");
    // Every episode's own failure is checked below: no circuit breaker.
    let text = std::fs::read_to_string(&exp)
        .unwrap()
        .replace("[experiment]\n", "[experiment]\nmax_consecutive_failures = 0\n");
    std::fs::write(&exp, text).unwrap();
    let out = dir.0.join("run");
    run_with_failed_arms(&exp, &out, &["reads-frames"]);
    let lines = results(&out);
    let failed: Vec<_> = lines.iter().filter(|r| r["arm"] == "reads-frames").collect();
    assert!(!failed.is_empty());
    for r in failed {
        assert_eq!(r["outcome"], "failed");
        let f = r["failure"].as_str().unwrap();
        assert!(f.contains("fixture-frames") && f.contains("8 expected), got 4"), "{f}");
    }
    assert!(lines.iter().filter(|r| r["arm"] == "ideal").all(|r| r["outcome"] != "failed"));
}

#[test]
fn bad_sensor_settings_are_named_with_their_position() {
    let dir = vlnbound_testkit::TempDir::new("harness", "frames-bad");
    for (sensor, key, line) in [
        ("width = 32\nhfov_deg = 0.0", "sensor.hfov_deg", 13),
        ("width = 0", "sensor.width", 12),
        ("hight = 3", "sensor.hight", 12),
    ] {
        let exp = experiment(&dir.0, SYNTHETIC, sensor);
        let o = Command::new(bin()).args(["config", "check", &exp.to_string_lossy()]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{sensor}: accepted");
        assert!(err.contains(&format!("exp.toml:{line}:1")) && err.contains(key), "{sensor}: {err}");
    }
}

#[test]
fn frames_on_a_scan_without_geometry_are_refused_before_the_run() {
    let Some(data) = vlnbound_testkit::data_dir() else { return };
    let dir = vlnbound_testkit::TempDir::new("harness", "frames-nogeometry");
    // val_unseen scan 2azQ1b91cZZ has connectivity and objects but no annotated boxes.
    let dataset = format!(
        "kind = \"r2r\"\nsplit = \"val_unseen\"\ndata = \"{}\"\nscans = [\"2azQ1b91cZZ\"]\nsample = 3",
        data.display()
    );
    let exp = experiment(&dir.0, &dataset, SMALL_SENSOR);
    let out = dir.0.join("run");
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("arm `reads-frames`") && err.contains("plugin `fixture-frames`") && err.contains("2azQ1b91cZZ"),
        "{err}"
    );
    assert!(!out.join("results.jsonl").exists(), "refused before the run directory is written");
}
