//! The loaders, `vlnbound eval` and `vlnbound data check` on the synthetic world written in the
//! real data's layout: no real data needed.

mod eval_common;

use eval_common::*;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use vlnbound_core::Split;
use vlnbound_r2r::Dataset;
use vlnbound_synth::{SynthConfig, World};

fn synthetic_world(name: &str) -> std::path::PathBuf {
    let dir = scratch_dir(name);
    World::generate(&SynthConfig::default()).unwrap().write(&dir).unwrap();
    dir
}

#[test]
fn splits_load_with_their_graphs() {
    let dir = synthetic_world("synth-load");
    for split in [Split::Train, Split::ValSeen, Split::ValUnseen] {
        let dataset = Dataset::load(&dir, split).unwrap();
        assert!(!dataset.episodes().is_empty(), "{split}");
        for (i, e) in dataset.episodes().iter().enumerate() {
            let g = dataset.graph(&e.scan).unwrap();
            let r = dataset.reference(i);
            assert!(r.windows(2).all(|w| g.has_edge(w[0], w[1])), "{}", e.instr_id);
            let length: f64 = r.windows(2).map(|w| g.edge_length(w[0], w[1]).unwrap()).sum();
            assert!((length - e.distance_m.unwrap()).abs() < 0.01, "{}", e.instr_id);
        }
    }
}

#[test]
fn eval_scores_reference_paths_perfectly_and_matches_the_reference_on_walks() {
    let dir = synthetic_world("synth-eval");
    let dataset = Dataset::load(&dir, Split::ValUnseen).unwrap();
    let preds = write_submission(&dir, "reference.json", &submission(&dataset, 21, |_| Kind::Reference));
    let json_out = dir.join("eval.json");
    let out = run_eval(&dir, "val_unseen", &preds, Some(&json_out));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&std::fs::read(&json_out).unwrap()).unwrap();
    let s = &v["summary"];
    assert_eq!((s["sr"].as_f64(), s["spl"].as_f64(), s["ne_m"].as_f64()), (Some(1.0), Some(1.0), Some(0.0)));
    assert_eq!(s["episodes"].as_u64(), Some(dataset.episodes().len() as u64));

    let walks = submission(
        &dataset,
        22,
        |rng: &mut ChaCha8Rng| if rng.random_bool(0.3) { Kind::Overshoot } else { Kind::RandomWalk(10) },
    );
    let preds = write_submission(&dir, "walks.json", &walks);
    let out = run_eval(&dir, "val_unseen", &preds, Some(&json_out));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ours: Value = serde_json::from_slice(&std::fs::read(&json_out).unwrap()).unwrap();
    let py = run_reference(&dir, "val_unseen", &preds, false);
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let theirs: Value = serde_json::from_slice(&py.stdout).unwrap();
    for (mine, official) in [
        ("sr", "success_rate"),
        ("osr", "oracle_rate"),
        ("spl", "spl"),
        ("ne_m", "nav_error"),
        ("tl_m", "lengths"),
        ("ndtw", "ndtw"),
        ("cls", "cls"),
    ] {
        let (a, b) = (ours["summary"][mine].as_f64().unwrap(), theirs["summary"][official].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9, "{mine}: {a} vs {b}");
    }
}

#[test]
fn data_check_passes_on_the_synthetic_world() {
    let dir = synthetic_world("synth-check");
    let out = vlnbound(&["data", "check", "--data"]).arg(&dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("own object tables") && stdout.contains("boxes synthetic"), "{stdout}");
    // Removing one object table is reported.
    let table = std::fs::read_dir(dir.join("objects")).unwrap().next().unwrap().unwrap().path();
    std::fs::remove_file(&table).unwrap();
    let out = vlnbound(&["data", "check", "--data"]).arg(&dir).output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&table.display().to_string()) && stderr.contains("missing"), "{stderr}");
}
