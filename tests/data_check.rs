//! `vlnbound data check`: counts on the real data, and every problem listed on a broken
//! directory.

mod eval_common;

use eval_common::*;
use serde_json::json;

#[test]
fn passes_on_the_real_data_and_prints_counts() {
    let Some(data) = data_dir() else { return };
    let out = vlnbound(&["data", "check", "--data"]).arg(&data).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    println!("{stdout}");
    let value = |label: &str| -> u64 {
        let line =
            stdout.lines().find(|l| l.trim_start().starts_with(label)).unwrap_or_else(|| panic!("{label} in {stdout}"));
        line[line.find(label).unwrap() + label.len()..].split_whitespace().next().unwrap().parse().unwrap()
    };
    assert_eq!(value("scans"), 90);
    assert_eq!(value("episodes val_unseen"), 2349);
    assert_eq!(value("episodes train"), 14039);
    assert!(value("viewpoints (included)") > 10_000);
    assert!(value("edges") > value("viewpoints (included)"));
    // One object table per R2R scan; boxes are annotated (VLA-3D scan) or estimated.
    assert_eq!(value("object tables (R2R)"), 72);
    let objects = value("objects");
    assert!(objects > 10_000, "{objects}");
    assert!(value("boxes annotated") > 0);
    assert_eq!(value("boxes annotated") + value("boxes estimated"), objects);
    assert!(stdout.contains("ok: no problems found"));
}

#[test]
fn lists_every_problem_of_a_broken_directory() {
    let dir = mini_world("data-check-broken");
    // A path in a scan without connectivity, a malformed val_seen, no train split, and none of
    // the label / REVERIE / NavGPT / VLA-3D files.
    let val_unseen = json!([
        {"path_id": 1, "scan": "mini", "heading": 0.0, "path": ["a", "b", "c"], "instructions": ["x"], "distance": 4.0},
        {"path_id": 5, "scan": "ghost", "heading": 0.0, "path": ["g1", "g2"], "instructions": ["y"], "distance": 1.0},
        {"path_id": 6, "scan": "mini", "heading": 0.0, "path": ["a", "c"], "instructions": ["z"], "distance": 4.0},
    ]);
    std::fs::write(dir.join("r2r/R2R_val_unseen.json"), serde_json::to_string_pretty(&val_unseen).unwrap()).unwrap();
    std::fs::write(dir.join("r2r/R2R_val_seen.json"), "[{\"path_id\": 3,\n  \"scan\" \"mini\"}]").unwrap();
    std::fs::write(dir.join("mp3d/connectivity/scans.txt"), "mini\n").unwrap();
    let out = vlnbound(&["data", "check", "--data"]).arg(&dir).output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    for expected in [
        "R2R_train.json",
        "R2R_val_seen.json:2:10",
        "path_id 5 is in scan `ghost`",
        "ghost_connectivity.json: missing",
        "path_id 6 (scan `mini`): no edge between consecutive viewpoints `a` and `c`",
        "labels/mpcat40.tsv: missing",
        "reverie_bbox/mini.json: missing",
        "navgpt/objects_list/mini.json: missing",
        "5q7pvUzZiYa_object_result.csv: missing",
    ] {
        assert!(stderr.contains(expected), "`{expected}` not in\n{stderr}");
    }
    // The counts of what did load are still printed.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("episodes val_unseen") && stdout.contains("scans"), "{stdout}");
}
