//! Loading the object tables of all 90 scans: single-threaded (`ObjectSources::build` in a
//! loop) and `load_all_tables` (parallel over scans).
//!
//! Baseline measured in the same run: reading the input files' bytes (REVERIE, NavGPT,
//! connectivity, labels, VLA-3D) without parsing them, i.e. the I/O floor. Besides wall time it
//! prints the thread's CPU time (Linux `/proc/thread-self/schedstat`), which a busy machine
//! inflates less.
//! Run: `VLNBOUND_DATA=/path/to/data cargo bench -p vlnbound-r2r --bench objects`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use vlnbound_r2r::connectivity::connectivity_path;
use vlnbound_r2r::objects::annotated::vla3d_csv_path;
use vlnbound_r2r::objects::sources::{navgpt_path, reverie_path};
use vlnbound_r2r::objects::{ANNOTATED_SCAN, ObjectSources, TableOptions, load_all_tables, scan_ids};

const RUNS: usize = 7;

/// Nanoseconds this thread has spent on a CPU, if the platform says.
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat").ok()?.split_whitespace().next()?.parse().ok()
}

/// Median wall time and median thread CPU time (ms) of `RUNS` runs, and the last result.
fn median_ms(mut f: impl FnMut() -> usize) -> (f64, Option<f64>, usize) {
    let (mut wall, mut cpu) = (Vec::with_capacity(RUNS), Vec::with_capacity(RUNS));
    let mut out = 0;
    for _ in 0..RUNS {
        let (t, c) = (Instant::now(), thread_cpu_ns());
        out = std::hint::black_box(f());
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        if let (Some(a), Some(b)) = (c, thread_cpu_ns()) {
            cpu.push((b - a) as f64 / 1e6);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let cpu = (cpu.len() == RUNS).then(|| median(cpu));
    (median(wall), cpu, out)
}

fn cpu_text(cpu: Option<f64>) -> String {
    cpu.map_or_else(String::new, |c| format!(", CPU {c:.1} ms"))
}

fn input_files(data: &Path) -> Vec<PathBuf> {
    let mut files = vec![data.join("labels/matterport_category_mappings.tsv"), vla3d_csv_path(data, ANNOTATED_SCAN)];
    for scan in scan_ids(data).unwrap() {
        files.extend([reverie_path(data, &scan), navgpt_path(data, &scan), connectivity_path(data, &scan)]);
    }
    files
}

fn main() {
    let Some(data) = std::env::var_os("VLNBOUND_DATA").map(PathBuf::from) else {
        eprintln!("notice: VLNBOUND_DATA is not set; nothing to benchmark");
        return;
    };
    let files = input_files(&data);
    let (io_ms, io_cpu, bytes) = median_ms(|| files.iter().map(|f| std::fs::read(f).unwrap().len()).sum());
    let scans = scan_ids(&data).unwrap();
    let (single_ms, single_cpu, objects) = median_ms(|| {
        let sources = ObjectSources::load(&data).unwrap();
        scans.iter().map(|s| sources.build(&data, s, &TableOptions::default()).unwrap().0.objects().len()).sum()
    });
    let (load_ms, _, parallel_objects) =
        median_ms(|| load_all_tables(&data).unwrap().iter().map(|t| t.objects().len()).sum());
    assert_eq!(objects, parallel_objects);
    println!(
        "baseline: read {} input files ({:.1} MB): median {io_ms:.1} ms{} over {RUNS} runs",
        files.len(),
        bytes as f64 / 1e6,
        cpu_text(io_cpu)
    );
    println!(
        "single-threaded: {} scans, {objects} objects: median {single_ms:.1} ms{} over {RUNS} runs ({:.1}x the baseline)",
        scans.len(),
        cpu_text(single_cpu),
        single_ms / io_ms
    );
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
    println!(
        "load_all_tables ({threads} threads): median {load_ms:.1} ms over {RUNS} runs ({:.1}x the baseline)",
        load_ms / io_ms
    );
}
