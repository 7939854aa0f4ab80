//! The detector's cold cost per viewpoint (40 frames of 160 x 120, no cache), single-threaded:
//! the features alone and the whole prediction (features, ONNX Runtime with one thread,
//! per-frame instances, the merge across frames) for every shipped variant, against the
//! sensor's render of the same turn as the baseline measured in the same run.
//!
//! `eval "$(bash scripts/setup.sh ort)" && cargo bench -p vlnbound-onnx-detector --bench viewpoint`

use std::path::PathBuf;
use std::time::Instant;

use vlnbound_onnx_detector::features::frame_points;
use vlnbound_onnx_detector::{DetectorParams, OnnxDetector};
use vlnbound_plugin_sdk::core::{Frames, PerceptionInput};
use vlnbound_sensor::{Sensor, SensorConfig, SensorScene};
use vlnbound_synth::{SynthConfig, World};

const VIEWPOINTS: usize = 8;
const RUNS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed<T>(f: impl FnMut() -> T) -> Vec<f64> {
    let mut f = f;
    std::hint::black_box(f());
    (0..RUNS)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect()
}

fn main() {
    if std::env::var_os("ORT_DYLIB_PATH").is_none() {
        return eprintln!("set ORT_DYLIB_PATH (eval \"$(bash scripts/setup.sh ort)\")");
    }
    let house = match World::generate_house(&SynthConfig { seed: 7, ..SynthConfig::default() }, 0) {
        Ok(h) => h,
        Err(e) => return eprintln!("cannot generate the house: {e}"),
    };
    let (scene, sensor) = match (SensorScene::from_synth_house(&house), Sensor::new(SensorConfig::default())) {
        (Ok(s), Ok(t)) => (s, t),
        _ => return eprintln!("cannot build the sensor scene"),
    };
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/onnx-detector");
    let spec = std::fs::read_to_string(models.join("variants.toml")).unwrap_or_default();
    let names: Vec<&str> = spec.lines().filter_map(|l| l.strip_prefix("name = \"")?.strip_suffix('"')).collect();
    let (mut render, mut features) = (Vec::new(), Vec::new());
    let mut per_model: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut detectors: Vec<OnnxDetector> = names
        .iter()
        .filter_map(|n| {
            let model = models.join(format!("{n}.onnx")).to_string_lossy().into_owned();
            OnnxDetector::new(DetectorParams { model, ..DetectorParams::default() }).ok()
        })
        .collect();
    if detectors.len() != names.len() {
        return eprintln!("cannot open every model of {}", models.display());
    }
    let step = (house.viewpoints().len() / VIEWPOINTS).max(1);
    for vp in house.viewpoints().iter().step_by(step).take(VIEWPOINTS) {
        render.extend(timed(|| sensor.render_turn(&scene, house.scan(), &vp.id, &vp.position_in_world).ok()));
        let Ok(turn) = sensor.render_turn(&scene, house.scan(), &vp.id, &vp.position_in_world) else { continue };
        features.extend(timed(|| {
            turn.frames.iter().map(|f| frame_points(f, 4).map(|p| p.len()).unwrap_or(0)).sum::<usize>()
        }));
        let input = PerceptionInput {
            scan: turn.scan.clone(),
            viewpoint: turn.viewpoint_id.clone(),
            t: 0,
            position_in_world: turn.position_in_world,
            heading_rad: 0.0,
            ideal: Vec::new(),
            frames: Frames::new(turn.frames.clone()),
        };
        for (d, out) in detectors.iter_mut().zip(per_model.iter_mut()) {
            out.extend(timed(|| d.predict(&input).map(|v| v.len()).unwrap_or(0)));
        }
    }
    let base = median(render);
    println!(
        "baseline: the sensor's render of the turn, {base:.1} ms per viewpoint (median, {} threads)",
        rayon_threads()
    );
    let f = median(features);
    println!("features (40 frames, stride 4, one thread): {f:.1} ms per viewpoint, {:.2}x the render", f / base);
    for (n, v) in names.iter().zip(per_model) {
        let m = median(v);
        println!("{n}: {m:.1} ms per viewpoint cold (one thread), {:.2}x the render", m / base);
    }
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
