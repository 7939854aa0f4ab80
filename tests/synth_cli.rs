//! `vlnbound synth` end to end: the written world is scored by `vlnbound eval` (reference
//! paths succeed), and `--draw` writes a floor plan as SVG and PNG.

use std::path::Path;
use std::process::Command;

use serde_json::{Value, json};
use vlnbound_testkit::TempDir;

fn vlnbound(args: &[&str]) -> String {
    let out = Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "vlnbound {args:?} failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn written_world_scores_through_vlnbound_eval() {
    let dir = TempDir::new("synth-cli", "eval");
    let world = dir.0.join("world");
    let printed = vlnbound(&[
        "synth",
        "--seed",
        "11",
        "--houses",
        "4",
        "--paths-per-house",
        "5",
        "--unseen-every",
        "2",
        "--out",
        s(&world),
    ]);
    assert!(printed.contains("val_unseen"), "{printed}");
    for f in ["mp3d/connectivity/scans.txt", "r2r/R2R_train.json", "r2r/R2R_val_seen.json", "r2r/R2R_val_unseen.json"] {
        assert!(world.join(f).is_file(), "{f} missing");
    }
    let scans = std::fs::read_to_string(world.join("mp3d/connectivity/scans.txt")).unwrap();
    assert_eq!(scans.lines().count(), 4);
    for scan in scans.lines() {
        assert!(world.join(format!("mp3d/connectivity/{scan}_connectivity.json")).is_file());
        assert!(world.join(format!("objects/{scan}.json")).is_file());
    }
    // The reference paths as a submission.
    let paths: Vec<Value> =
        serde_json::from_slice(&std::fs::read(world.join("r2r/R2R_val_unseen.json")).unwrap()).unwrap();
    assert!(paths.len() >= 2 * 4, "houses 0 and 2 are val_unseen: {} paths", paths.len());
    let mut preds = Vec::new();
    for p in &paths {
        let traj: Vec<Value> = p["path"].as_array().unwrap().iter().map(|v| json!([v, 0.0, 0.0])).collect();
        for k in 0..p["instructions"].as_array().unwrap().len() {
            preds.push(json!({"instr_id": format!("{}_{k}", p["path_id"]), "trajectory": traj}));
        }
    }
    let preds_path = dir.0.join("preds.json");
    std::fs::write(&preds_path, serde_json::to_vec(&preds).unwrap()).unwrap();
    let out_json = dir.0.join("eval.json");
    vlnbound(&[
        "eval",
        "--data",
        s(&world),
        "--split",
        "val_unseen",
        "--preds",
        s(&preds_path),
        "--json",
        s(&out_json),
    ]);
    let eval: Value = serde_json::from_slice(&std::fs::read(&out_json).unwrap()).unwrap();
    assert_eq!(eval["summary"]["episodes"].as_u64().unwrap() as usize, preds.len());
    assert_eq!(eval["summary"]["sr"].as_f64().unwrap(), 1.0);
    assert!((eval["summary"]["spl"].as_f64().unwrap() - 1.0).abs() < 1e-9, "reference paths are shortest paths");
}

#[test]
fn draw_writes_a_floor_plan_with_text() {
    let dir = TempDir::new("synth-cli", "draw");
    let printed = vlnbound(&["synth", "--draw", "--seed", "11", "--episode", "2003_1", "--out", s(&dir.0)]);
    let stem = dir.0.join("synth-s11-h002_2003_1");
    let (svg, png) = (stem.with_extension("svg"), stem.with_extension("png"));
    assert!(printed.contains(s(&png)), "{printed}");
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    // Title, room labels, object labels and the instruction are text.
    for needle in ["synth-s11-h002", "HALLWAY", "KITCHEN", "Episode 2003_1", "reference path"] {
        assert!(svg_text.contains(needle), "SVG lacks `{needle}`");
    }
    assert!(svg_text.matches("<text").count() > 20);
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png_bytes.len() > 20_000, "a plan with walls, rooms and labels: {} bytes", png_bytes.len());
    // An unknown episode is an error that lists real ones.
    let out = Command::new(vlnbound_testkit::vlnbound_bin!())
        .args(["synth", "--draw", "--seed", "11", "--episode", "2999_0", "--out", s(&dir.0)])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("2001_0"), "{}", String::from_utf8_lossy(&out.stderr));
}
