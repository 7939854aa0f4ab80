//! Generation speed of the synthetic world.
//!
//! Prints medians of 5 runs: houses generated per second (20 houses per run), and a 50-house
//! world end to end (generate + write). The baseline, measured in the same run, is loading
//! that written world back through the R2R adapter (all three splits with their graphs, and
//! every object table): what a run on the written files pays instead of generating.
//!
//! `cargo bench -p vlnbound-synth --bench generate`

use std::path::PathBuf;
use std::time::Instant;

use vlnbound_core::Split;
use vlnbound_r2r::dataset::Dataset;
use vlnbound_r2r::objects::load_table;
use vlnbound_synth::{SynthConfig, WRITTEN_SPLITS, World};

const RUNS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let out = std::env::temp_dir().join(format!("vlnbound-synth-bench-{}", std::process::id()));
    let config = SynthConfig { seed: 7, houses: 50, ..SynthConfig::default() };

    let mut per_house = Vec::new();
    for run in 0..RUNS {
        let t = Instant::now();
        for k in 0..20u32 {
            let cfg = SynthConfig { seed: 1000 + run as u64, ..config.clone() };
            std::hint::black_box(World::generate_house(&cfg, k).expect("house"));
        }
        per_house.push(t.elapsed().as_secs_f64() / 20.0);
    }

    let mut end_to_end = Vec::new();
    let mut generate_only = Vec::new();
    let mut load_back = Vec::new();
    let mut episodes = 0;
    for _ in 0..RUNS {
        let _ = std::fs::remove_dir_all(&out);
        let t = Instant::now();
        let world = World::generate(&config).expect("world");
        let g = t.elapsed().as_secs_f64();
        world.write(&out).expect("write");
        end_to_end.push(t.elapsed().as_secs_f64());
        generate_only.push(g);
        episodes = WRITTEN_SPLITS.iter().map(|s| world.episodes(*s).len()).sum::<usize>();

        let t = Instant::now();
        for split in [Split::Train, Split::ValSeen, Split::ValUnseen] {
            std::hint::black_box(Dataset::load(&out, split).expect("load split"));
        }
        for scan in world.scans() {
            std::hint::black_box(load_table(&out, scan).expect("load table"));
        }
        load_back.push(t.elapsed().as_secs_f64());
    }
    let bytes: u64 = walk(&out).iter().map(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)).sum();
    let _ = std::fs::remove_dir_all(&out);

    let h = median(per_house);
    let e2e = median(end_to_end);
    let gen_only = median(generate_only);
    let base = median(load_back);
    println!("synth generate (median of {RUNS} runs)");
    println!("  one house:                 {:>8.2} ms  ({:.0} houses/s)", h * 1e3, 1.0 / h);
    println!("  50-house world, generate:  {:>8.1} ms", gen_only * 1e3);
    println!(
        "  50-house world, gen+write: {:>8.1} ms  ({episodes} episodes, {:.1} MB written)",
        e2e * 1e3,
        bytes as f64 / 1e6
    );
    println!(
        "  baseline: load it back:    {:>8.1} ms  (R2R adapter: 3 splits + graphs + 50 object tables)",
        base * 1e3
    );
    println!("  ratio gen+write / load:    {:>8.2}", e2e / base);
}

fn walk(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        if let Ok(rd) = std::fs::read_dir(&d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() { stack.push(p) } else { out.push(p) }
            }
        }
    }
    out
}
