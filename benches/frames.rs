//! The harness's frame source: a viewpoint's turn cold (rendered) against cached (an LRU hit,
//! the shared allocation handed out again), and the cache's memory per viewpoint, at the
//! default sensor settings (40 frames of 160x120) on the synthetic world.
//!
//! `cargo bench --bench frames`; prints medians of several runs.

use std::time::Instant;

use vlnbound::config::DatasetSpec;
use vlnbound::run::ExperimentEpisodes;
use vlnbound::run::frames::SensorFrames;
use vlnbound_core::{FrameSource, Split};
use vlnbound_sensor::SensorConfig;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let spec = DatasetSpec::Synthetic {
        seed: 7,
        world_seeds: vec![],
        houses: 12,
        split: Split::ValUnseen,
        episodes: vec![],
        sample: None,
        sample_seed: 0,
    };
    let episodes = ExperimentEpisodes::load(&spec, None).expect("synthetic world");
    let scene = episodes.scenes.values().next().expect("a scene");
    let graph = scene.graph();
    let viewpoints: Vec<(String, nalgebra::Point3<f64>)> =
        (0..graph.len().min(8) as u32).map(|i| (graph.id(i).to_string(), graph.position(i))).collect();
    let (mut cold_ms, mut hot_us) = (Vec::new(), Vec::new());
    let mut per_turn_bytes = 0;
    for run in 0..3 {
        let frames =
            SensorFrames::new(&SensorConfig::default(), 1 << 30, &episodes, "bench").expect("sensor over the world");
        for (vp, p) in &viewpoints {
            let t = Instant::now();
            std::hint::black_box(frames.frames(scene.scan(), vp, p).expect("render"));
            cold_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            for _ in 0..1000 {
                std::hint::black_box(frames.frames(scene.scan(), vp, p).expect("hit"));
            }
            hot_us.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let s = frames.stats();
        per_turn_bytes = s.cached_bytes / s.cached_turns.max(1);
        if run == 0 {
            assert_eq!((s.renders, s.hits), (viewpoints.len() as u64, 1000 * viewpoints.len() as u64));
        }
    }
    let (cold, hot) = (median(cold_ms), median(hot_us));
    println!("frames: {} viewpoints x 3 runs, default sensor (40 frames of 160x120)", viewpoints.len());
    println!("  cold (rendered):   {cold:.2} ms per viewpoint");
    println!("  cached (LRU hit):  {hot:.3} us per call ({:.0}x faster)", cold * 1e3 / hot);
    println!("  cache memory:      {:.2} MB per viewpoint", per_turn_bytes as f64 / 1e6);
}
