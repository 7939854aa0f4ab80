//! A written world is byte-identical across runs and loads back through the R2R adapter's
//! loaders unchanged: same graphs, same object tables, same episodes, and the reference paths
//! score SR = 1 with core's metrics.

use std::path::{Path, PathBuf};

use vlnbound_core::metrics::{Summary, score_episode};
use vlnbound_core::{ObjectTable, Split};
use vlnbound_r2r::connectivity::load_graph;
use vlnbound_r2r::dataset::Dataset;
use vlnbound_r2r::objects::load_table;
use vlnbound_synth::{SynthConfig, WRITTEN_SPLITS, World};

use vlnbound_testkit::TempDir;

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn config() -> SynthConfig {
    SynthConfig { seed: 42, houses: 6, paths_per_house: 10, unseen_every: 3 }
}

#[test]
fn two_runs_write_byte_identical_files() {
    let (a, b) = (TempDir::new("synth", "det-a"), TempDir::new("synth", "det-b"));
    let written = World::generate(&config()).unwrap().write(&a.0).unwrap();
    World::generate(&config()).unwrap().write(&b.0).unwrap();
    let (fa, fb) = (files(&a.0), files(&b.0));
    assert_eq!(fa.len(), 6 * 2 + 1 + 3, "{:?}", fa.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert_eq!(written.len(), fa.len());
    for ((pa, ba), (pb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(pa, pb);
        assert!(ba == bb, "{} differs between runs", pa.display());
    }
    let c = TempDir::new("synth", "det-c");
    World::generate(&SynthConfig { seed: 43, ..config() }).unwrap().write(&c.0).unwrap();
    let fc = files(&c.0);
    let r2r = |f: &[(PathBuf, Vec<u8>)]| f.iter().find(|x| x.0.ends_with("R2R_val_unseen.json")).unwrap().1.clone();
    assert_ne!(r2r(&fa), r2r(&fc), "another seed gives another world");
}

#[test]
fn written_world_loads_back_and_reference_paths_succeed() {
    let dir = TempDir::new("synth", "load");
    let world = World::generate(&config()).unwrap();
    world.write(&dir.0).unwrap();
    let scans = std::fs::read_to_string(dir.0.join("mp3d/connectivity/scans.txt")).unwrap();
    assert_eq!(scans.lines().collect::<Vec<_>>(), world.scans().collect::<Vec<_>>());
    for house in world.houses() {
        let g = load_graph(&dir.0, house.scan()).unwrap();
        let mine = house.graph();
        assert_eq!(g.ids(), mine.ids());
        assert_eq!(g.edge_count(), mine.edge_count());
        for i in 0..g.len() as u32 {
            assert_eq!(g.position(i), mine.position(i), "positions survive the round trip exactly");
            assert_eq!(g.neighbors(i), mine.neighbors(i));
        }
        let table: ObjectTable = load_table(&dir.0, house.scan()).unwrap();
        assert_eq!(&table, house.objects());
        assert!(table.objects().iter().all(|o| o.provenance == vlnbound_core::BoxProvenance::Synthetic));
    }
    let mut total = 0;
    for split in WRITTEN_SPLITS {
        let ds = Dataset::load(&dir.0, split).unwrap();
        assert_eq!(ds.episodes(), world.episodes(split).as_slice(), "{split}: episodes survive the round trip");
        let metrics: Vec<_> = (0..ds.episodes().len())
            .map(|i| {
                let e = &ds.episodes()[i];
                let g = ds.graph_of(e).unwrap();
                let r = ds.reference(i);
                score_episode(g, r, r)
            })
            .collect();
        let s = Summary::of(&metrics);
        if !metrics.is_empty() {
            assert_eq!(s.sr, 1.0, "{split}");
            assert!((s.spl - 1.0).abs() < 1e-12, "{split}: reference paths are shortest paths");
        }
        total += metrics.len();
    }
    assert!(total >= 6 * 10 * 3 * 9 / 10, "{total} episodes");
    // House 0 and 3 are val_unseen (unseen_every = 3), the others train and val_seen.
    let unseen: std::collections::BTreeSet<_> =
        world.episodes(Split::ValUnseen).iter().map(|e| e.scan.clone()).collect();
    assert_eq!(unseen, [world.houses()[0].scan().to_string(), world.houses()[3].scan().to_string()].into());
    assert!(!world.episodes(Split::ValSeen).is_empty() && !world.episodes(Split::Train).is_empty());
}
