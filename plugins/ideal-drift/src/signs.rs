//! Per-object drift directions: a sign vector in `{-1, +1}^3` drawn from a seeded RNG.
//!
//! The RNG seed is a stable hash ([`stable_hash`], FNV-1a) of the scan, the object id, the plugin's
//! seed and the episode's seed, so an object drifts the same way at every viewpoint (and in
//! every episode of a run that shares the episode seed), whatever order objects arrive in.

use nalgebra::Vector3;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vlnbound_plugin_sdk::core::hash::stable_hash;

/// The sign vector of object `object_id` in scan `scan`.
pub fn drift_signs(scan: &str, object_id: &str, plugin_seed: u64, episode_seed: u64) -> Vector3<f64> {
    let key = stable_hash(&[
        b"ideal-drift",
        scan.as_bytes(),
        object_id.as_bytes(),
        &plugin_seed.to_le_bytes(),
        &episode_seed.to_le_bytes(),
    ]);
    let bits = ChaCha8Rng::seed_from_u64(key).next_u32();
    Vector3::from_fn(|i, _| if bits >> i & 1 == 1 { 1.0 } else { -1.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_are_stable_and_cover_all_octants() {
        let s = drift_signs("scan", "17", 3, 9);
        assert_eq!(s, drift_signs("scan", "17", 3, 9));
        assert!(s.iter().all(|v| v.abs() == 1.0));
        let mut octants = std::collections::BTreeSet::new();
        let mut differs_by_seed = 0;
        for i in 0..200 {
            let id = i.to_string();
            let s = drift_signs("scan", &id, 0, 0);
            octants.insert((s.x as i8, s.y as i8, s.z as i8));
            differs_by_seed += usize::from(s != drift_signs("scan", &id, 1, 0));
        }
        assert_eq!(octants.len(), 8);
        // Independent draws differ in 7 of 8 cases; 200 draws make < 140 vanishingly rare.
        assert!(differs_by_seed > 140, "{differs_by_seed}");
    }
}
