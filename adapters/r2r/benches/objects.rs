//! Loading the object tables of all 90 scans (`load_all_tables`), single-threaded.
//!
//! Baseline measured in the same run: reading the input files' bytes (REVERIE, NavGPT,
//! connectivity, labels, VLA-3D) without parsing them, i.e. the I/O floor.
//! Run: `VLNBOUND_DATA=/path/to/data cargo bench -p vlnbound-r2r --bench objects`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use vlnbound_r2r::connectivity::connectivity_path;
use vlnbound_r2r::objects::annotated::vla3d_csv_path;
use vlnbound_r2r::objects::sources::{navgpt_path, reverie_path};
use vlnbound_r2r::objects::{ANNOTATED_SCAN, load_all_tables, scan_ids};

const RUNS: usize = 7;

fn median_ms(mut f: impl FnMut() -> usize) -> (f64, usize) {
    let mut times = Vec::with_capacity(RUNS);
    let mut out = 0;
    for _ in 0..RUNS {
        let t = Instant::now();
        out = std::hint::black_box(f());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    (times[RUNS / 2], out)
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
    let (io_ms, bytes) = median_ms(|| files.iter().map(|f| std::fs::read(f).unwrap().len()).sum());
    let (load_ms, objects) = median_ms(|| load_all_tables(&data).unwrap().iter().map(|t| t.objects().len()).sum());
    println!("baseline: read {} input files ({:.1} MB): median {io_ms:.1} ms over {RUNS} runs", files.len(), bytes as f64 / 1e6);
    println!("load_all_tables: 90 scans, {objects} objects: median {load_ms:.1} ms over {RUNS} runs ({:.1}x the baseline)", load_ms / io_ms);
}
