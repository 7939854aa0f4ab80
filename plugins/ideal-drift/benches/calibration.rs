//! Drift calibration throughput on one core (objects/s), median of several runs, against a
//! baseline measured in the same run: one general (clipping) IoU per object, i.e. what a
//! single check of each drifted box costs.
//!
//! Run: `cargo bench -p vlnbound-ideal-drift`. Target: >= 1 M objects/s for calibration.

use std::hint::black_box;
use std::time::Instant;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vlnbound_ideal_drift::{DriftAxes, IdealDrift, drift_box};
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::OrientedBox;
use vlnbound_plugin_sdk::core::geometry::iou;

const OBJECTS: usize = 200_000;
const RUNS: usize = 7;
const PHIS: [f64; 7] = [0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 0.5];

fn random_boxes(n: usize) -> Vec<OrientedBox> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..n)
        .map(|_| {
            let q = nalgebra::Quaternion::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0) + 1e-3,
            );
            OrientedBox {
                center: Point3::new(
                    rng.random_range(-20.0..20.0),
                    rng.random_range(-20.0..20.0),
                    rng.random_range(0.0..3.0),
                ),
                size: Vector3::new(
                    rng.random_range(0.05..5.0),
                    rng.random_range(0.05..5.0),
                    rng.random_range(0.05..5.0),
                ),
                rotation: UnitQuaternion::from_quaternion(q).to_rotation_matrix(),
            }
        })
        .collect()
}

/// Median objects per second of `RUNS` runs of `f` over `n` objects.
fn objects_per_s(n: usize, mut f: impl FnMut() -> f64) -> f64 {
    let mut rates: Vec<f64> = (0..RUNS)
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            n as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[RUNS / 2]
}

fn main() {
    let boxes = random_boxes(OBJECTS);
    let ids: Vec<String> = (0..OBJECTS).map(|i| format!("obj{i}")).collect();
    let signs: Vec<Vector3<f64>> =
        (0..OBJECTS).map(|i| Vector3::from_fn(|j, _| if (i >> j) & 1 == 1 { 1.0 } else { -1.0 })).collect();
    let drifted: Vec<OrientedBox> = boxes
        .iter()
        .zip(&signs)
        .enumerate()
        .map(|(i, (b, s))| drift_box(b, s, DriftAxes::World, PHIS[i % PHIS.len()]).bbox)
        .collect();

    let calibrate = |axes: DriftAxes| {
        objects_per_s(OBJECTS, || {
            let mut acc = 0.0;
            for (i, (b, s)) in boxes.iter().zip(&signs).enumerate() {
                acc += drift_box(black_box(b), s, axes, PHIS[i % PHIS.len()]).achieved_iou.unwrap_or(0.0);
            }
            acc
        })
    };
    let world = calibrate(DriftAxes::World);
    let boxed = calibrate(DriftAxes::Box);

    let module = IdealDrift::from_params(&serde_json::json!({"target_iou": 0.5})).expect("valid parameters");
    let with_signs = objects_per_s(OBJECTS, || {
        let mut acc = 0.0;
        for (b, id) in boxes.iter().zip(&ids) {
            acc += module.drift_object("5q7pvUzZiYa", black_box(id), b).delta_in_world.x;
        }
        acc
    });

    let baseline = objects_per_s(OBJECTS, || {
        let mut acc = 0.0;
        for (b, d) in boxes.iter().zip(&drifted) {
            acc += iou(black_box(b), d);
        }
        acc
    });

    println!(
        "ideal-drift calibration, {OBJECTS} random boxes (sizes 0.05-5 m, random 3D rotations), median of {RUNS} runs, one core"
    );
    println!("  calibrate, world axes         {:>8.2} M objects/s", world / 1e6);
    println!("  calibrate, box axes           {:>8.2} M objects/s", boxed / 1e6);
    println!("  sign draw + calibrate (world) {:>8.2} M objects/s", with_signs / 1e6);
    println!("  baseline: one general IoU     {:>8.2} M objects/s", baseline / 1e6);
    println!(
        "  ratio calibrate(world) / general IoU: {:.1}x; sign draw + calibrate / general IoU: {:.1}x",
        world / baseline,
        with_signs / baseline
    );
    println!("  target >= 1 M objects/s: {}", if world >= 1e6 && with_signs >= 1e6 { "met" } else { "NOT met" });
}
