//! Benchmark of `vlnbound eval` end to end (process start, loading the split and its graphs,
//! reading the submission, scoring, printing) on a full val_unseen submission of reference
//! paths, against the Python reference evaluator (`tests/reference/r2r_eval.py`, the official
//! evaluation's logic with all-pairs shortest paths) on the same input, in the same run.
//!
//! `cargo bench --bench eval` (needs `VLNBOUND_DATA`). Target: median <= 30 ms.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use vlnbound_core::{Prediction, Split, TrajectoryPoint};
use vlnbound_r2r::{Dataset, write_predictions};

const RUNS: usize = 9;
const PYTHON_RUNS: usize = 5;
const TARGET_MS: f64 = 30.0;

fn main() {
    let Some(data_dir) = std::env::var_os("VLNBOUND_DATA").map(PathBuf::from) else {
        if std::env::var("VLNBOUND_REQUIRE_DATA").as_deref() == Ok("1") {
            panic!("VLNBOUND_REQUIRE_DATA=1 but VLNBOUND_DATA is not set");
        }
        println!("eval bench: VLNBOUND_DATA is not set; skipping");
        return;
    };
    let dataset = Dataset::load(&data_dir, Split::ValUnseen).expect("load val_unseen");
    let predictions: Vec<Prediction> = dataset
        .episodes()
        .iter()
        .map(|e| Prediction {
            instr_id: e.instr_id.clone(),
            trajectory: e.path.iter().map(|vp| TrajectoryPoint { viewpoint: vp.clone(), heading_rad: 0.5, elevation_rad: 0.0 }).collect(),
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("vlnbound-bench-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let preds = dir.join("val_unseen_reference.json");
    write_predictions(&preds, &predictions).expect("write submission");

    let exe = env!("CARGO_BIN_EXE_vlnbound");
    let rust = Command::new(exe).args(["eval", "--split", "val_unseen", "--preds"]).arg(&preds).arg("--data").arg(&data_dir).to_owned();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/r2r_eval.py");
    let python = Command::new("python3")
        .arg(&script)
        .args(["--split", "val_unseen", "--summary-only", "--preds"])
        .arg(&preds)
        .arg("--data")
        .arg(&data_dir)
        .to_owned();

    let rust_ms = median_ms(rust, RUNS);
    let python_ms = median_ms(python, PYTHON_RUNS);
    println!("eval val_unseen ({} trajectories), end to end, median of {RUNS} runs: {rust_ms:.1} ms", predictions.len());
    println!("python reference evaluator, median of {PYTHON_RUNS} runs: {python_ms:.1} ms");
    println!("speed-up: {:.1}x; target <= {TARGET_MS} ms: {}", python_ms / rust_ms, if rust_ms <= TARGET_MS { "met" } else { "NOT met" });
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `cmd` once to warm the file cache, then `runs` times; the median wall time in ms.
fn median_ms(mut cmd: Command, runs: usize) -> f64 {
    let run = |cmd: &mut Command| -> Duration {
        let t = Instant::now();
        let out = cmd.output().expect("start the command");
        let elapsed = t.elapsed();
        assert!(out.status.success(), "{cmd:?} failed: {}", String::from_utf8_lossy(&out.stderr));
        elapsed
    };
    run(&mut cmd);
    let mut times: Vec<Duration> = (0..runs).map(|_| run(&mut cmd)).collect();
    times.sort();
    times[runs / 2].as_secs_f64() * 1e3
}
