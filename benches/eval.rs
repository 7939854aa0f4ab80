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

const RUNS: usize = 15;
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
            trajectory: e
                .path
                .iter()
                .map(|vp| TrajectoryPoint { viewpoint: vp.clone(), heading_rad: 0.5, elevation_rad: 0.0 })
                .collect(),
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("vlnbound-bench-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let preds = dir.join("val_unseen_reference.json");
    write_predictions(&preds, &predictions).expect("write submission");

    let rust = || {
        let mut c = Command::new(vlnbound_testkit::vlnbound_bin!());
        c.args(["eval", "--split", "val_unseen", "--preds"]).arg(&preds).arg("--data").arg(&data_dir);
        c
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/r2r_eval.py");
    let python = || {
        let mut c = Command::new("python3");
        c.arg(&script)
            .args(["--split", "val_unseen", "--summary-only", "--preds"])
            .arg(&preds)
            .arg("--data")
            .arg(&data_dir);
        c
    };

    let (rust_ms, rust_cpu_ms) = median_ms(rust, RUNS);
    let (python_ms, python_cpu_ms) = median_ms(python, PYTHON_RUNS);
    println!("machine load average (1 min): {}", load_average());
    println!(
        "vlnbound eval, val_unseen ({} trajectories), end to end: median {rust_ms:.1} ms of {RUNS} runs (mean CPU {rust_cpu_ms:.1} ms)",
        predictions.len()
    );
    println!(
        "python reference evaluator, same input: median {python_ms:.1} ms of {PYTHON_RUNS} runs (mean CPU {python_cpu_ms:.1} ms)"
    );
    println!(
        "speed-up: {:.1}x wall, {:.1}x CPU; target median <= {TARGET_MS} ms: {}",
        python_ms / rust_ms,
        python_cpu_ms / rust_cpu_ms,
        if rust_ms <= TARGET_MS { "met" } else { "NOT met" }
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the command once to warm the file cache, then `runs` times: the median wall time and
/// the mean CPU time (user + system, from the children's times in /proc) in ms.
fn median_ms(cmd: impl Fn() -> Command, runs: usize) -> (f64, f64) {
    let run = || -> Duration {
        let mut c = cmd();
        let t = Instant::now();
        let out = c.output().expect("start the command");
        let elapsed = t.elapsed();
        assert!(out.status.success(), "{c:?} failed: {}", String::from_utf8_lossy(&out.stderr));
        elapsed
    };
    run();
    let cpu_before = children_cpu_ms();
    let mut times: Vec<Duration> = (0..runs).map(|_| run()).collect();
    let cpu_ms = (children_cpu_ms() - cpu_before) / runs as f64;
    times.sort();
    (times[runs / 2].as_secs_f64() * 1e3, cpu_ms)
}

/// User + system time of the finished children of this process, ms (Linux; 0 elsewhere).
fn children_cpu_ms() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    // Fields after the parenthesised command name; cutime and cstime are fields 16 and 17.
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else { return 0.0 };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i - 3).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Linux reports clock ticks of 1/100 s (USER_HZ) here.
    (ticks(16) + ticks(17)) * 10.0
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_default()
}
