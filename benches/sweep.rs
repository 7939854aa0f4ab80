//! Benchmark of the paper's full simulated sweep: val_unseen, 2349 instructions x (5 retention
//! and 5 drift arms) = 23,490 episode runs with the landmark planner on all cores, end to end
//! (process start, loading, episodes, analyses, writing every output). Also: resuming the
//! finished 23,490-record run (reopen the journal, skip everything, rewrite the outputs).
//! Baseline in the same run: the same sweep on one worker.
//!
//! `cargo build --release --workspace && cargo bench --bench sweep` (needs `VLNBOUND_DATA`;
//! without it the sweep runs on the synthetic world instead and says so). Target: <= 2 s.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

const RUNS: usize = 3;
const TARGET_S: f64 = 2.0;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = vlnbound_testkit::vlnbound_bin!();
    let plugins = exe.parent().expect("binary dir").join("libvlnbound_ideal_masking.so");
    if !plugins.exists() {
        println!("sweep bench: {} is missing; run `cargo build --release --workspace` first", plugins.display());
        return;
    }
    let config = match std::env::var_os("VLNBOUND_DATA") {
        Some(_) => root.join("benches/configs/sweep_val_unseen.toml"),
        None => {
            println!("sweep bench: VLNBOUND_DATA is not set; running the synthetic-world sweep instead");
            root.join("benches/configs/sweep_synthetic.toml")
        }
    };
    let dir = std::env::temp_dir().join(format!("vlnbound-bench-sweep-{}", std::process::id()));
    let run = |workers: &str, out: &Path, resume: bool| -> f64 {
        let mut cmd = Command::new(&exe);
        cmd.arg("run").arg(&config).arg("--out").arg(out).args(["-q", "--workers", workers]);
        if resume {
            cmd.arg("--resume");
        } else {
            let _ = std::fs::remove_dir_all(out);
        }
        let t = Instant::now();
        let o = cmd.output().expect("run vlnbound");
        assert!(o.status.success(), "vlnbound run failed: {}", String::from_utf8_lossy(&o.stderr));
        t.elapsed().as_secs_f64()
    };
    let out = dir.join("sweep");
    run("0", &out, false); // warm the page cache
    let mut all: Vec<f64> = (0..RUNS).map(|_| run("0", &out, false)).collect();
    let mut one: Vec<f64> = (0..RUNS).map(|_| run("1", &dir.join("one"), false)).collect();
    let mut resume: Vec<f64> = (0..RUNS).map(|_| run("0", &out, true)).collect();
    let records =
        std::fs::read(out.join("results.jsonl")).map(|b| b.iter().filter(|&&c| c == b'\n').count()).unwrap_or(0);
    let (m_all, m_one, m_res) = (median(&mut all), median(&mut one), median(&mut resume));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "sweep ({records} episode runs, {cores} cores), end to end, median of {RUNS}: {m_all:.2} s ({:.0} episode runs/s)",
        records as f64 / m_all
    );
    println!(
        "baseline, same sweep on 1 worker, median of {RUNS}: {m_one:.2} s; parallel speed-up {:.2}x",
        m_one / m_all
    );
    println!(
        "resume of the finished run (reopen {records} records, rewrite outputs), median of {RUNS}: {m_res:.3} s ({:.1}% of the sweep)",
        100.0 * m_res / m_all
    );
    println!("target <= {TARGET_S} s: {}", if m_all <= TARGET_S { "met" } else { "NOT met" });
    let _ = std::fs::remove_dir_all(&dir);
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
