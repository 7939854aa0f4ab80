//! Determinism and the depth noise model.

use vlnbound_sensor::{DepthNoise, RedwoodNoise, SensorConfig, Turn};

use crate::common::{house_turn, small_config};

fn noisy(seed: u64) -> SensorConfig {
    SensorConfig { noise: DepthNoise::Redwood(RedwoodNoise::default()), seed, ..small_config() }
}

fn with_threads(threads: usize, config: SensorConfig) -> Turn {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| house_turn(config, 3))
}

#[test]
fn noise_off_is_exact_and_deterministic_for_any_thread_count() {
    let a = with_threads(1, small_config());
    let b = with_threads(3, small_config());
    assert_eq!(a, b);
    for (f, t) in a.frames.iter().zip(&a.truth) {
        assert_eq!(f.depth_m, t.depth_m, "noise off: detector depth is the clean depth");
    }
}

#[test]
fn noise_is_deterministic_per_seed_and_differs_across_seeds() {
    let a = with_threads(1, noisy(7));
    let b = with_threads(2, noisy(7));
    assert_eq!(a, b, "same seed, different thread counts");
    let c = with_threads(2, noisy(8));
    assert_ne!(a.frames[0].depth_m, c.frames[0].depth_m);
    // Ground truth does not depend on noise.
    assert_eq!(a.truth, c.truth);
    assert_ne!(a.frames[0].depth_m, a.truth[0].depth_m);
}

#[test]
fn mean_depth_error_grows_with_distance_and_grazing_rays_drop_out() {
    let turn = with_threads(2, noisy(1));
    // Mean |error| per 1 m bin of clean depth, over pixels whose neighbourhood is flat (so that
    // the jitter does not move across an edge).
    let mut sum = [0.0f64; 10];
    let mut n = [0usize; 10];
    let (mut dropped, mut returns) = (0usize, 0usize);
    for (f, t) in turn.frames.iter().zip(&turn.truth) {
        let w = f.width as usize;
        for i in w + 1..f.depth_m.len() - w - 1 {
            let z = f64::from(t.depth_m[i]);
            if z <= 0.0 {
                continue;
            }
            returns += 1;
            if f.depth_m[i] == 0.0 {
                dropped += 1;
                continue;
            }
            let flat = [i - 1, i + 1, i - w, i + w].iter().all(|&j| (f64::from(t.depth_m[j]) - z).abs() < 0.02 * z);
            if flat && z < 10.0 {
                sum[z as usize] += (f64::from(f.depth_m[i]) - z).abs();
                n[z as usize] += 1;
            }
        }
    }
    let mean = |k: usize| sum[k] / n[k].max(1) as f64;
    eprintln!("mean |error| by metre: {:?}", (1..8).map(|k| (mean(k) * 1000.0).round() / 1000.0).collect::<Vec<_>>());
    assert!(n[1] > 100 && n[4] > 100, "pixels per bin: {n:?}");
    assert!(mean(1) < mean(2) && mean(2) < mean(4), "mean errors {:?}", (1..6).map(mean).collect::<Vec<_>>());
    assert!(mean(1) < 0.02 && mean(4) > 0.02);
    assert!(dropped > 0 && dropped * 4 < returns, "{dropped} of {returns} returns dropped");
}
