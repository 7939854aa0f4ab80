//! Ray-casting throughput: one full default turn (40 frames of 160 x 120, 768k rays) per
//! viewpoint, "cold" (the per-viewpoint hierarchy is built inside each render), on a synthetic
//! house and, when `VLNBOUND_DATA` is set, on 5q7pvUzZiYa with its VLA-3D walls.
//!
//! `cargo bench -p vlnbound-sensor --bench render`; prints medians over runs and viewpoints.

use std::time::Instant;

use nalgebra::Point3;
use vlnbound_sensor::{DepthNoise, RedwoodNoise, Sensor, SensorConfig, SensorScene};
use vlnbound_synth::{SynthConfig, World};

/// Timed runs per viewpoint (after one warm-up render).
const RUNS: usize = 5;
/// Viewpoints per scene.
const VIEWPOINTS: usize = 8;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median milliseconds per turn over `RUNS` renders of each viewpoint.
fn bench(name: &str, sensor: &Sensor, scene: &SensorScene, viewpoints: &[(String, Point3<f64>)]) {
    let rays = (sensor.config().width * sensor.config().height) as f64 * sensor.config().frame_count() as f64;
    let mut ms = Vec::new();
    for (id, p) in viewpoints.iter().take(VIEWPOINTS) {
        std::hint::black_box(sensor.render_turn(scene, scene.scan(), id, p).ok());
        for _ in 0..RUNS {
            let t = Instant::now();
            std::hint::black_box(sensor.render_turn(scene, scene.scan(), id, p).ok());
            ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let m = median(ms.clone());
    let (lo, hi) = (ms.iter().copied().fold(f64::INFINITY, f64::min), ms.iter().copied().fold(0.0, f64::max));
    println!(
        "{name}: {} solids, {:.1} ms per viewpoint (median; min {lo:.1}, max {hi:.1}), {:.1} M rays/s, {} threads",
        scene.solids().len(),
        m,
        rays / (m * 1e-3) / 1e6,
        rayon::current_num_threads()
    );
}

fn main() {
    let house = match World::generate_house(&SynthConfig::default(), 0) {
        Ok(h) => h,
        Err(e) => return eprintln!("cannot generate the synthetic house: {e:#}"),
    };
    let (Ok(scene), Ok(sensor)) = (SensorScene::from_synth_house(&house), Sensor::new(SensorConfig::default())) else {
        return eprintln!("cannot build the synthetic scene or sensor");
    };
    let vps: Vec<(String, Point3<f64>)> =
        house.viewpoints().iter().map(|v| (v.id.clone(), v.position_in_world)).collect();
    bench("synthetic house 0, noise off", &sensor, &scene, &vps);
    let noisy = SensorConfig { noise: DepthNoise::Redwood(RedwoodNoise::default()), ..SensorConfig::default() };
    if let Ok(noisy) = Sensor::new(noisy) {
        bench("synthetic house 0, redwood noise", &noisy, &scene, &vps);
    }
    let Some(data) = std::env::var_os("VLNBOUND_DATA").map(std::path::PathBuf::from).filter(|d| d.is_dir()) else {
        return eprintln!("notice: VLNBOUND_DATA is not set; skipping 5q7pvUzZiYa");
    };
    let scan = "5q7pvUzZiYa";
    let (Ok((scene, _)), Ok(graph)) = (
        vlnbound_sensor::real::load_annotated_scene(&data, scan, true),
        vlnbound_r2r::connectivity::load_graph(&data, scan),
    ) else {
        return eprintln!("cannot load {scan}");
    };
    let vps: Vec<(String, Point3<f64>)> =
        (0..graph.len()).step_by(9).map(|i| (graph.id(i as u32).to_string(), graph.position(i as u32))).collect();
    bench("5q7pvUzZiYa with walls, noise off", &sensor, &scene, &vps);
}
