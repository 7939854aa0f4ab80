//! Perfect perception is one point (issue item 8): every way of asking for the full ideal
//! observation gives the same episodes. Masking at rho = 1 (instruction-first and seeded random
//! order), drift at phi = 1, aspect at factor 1 and the unmodified ideal observation (the
//! false-positive stage at rate 0 passes the ideal objects on in table order, untouched) differ
//! only in the order of their detections, and the agent canonicalises that order, so each arm's
//! results must be byte-identical to the others' except for the arm name, with the landmark
//! planner in its default and its grounded mode, over the 3 m ideal sets and the
//! sensor-visible ones. Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use harness_common::{assert_valid_trajectories, bin, results, run};
use serde_json::Value;
use vlnbound_core::Split;

/// The perception stages that all observe everything, by arm-name suffix.
const PERFECT: [(&str, &str); 6] = [
    (
        "mask-instruction-first",
        r#"plugin = "ideal-masking"
params = { retention = 1.0, order = "instruction-first" }"#,
    ),
    (
        "mask-random",
        r#"plugin = "ideal-masking"
params = { retention = 1.0, order = "random", seed = 5 }"#,
    ),
    (
        "drift",
        r#"plugin = "ideal-drift"
params = { target_iou = 1.0 }"#,
    ),
    (
        "drift-box-axes",
        r#"plugin = "ideal-drift"
params = { target_iou = 1.0, axes = "box", seed = 3 }"#,
    ),
    (
        "aspect",
        r#"plugin = "ideal-aspect"
params = { factor = 1.0 }"#,
    ),
    (
        "ideal",
        r#"plugin = "ideal-false-positives"
params = { mean_per_viewpoint = 0.0 }"#,
    ),
];

/// The planner modes compared, by arm-name prefix.
const MODES: [(&str, &str); 2] =
    [("default", r#"{ kind = "landmark" }"#), ("grounded", r#"{ kind = "landmark", params = { grounded = true } }"#)];

const WORLD_SEED: u64 = 7;

fn require_plugins() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in [
        "libvlnbound_ideal_masking.so",
        "libvlnbound_ideal_drift.so",
        "libvlnbound_ideal_aspect.so",
        "libvlnbound_ideal_false_positives.so",
    ] {
        assert!(
            dir.join(lib).exists(),
            "{} missing in {}: run `cargo build --workspace` before the tests",
            lib,
            dir.display()
        );
    }
}

/// Every perfect stage under every planner mode, on `houses` synthetic houses.
fn experiment(dir: &Path, houses: u32, sample: usize, ideal_source: &str) -> PathBuf {
    let mut text = format!(
        r#"
[experiment]
name = "perfect-perception"
seeds = [0]
max_steps = 15
[dataset]
kind = "synthetic"
seed = {WORLD_SEED}
houses = {houses}
split = "val_unseen"
sample = {sample}
ideal = "{ideal_source}"
"#
    );
    for (mode, planner) in MODES {
        for (name, stage) in PERFECT {
            text.push_str(&format!(
                "\n[[arms]]\nname = \"{mode}-{name}\"\nplanner = {planner}\n[[arms.perception]]\n{stage}\n"
            ));
        }
    }
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the experiment and checks that, per planner mode, every arm's result lines are the same
/// bytes once the arm name is taken out. Returns the trajectories of each mode, by episode.
fn check_one_point(name: &str, houses: u32, sample: usize, ideal_source: &str) -> BTreeMap<String, Vec<String>> {
    require_plugins();
    let d = vlnbound_testkit::scratch_dir("perfect-perception", name);
    let exp = experiment(&d, houses, sample, ideal_source);
    let out = d.join("run");
    run(&exp, &out);
    let lines = results(&out);
    assert_valid_trajectories(&lines, WORLD_SEED, houses, Split::ValUnseen);
    assert_eq!(lines.len(), MODES.len() * PERFECT.len() * sample, "one line per arm and episode");
    let mut trajectories = BTreeMap::new();
    for (mode, _) in MODES {
        // Per arm: its lines without the arm name, by (seed, instruction).
        let mut by_arm: BTreeMap<String, BTreeMap<(u64, String), String>> = BTreeMap::new();
        for line in &lines {
            let arm = line["arm"].as_str().unwrap();
            if !arm.starts_with(&format!("{mode}-")) {
                continue;
            }
            let key = (line["seed"].as_u64().unwrap(), line["instr_id"].as_str().unwrap().to_string());
            let mut rest = line.clone();
            rest.as_object_mut().unwrap().remove("arm");
            by_arm.entry(arm.to_string()).or_default().insert(key, serde_json::to_string(&rest).unwrap());
        }
        assert_eq!(by_arm.len(), PERFECT.len(), "{mode}: arms {:?}", by_arm.keys().collect::<Vec<_>>());
        let reference_arm = format!("{mode}-ideal");
        let reference = &by_arm[&reference_arm];
        assert_eq!(reference.len(), sample);
        for (arm, got) in &by_arm {
            assert_eq!(got.keys().collect::<Vec<_>>(), reference.keys().collect::<Vec<_>>(), "{arm}: episodes");
            let differing: Vec<String> = got
                .iter()
                .filter(|(k, v)| reference[*k] != **v)
                .map(|(k, v)| format!("{}:\n  {arm}: {v}\n  {reference_arm}: {}", k.1, reference[k]))
                .collect();
            assert!(
                differing.is_empty(),
                "{name}: {} of {} episodes of `{arm}` differ from `{reference_arm}`; the first:\n{}",
                differing.len(),
                got.len(),
                differing[0]
            );
        }
        let traj =
            reference.values().map(|v| serde_json::from_str::<Value>(v).unwrap()["trajectory"].to_string()).collect();
        trajectories.insert(mode.to_string(), traj);
    }
    // The planner parameters did reach the arms: the two modes walk differently somewhere.
    assert_ne!(trajectories["default"], trajectories["grounded"], "{name}: grounded mode changed nothing");
    trajectories
}

#[test]
fn perfect_perception_is_one_point_over_the_object_table_ideal_sets() {
    check_one_point("table", 12, 60, "table");
}

#[test]
fn perfect_perception_is_one_point_over_sensor_visible_ideal_sets() {
    check_one_point("sensor", 3, 20, "sensor");
}
