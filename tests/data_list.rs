//! Issue 14, item 9: `vlnbound data list` names the scans, viewpoints and episodes of a data
//! directory or of the synthetic world, by the exact ids `perceive` takes.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use vlnbound_core::Split;
use vlnbound_synth::{SynthConfig, World};

fn vlnbound(args: &[&str]) -> Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).env_remove("VLNBOUND_PLUGIN_PATH").output().unwrap()
}

fn ok_stdout(args: &[&str]) -> String {
    let out = vlnbound(args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "vlnbound {args:?} failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// The rows of a column listing: its header's names, then each line split on whitespace.
fn rows(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head = lines.next().unwrap_or_default().split_whitespace().map(str::to_string).collect();
    (head, lines.map(|l| l.split_whitespace().map(str::to_string).collect()).collect())
}

const SEED: &str = "3";
const HOUSES: &str = "2";

#[test]
fn data_list_of_the_synthetic_world_matches_the_world_and_its_written_copy() {
    let world = World::generate(&SynthConfig { seed: 3, houses: 2, ..SynthConfig::default() }).unwrap();
    let listed = ok_stdout(&["data", "list", "--synthetic", SEED, "--houses", HOUSES]);
    let (head, scans) = rows(&listed);
    assert_eq!(head[..4], ["SCAN", "VIEWPOINTS", "WITH_OBJECTS", "OBJECTS"], "{listed}");
    let want: Vec<String> = world.scans().map(str::to_string).collect();
    assert_eq!(scans.iter().map(|r| r[0].clone()).collect::<Vec<_>>(), want);
    for r in &scans {
        let house = world.house(&r[0]).unwrap();
        assert_eq!(r[1], house.graph().len().to_string());
        assert_eq!(r[3], house.objects().objects().len().to_string());
    }
    // The written world lists the same: same ids, same counts.
    let dir = vlnbound_testkit::TempDir::new("data-list", "synth");
    let d = dir.0.to_str().unwrap();
    ok_stdout(&["synth", "--seed", SEED, "--houses", HOUSES, "--out", d]);
    assert_eq!(ok_stdout(&["data", "list", "--data", d]), listed);
    // Episodes of a split, as JSON: every id of the world's split, with its scan and start.
    let json: Value =
        serde_json::from_str(&ok_stdout(&["data", "list", "--data", d, "--split", "val_unseen", "--json"])).unwrap();
    let episodes = world.episodes(Split::ValUnseen);
    assert_eq!(json.as_array().unwrap().len(), episodes.len());
    for (row, e) in json.as_array().unwrap().iter().zip(&episodes) {
        assert_eq!(
            (row["instr_id"].as_str(), row["scan"].as_str()),
            (Some(e.instr_id.as_str()), Some(e.scan.as_str()))
        );
        assert_eq!(row["start_viewpoint"].as_str(), Some(e.start()));
    }
}

#[test]
fn data_list_ids_are_what_perceive_takes() {
    let dir = vlnbound_testkit::TempDir::new("data-list", "perceive");
    let d = dir.0.to_str().unwrap();
    ok_stdout(&["synth", "--seed", SEED, "--houses", HOUSES, "--out", d]);
    let (_, scans) = rows(&ok_stdout(&["data", "list", "--data", d]));
    let scan = scans[0][0].clone();
    // --scan: the viewpoints (how many objects each sees), then the scan's episodes.
    let text = ok_stdout(&["data", "list", "--data", d, "--scan", &scan]);
    let (vp_part, ep_part) = text.split_once("\n\n").expect("viewpoints, a blank line, episodes");
    let (head, viewpoints) = rows(vp_part);
    assert_eq!(head, ["VIEWPOINT", "OBJECTS", "SEES"]);
    let busiest = viewpoints.iter().max_by_key(|r| r[1].parse::<usize>().unwrap()).unwrap();
    let (head, episodes) = rows(ep_part);
    assert_eq!(head[..3], ["INSTR_ID", "SPLIT", "SCAN"]);
    assert!(!episodes.is_empty() && episodes.iter().all(|r| r[2] == scan), "{ep_part}");
    // The exact ids, pasted into perceive: ideal masking at 1 sees what the listing counts.
    let require = vlnbound_testkit::vlnbound_bin!().parent().unwrap().join("libvlnbound_ideal_masking.so");
    assert!(require.is_file(), "{} missing: run `cargo build --workspace` first", require.display());
    let args = ["perceive", "--plugin", "ideal-masking", "--params", "retention = 1.0", "--data", d, "--scan", &scan];
    let mut args: Vec<&str> = args.to_vec();
    args.extend(["--viewpoint", &busiest[0], "--episode", &episodes[0][0]]);
    let seen: Value = serde_json::from_str(&ok_stdout(&args)).unwrap();
    assert_eq!(seen["detections"].as_array().unwrap().len().to_string(), busiest[1], "{seen}");
    assert_eq!(seen["episode"].as_str(), Some(episodes[0][0].as_str()));
}

#[test]
fn data_list_errors_name_what_is_missing() {
    let o = vlnbound(&["data", "list", "--synthetic", SEED, "--houses", HOUSES, "--scan", "no-such-scan"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("`no-such-scan`") && err.contains("seed 3"), "{err}");
    let o = vlnbound(&["data", "list", "--synthetic", SEED, "--split", "test"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no test split"));
    let o = vlnbound(&["data", "list", "--data", "/no/such/dir", "--synthetic", SEED]);
    assert!(!o.status.success(), "--data and --synthetic together are refused");
}

#[test]
fn data_list_on_real_data_lists_the_annotated_scan() {
    let Some(data) = vlnbound_testkit::data_dir() else { return };
    let d = data.to_str().unwrap();
    let (_, scans) = rows(&ok_stdout(&["data", "list", "--data", d]));
    let row = scans.iter().find(|r| r[0] == "5q7pvUzZiYa").expect("the annotated scan");
    let graph = vlnbound_r2r::connectivity::load_graph(Path::new(d), "5q7pvUzZiYa").unwrap();
    assert_eq!(row[1], graph.len().to_string());
    let json: Value =
        serde_json::from_str(&ok_stdout(&["data", "list", "--data", d, "--scan", "5q7pvUzZiYa", "--json"])).unwrap();
    assert_eq!(json["viewpoints"].as_array().unwrap().len(), graph.len());
    assert!(json["viewpoints"].as_array().unwrap().iter().any(|v| v["objects"].as_u64().unwrap() > 0));
}
