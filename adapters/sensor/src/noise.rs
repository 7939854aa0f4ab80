//! The Redwood-style depth noise of [`crate::RedwoodNoise`].
//!
//! Pixels draw their numbers in row-major order from the frame's own stream, so the output is a
//! pure function of the clean frame and the seed (whatever the thread count).

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::RedwoodNoise;

/// Two independent standard normals (Marsaglia's polar method: no trigonometry, which made
/// Box-Muller the noise model's largest cost).
fn normals(rng: &mut ChaCha8Rng) -> (f64, f64) {
    loop {
        let bits: u64 = rng.random();
        let x = (bits >> 32) as f64 / 2_147_483_648.0 - 1.0;
        let y = (bits & 0xffff_ffff) as f64 / 2_147_483_648.0 - 1.0;
        let s = x * x + y * y;
        if s > 0.0 && s < 1.0 {
            let k = (-2.0 * s.ln() / s).sqrt();
            return (x * k, y * k);
        }
    }
}

/// Two uniforms in `[0, 1)` from one draw (32 bits each: ample for dropout probabilities).
fn uniforms(rng: &mut ChaCha8Rng) -> (f64, f64) {
    let bits: u64 = rng.random();
    ((bits >> 32) as f64 / 4_294_967_296.0, (bits & 0xffff_ffff) as f64 / 4_294_967_296.0)
}

/// Whether pixel `(u, v)` lies on a depth edge: a 4-neighbour without a return, or whose clean
/// depth differs by more than `jump_m`.
fn on_edge(clean: &[f32], (w, h): (u32, u32), u: u32, v: u32, jump_m: f64) -> bool {
    let z = f64::from(clean[(v * w + u) as usize]);
    let neighbours = [
        (u > 0).then(|| (u - 1, v)),
        (u + 1 < w).then_some((u + 1, v)),
        (v > 0).then(|| (u, v - 1)),
        (v + 1 < h).then_some((u, v + 1)),
    ];
    neighbours.into_iter().flatten().any(|(nu, nv)| {
        let zn = f64::from(clean[(nv * w + nu) as usize]);
        zn <= 0.0 || (zn - z).abs() > jump_m
    })
}

/// The noisy depth of a frame: jitter, disparity noise and quantisation, grazing and edge
/// dropout; returns beyond `range_m` along the ray are dropped.
pub(crate) fn apply_redwood(
    model: &RedwoodNoise,
    clean: &[f32],
    cos_incidence: &[f32],
    (w, h): (u32, u32),
    range_m: f64,
    rays_in_camera: &[(Vector3<f64>, f64)],
    rng: &mut ChaCha8Rng,
) -> Vec<f32> {
    let mut out = vec![0.0f32; clean.len()];
    let mut spare: Option<f64> = None;
    for v in 0..h {
        for u in 0..w {
            let i = (v * w + u) as usize;
            let (ju, jv) = normals(rng);
            // The second normal of a pair serves the next pixel's disparity.
            let n_disparity = match spare.take() {
                Some(n) => n,
                None => {
                    let (a, b) = normals(rng);
                    spare = Some(b);
                    a
                }
            };
            let (p_grazing, p_edge) = uniforms(rng);
            let su = (f64::from(u) + ju * model.jitter_px).round().clamp(0.0, f64::from(w - 1)) as u32;
            let sv = (f64::from(v) + jv * model.jitter_px).round().clamp(0.0, f64::from(h - 1)) as u32;
            let s = (sv * w + su) as usize;
            let z = f64::from(clean[s]);
            if z <= 0.0 {
                continue;
            }
            let cos = f64::from(cos_incidence[s]);
            if cos < model.grazing_cos && p_grazing < model.grazing_dropout * (1.0 - cos / model.grazing_cos) {
                continue;
            }
            if p_edge < model.edge_dropout && on_edge(clean, (w, h), su, sv, model.edge_jump_m) {
                continue;
            }
            let disparity = model.baseline_focal / z + n_disparity * model.disparity_sigma * model.multiplier;
            let quantised = (disparity * model.quantisation_steps).round() / model.quantisation_steps;
            if quantised <= 0.0 {
                continue;
            }
            let noisy = model.baseline_focal / quantised;
            if noisy * rays_in_camera[i].1 <= range_m {
                out[i] = noisy as f32;
            }
        }
    }
    out
}
