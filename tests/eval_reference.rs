//! `vlnbound eval` against the Python reference evaluator (`tests/reference/r2r_eval.py`, the
//! official evaluation's logic in plain Python) on generated submissions: every summary figure
//! and every per-episode value must agree to 1e-9, and both must reject the same invalid
//! submissions.

mod eval_common;

use std::path::Path;

use eval_common::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use vlnbound_core::Split;
use vlnbound_r2r::Dataset;

const TOLERANCE: f64 = 1e-9;

/// Runs both evaluators on `preds` and compares everything; returns the Rust summary.
fn compare(data: &Path, split: &str, preds: &Path, lazy: bool) -> Value {
    let out_json = preds.with_extension("eval.json");
    let rust = run_eval(data, split, preds, Some(&out_json));
    assert!(rust.status.success(), "vlnbound eval failed: {}", String::from_utf8_lossy(&rust.stderr));
    let ours: Value = serde_json::from_slice(&std::fs::read(&out_json).unwrap()).unwrap();
    let py = run_reference(data, split, preds, lazy);
    assert!(py.status.success(), "reference failed: {}", String::from_utf8_lossy(&py.stderr));
    let theirs: Value = serde_json::from_slice(&py.stdout).unwrap();
    let (s, r) = (&ours["summary"], &theirs["summary"]);
    assert_eq!(s["episodes"], r["episodes"], "{preds:?}");
    for (mine, official) in [
        ("sr", "success_rate"),
        ("osr", "oracle_rate"),
        ("spl", "spl"),
        ("ne_m", "nav_error"),
        ("oracle_error_m", "oracle_error"),
        ("tl_m", "lengths"),
        ("steps", "steps"),
        ("ndtw", "ndtw"),
        ("sdtw", "sdtw"),
        ("cls", "cls"),
    ] {
        let (a, b) = (s[mine].as_f64().unwrap(), r[official].as_f64().unwrap());
        assert!((a - b).abs() <= TOLERANCE, "{preds:?}: {mine} = {a} but the reference's {official} = {b}");
    }
    let episodes = ours["episodes"].as_array().unwrap();
    assert_eq!(episodes.len() as u64, r["episodes"].as_u64().unwrap());
    for e in episodes {
        let id = e["instr_id"].as_str().unwrap();
        let p = &theirs["episodes"][id];
        assert_eq!(e["success"], p["success"], "{id}");
        assert_eq!(e["oracle_success"], p["oracle_success"], "{id}");
        assert_eq!(e["steps"], p["steps"], "{id}");
        for (mine, official) in [
            ("nav_error_m", "nav_error"),
            ("oracle_error_m", "oracle_error"),
            ("trajectory_length_m", "length"),
            ("shortest_path_m", "shortest_path_length"),
            ("spl", "spl"),
            ("ndtw", "ndtw"),
            ("sdtw", "sdtw"),
            ("cls", "cls"),
        ] {
            let (a, b) = (e[mine].as_f64().unwrap(), p[official].as_f64().unwrap());
            assert!((a - b).abs() <= TOLERANCE, "{id}: {mine} = {a} but the reference's {official} = {b}");
        }
    }
    ours["summary"].clone()
}

fn submissions(dataset: &Dataset) -> Vec<(&'static str, Vec<Value>)> {
    let kinds =
        [Kind::Reference, Kind::Shortest, Kind::StopAtStart, Kind::RandomWalk(12), Kind::Overshoot, Kind::LoopBack];
    vec![
        ("reference", submission(dataset, 1, |_| Kind::Reference)),
        ("stop", submission(dataset, 2, |_| Kind::StopAtStart)),
        ("walk3", submission(dataset, 3, |_| Kind::RandomWalk(3))),
        ("walk15", submission(dataset, 4, |_| Kind::RandomWalk(15))),
        ("overshoot", submission(dataset, 5, |_| Kind::Overshoot)),
        ("mixed", submission(dataset, 6, move |rng: &mut ChaCha8Rng| kinds[rng.random_range(0..kinds.len())])),
    ]
}

fn agree_on_split(split: Split, lazy: bool) {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, split).unwrap();
    let dir = scratch_dir(&format!("reference-{split}"));
    for (name, entries) in submissions(&dataset) {
        let preds = write_submission(&dir, &format!("{name}.json"), &entries);
        let s = compare(&data, split.as_str(), &preds, lazy);
        let f = |k: &str| s[k].as_f64().unwrap();
        println!(
            "{split} {name}: SR {:.4} OSR {:.4} SPL {:.4} NE {:.3} TL {:.3} nDTW {:.4}",
            f("sr"),
            f("osr"),
            f("spl"),
            f("ne_m"),
            f("tl_m"),
            f("ndtw")
        );
    }
}

#[test]
fn matches_the_reference_on_val_unseen() {
    agree_on_split(Split::ValUnseen, false);
}

#[test]
fn matches_the_reference_on_val_seen() {
    agree_on_split(Split::ValSeen, true);
}

#[test]
fn ignores_the_same_entries_as_the_reference() {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, Split::ValUnseen).unwrap();
    let dir = scratch_dir("reference-ignored");
    let mut entries = submission(
        &dataset,
        7,
        |rng: &mut ChaCha8Rng| if rng.random_bool(0.5) { Kind::RandomWalk(6) } else { Kind::Reference },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    entries.shuffle(&mut rng);
    // Repeats after the first (scored once, with the first trajectory) and unknown ids.
    let repeats: Vec<Value> = entries
        .iter()
        .take(40)
        .map(|e| json!({"instr_id": e["instr_id"], "trajectory": [["nowhere", 0, 0]]}))
        .collect();
    entries.extend(repeats);
    entries.push(json!({"instr_id": "999999_0", "trajectory": [["nowhere", 0, 0]]}));
    entries.push(json!({"instr_id": "4332_7", "trajectory": []}));
    let preds = write_submission(&dir, "ignored.json", &entries);
    let s = compare(&data, "val_unseen", &preds, true);
    assert_eq!(s["episodes"], 2349);
    let out = run_eval(&data, "val_unseen", &preds, None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("ignored 2 entries") && stderr.contains("ignored 40 repeated"), "{stderr}");
}

#[test]
fn rejects_what_the_reference_rejects() {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, Split::ValUnseen).unwrap();
    let dir = scratch_dir("reference-rejects");
    let good = submission(&dataset, 9, |_| Kind::Reference);
    let ep = &dataset.episodes()[5];
    let g = dataset.graph(&ep.scan).unwrap();
    let far =
        (0..g.len() as u32).find(|&v| !g.has_edge(dataset.reference(5)[0], v) && v != dataset.reference(5)[0]).unwrap();
    type Mutation<'a> = Box<dyn Fn(&mut Vec<Value>) + 'a>;
    let cases: Vec<(&str, Mutation<'_>, String)> = vec![
        (
            "missing",
            Box::new(|e: &mut Vec<Value>| {
                e.remove(5);
            }),
            "1 of 2349".to_string(),
        ),
        (
            "wrong-start",
            Box::new(|e: &mut Vec<Value>| {
                e[5]["trajectory"].as_array_mut().unwrap().remove(0);
            }),
            ep.instr_id.clone(),
        ),
        (
            "no-edge",
            Box::new(move |e: &mut Vec<Value>| {
                let t = e[5]["trajectory"].as_array_mut().unwrap();
                t.insert(1, json!([g.id(far), 0.0, 0.0]));
            }),
            g.id(far).to_string(),
        ),
        (
            "unknown-vp",
            Box::new(|e: &mut Vec<Value>| {
                e[5]["trajectory"].as_array_mut().unwrap().push(json!(["nowhere", 0.0, 0.0]));
            }),
            "nowhere".into(),
        ),
    ];
    for (name, mutate, expected) in cases {
        let mut entries = good.clone();
        mutate(&mut entries);
        let preds = write_submission(&dir, &format!("{name}.json"), &entries);
        let ours = run_eval(&data, "val_unseen", &preds, None);
        let theirs = run_reference(&data, "val_unseen", &preds, true);
        assert!(!ours.status.success() && !theirs.status.success(), "{name}: both must reject");
        let msg = String::from_utf8_lossy(&ours.stderr);
        assert!(msg.contains(&expected) && msg.contains(&format!("{name}.json")), "{name}: {msg}");
    }
}
