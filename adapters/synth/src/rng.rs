//! Seeded randomness: one ChaCha stream per (world seed, house, purpose, attempt).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator's RNG.
pub(crate) type SynthRng = ChaCha8Rng;

/// What a stream is used for; distinct purposes get independent streams.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Purpose {
    Layout = 1,
    Furnish = 2,
    Graph = 3,
    Episodes = 4,
    Ids = 5,
}

/// SplitMix64 finaliser: a portable 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream for `purpose` of house `house` on attempt `attempt` of world `seed`.
pub(crate) fn stream(seed: u64, house: u32, purpose: Purpose, attempt: u32) -> SynthRng {
    let s = mix(mix(mix(seed) ^ u64::from(house)) ^ ((purpose as u64) << 32 | u64::from(attempt)));
    ChaCha8Rng::seed_from_u64(s)
}

/// Uniform in `[lo, hi)` (`lo` when the range is empty).
pub(crate) fn uniform(rng: &mut SynthRng, lo: f64, hi: f64) -> f64 {
    if hi <= lo { lo } else { lo + (hi - lo) * rng.random::<f64>() }
}

/// Uniform integer in `lo..=hi` (`lo` when the range is empty).
pub(crate) fn int(rng: &mut SynthRng, lo: i64, hi: i64) -> i64 {
    if hi <= lo { lo } else { rng.random_range(lo..=hi) }
}

/// Uniform index below `n` (`n > 0`), through `u32` so it does not depend on `usize`'s width.
pub(crate) fn index(rng: &mut SynthRng, n: usize) -> usize {
    if n <= 1 { 0 } else { rng.random_range(0..n as u32) as usize }
}

/// True with probability `p`.
pub(crate) fn chance(rng: &mut SynthRng, p: f64) -> bool {
    rng.random::<f64>() < p
}

/// One of `items`, uniformly.
pub(crate) fn pick<'a, T>(rng: &mut SynthRng, items: &'a [T]) -> &'a T {
    &items[index(rng, items.len())]
}

/// Fisher-Yates shuffle with [`index`].
pub(crate) fn shuffle<T>(rng: &mut SynthRng, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = index(rng, i + 1);
        items.swap(i, j);
    }
}

/// A 32-hex-digit id like Matterport's viewpoint ids.
pub(crate) fn hex_id(rng: &mut SynthRng) -> String {
    format!("{:016x}{:016x}", rng.random::<u64>(), rng.random::<u64>())
}

/// Rounds to 1e-6 (the precision of every written coordinate) and clears negative zero, so the
/// in-memory world equals the world read back from its files.
pub(crate) fn q(x: f64) -> f64 {
    (x * 1e6).round() / 1e6 + 0.0
}
