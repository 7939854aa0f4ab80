//! Paired statistics for arms that ran the same episodes.
//!
//! Two arms on identical episodes differ only where one succeeds and the other fails, so a
//! paired test sees differences that two independent Wilson intervals hide. This module gives
//! the exact McNemar test ([`mcnemar_exact`]), a paired bootstrap interval of the SR difference
//! ([`PairedOutcomes::compare`]), Holm's correction ([`holm`]), the episodes a McNemar test
//! needs ([`episodes_needed`]), an equivalence check ([`equivalent`]) and a saturation verdict
//! over a sweep ([`saturation`]). Every function is total and deterministic.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Binomial, Distribution};
use serde::{Deserialize, Serialize};

mod sweep;
pub use sweep::{
    Saturation, episodes_needed, episodes_needed_default, episodes_needed_real, holm, normal_cdf, normal_quantile,
    saturation,
};

/// Bootstrap replicates when none are asked for.
pub const DEFAULT_REPLICATES: u64 = 2000;

/// Exact two-sided McNemar p-value for `b` pairs where only A succeeded and `c` where only B
/// did: `min(1, 2 P[X <= min(b, c)])` for `X ~ Binomial(b + c, 1/2)`, 1 when `b + c = 0`.
///
/// The tail is summed relative to its largest term `t_k = C(n, k) / 2^n` (`k = min(b, c)`), so
/// nothing overflows: `ln t_k` is accumulated incrementally as `sum ln((n - i) / (i + 1)) - n ln 2`
/// with compensated summation, `ln_1p` terms (exact near the mode, where the ratios are near 1)
/// and `ln 2` split in two (`n * LN2_HI` is exact for `n < 2^21`), because a plain sum of 10^5
/// logs of size 10^4 would lose about 1e-9 and the p-value must hold to 1e-12. The terms below
/// `t_k` are added as products of the ratios `i / (n - i + 1) < 1` (the log-sum-exp factor).
/// Cost: O(min(b, c)) logarithms. A p-value below about 1e-308 underflows to 0.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b.saturating_add(c);
    let k = b.min(c);
    if n == 0 || b == c {
        // With b = c the tail holds at least half the mass: p is 1 whatever n is.
        return 1.0;
    }
    let nf = n as f64;
    // ln 2 = LN2_HI + LN2_LO to 2e-17, LN2_HI with 21 trailing zero bits (fdlibm's split).
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let mut log_tk = Neumaier::default();
    log_tk.add(-nf * LN2_HI);
    log_tk.add(-nf * LN2_LO);
    for i in 0..k {
        let i = i as f64;
        // ln((n - i) / (i + 1)) = ln(1 + (n - 2i - 1) / (i + 1)); n - 2i - 1 is an exact integer.
        log_tk.add(((nf - 2.0 * i - 1.0) / (i + 1.0)).ln_1p());
    }
    // sum_{i <= k} t_i / t_k, from the largest term down; the ratios only shrink.
    let (mut ratio, mut sum) = (1.0_f64, 1.0_f64);
    let mut i = k;
    while i > 0 && ratio > sum * 1e-18 {
        ratio *= i as f64 / (nf - i as f64 + 1.0);
        sum += ratio;
        i -= 1;
    }
    (2.0 * (log_tk.total() + sum.ln()).exp()).min(1.0)
}

/// Neumaier's compensated sum: the rounding of each addition is kept and added back at the end.
#[derive(Default)]
struct Neumaier {
    sum: f64,
    compensation: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.compensation += if self.sum.abs() >= x.abs() { (self.sum - t) + x } else { (x - t) + self.sum };
        self.sum = t;
    }

    fn total(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// Two arms' outcomes on the same episodes, reduced to the four cells of the paired 2x2 table
/// (all the paired statistics need).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PairedOutcomes {
    /// Episodes both arms succeeded on.
    pub both: u64,
    /// Episodes A succeeded on and B failed (McNemar's `b`).
    pub a_not_b: u64,
    /// Episodes B succeeded on and A failed (McNemar's `c`).
    pub b_not_a: u64,
    /// Episodes both failed.
    pub neither: u64,
}

/// The episodes of two arms matched by key ([`align`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Alignment<K> {
    /// The keys both arms have once each, in key order.
    pub keys: Vec<K>,
    /// A's success on each key.
    pub a: Vec<bool>,
    /// B's success on each key.
    pub b: Vec<bool>,
    /// Distinct keys only A has (once).
    pub only_in_a: usize,
    /// Distinct keys only B has (once).
    pub only_in_b: usize,
    /// Distinct keys one arm has more than once, left out: which outcome counts is ambiguous.
    pub repeated: usize,
}

impl<K> Alignment<K> {
    /// The 2x2 table of the aligned episodes.
    pub fn outcomes(&self) -> PairedOutcomes {
        PairedOutcomes::count(&self.a, &self.b)
    }
}

/// Matches `(key, success)` pairs of arm A and arm B on their keys (an episode id, or an
/// episode and seed), keeping the keys both have, in key order.
pub fn align<K: Ord>(a: impl IntoIterator<Item = (K, bool)>, b: impl IntoIterator<Item = (K, bool)>) -> Alignment<K> {
    // None marks a key seen twice in that arm.
    fn by_key<K: Ord>(pairs: impl IntoIterator<Item = (K, bool)>) -> BTreeMap<K, Option<bool>> {
        let mut map = BTreeMap::new();
        for (k, ok) in pairs {
            map.entry(k).and_modify(|v| *v = None).or_insert(Some(ok));
        }
        map
    }
    let mut of_b = by_key(b);
    let mut out = Alignment { keys: Vec::new(), a: Vec::new(), b: Vec::new(), only_in_a: 0, only_in_b: 0, repeated: 0 };
    for (k, in_a) in by_key(a) {
        match (in_a, of_b.remove(&k)) {
            (Some(x), Some(Some(y))) => {
                out.keys.push(k);
                out.a.push(x);
                out.b.push(y);
            }
            (Some(_), None) => out.only_in_a += 1,
            _ => out.repeated += 1,
        }
    }
    out.repeated += of_b.values().filter(|v| v.is_none()).count();
    out.only_in_b = of_b.values().filter(|v| v.is_some()).count();
    out
}

/// How the bootstrap interval is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bootstrap {
    /// Replicates (0 gives the uninformative interval [-1, 1]).
    pub replicates: u64,
    /// Seed of the `ChaCha8Rng` stream.
    pub seed: u64,
}

impl Bootstrap {
    /// [`DEFAULT_REPLICATES`] replicates from `seed`.
    pub fn seeded(seed: u64) -> Self {
        Bootstrap { replicates: DEFAULT_REPLICATES, seed }
    }
}

impl Default for Bootstrap {
    fn default() -> Self {
        Bootstrap::seeded(0)
    }
}

/// Arm A against arm B on the same episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedComparison {
    /// Arm A's name.
    pub arm_a: String,
    /// Arm B's name.
    pub arm_b: String,
    /// Paired episodes.
    pub episodes: u64,
    /// Episodes both succeeded on.
    pub both: u64,
    /// Episodes A succeeded on and B failed (McNemar's `b`).
    pub a_not_b: u64,
    /// Episodes B succeeded on and A failed (McNemar's `c`).
    pub b_not_a: u64,
    /// Episodes both failed.
    pub neither: u64,
    /// A's SR on the paired episodes (0 with none).
    pub sr_a: f64,
    /// B's SR on the paired episodes (0 with none).
    pub sr_b: f64,
    /// `sr_a - sr_b`.
    pub diff: f64,
    /// Exact two-sided McNemar p-value ([`mcnemar_exact`]).
    pub p_mcnemar: f64,
    /// Lower end of the paired bootstrap 95% percentile interval of `diff` (-1 with no episode).
    pub diff_lo: f64,
    /// Upper end of that interval (1 with no episode).
    pub diff_hi: f64,
    /// Bootstrap replicates drawn.
    pub replicates: u64,
    /// Bootstrap seed.
    pub seed: u64,
}

impl PairedOutcomes {
    /// The table of two success vectors aligned on the same episodes; `None` when their lengths
    /// differ (they cannot be aligned).
    pub fn from_aligned(a: &[bool], b: &[bool]) -> Option<Self> {
        (a.len() == b.len()).then(|| Self::count(a, b))
    }

    fn count(a: &[bool], b: &[bool]) -> Self {
        let mut t = PairedOutcomes::default();
        for (&x, &y) in a.iter().zip(b) {
            *match (x, y) {
                (true, true) => &mut t.both,
                (true, false) => &mut t.a_not_b,
                (false, true) => &mut t.b_not_a,
                (false, false) => &mut t.neither,
            } += 1;
        }
        t
    }

    /// Paired episodes.
    pub fn episodes(&self) -> u64 {
        self.both + self.a_not_b + self.b_not_a + self.neither
    }

    /// A (named `arm_a`) against B: SRs, their difference, McNemar's p and the bootstrap
    /// interval of the difference.
    ///
    /// The bootstrap depends only on the table and the seed, never on the episode order. A
    /// replicate resamples the `n` episodes with replacement, the same episode for both arms;
    /// the difference of a replicate is `(x - y) / n` for `x` resampled episodes of the
    /// `a_not_b` cell and `y` of the `b_not_a` cell, so only `(x, y)` is drawn, from its exact
    /// multinomial law: with `rng = ChaCha8Rng::seed_from_u64(seed)`, replicate `r = 0, 1, ...`
    /// draws `x ~ Binomial(n, a_not_b / n)`, then `y ~ Binomial(n - x, b_not_a / (n - a_not_b))`
    /// (`rand_distr`'s `Binomial`, in that order). Two draws a replicate instead of `n` keep
    /// every pair of a large sweep cheap. The replicates are sorted, and the 2.5% and 97.5%
    /// percentiles interpolate linearly between the closest ranks (Hyndman and Fan's type 7,
    /// NumPy's default): for `h = (R - 1) q`, `v[floor h] + (h - floor h) (v[floor h + 1] -
    /// v[floor h])`.
    pub fn compare(&self, arm_a: &str, arm_b: &str, bootstrap: Bootstrap) -> PairedComparison {
        let n = self.episodes();
        let rate = |k: u64| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        let (sr_a, sr_b) = (rate(self.both + self.a_not_b), rate(self.both + self.b_not_a));
        let (diff_lo, diff_hi) = self.interval(bootstrap).unwrap_or((-1.0, 1.0));
        PairedComparison {
            arm_a: arm_a.to_string(),
            arm_b: arm_b.to_string(),
            episodes: n,
            both: self.both,
            a_not_b: self.a_not_b,
            b_not_a: self.b_not_a,
            neither: self.neither,
            sr_a,
            sr_b,
            diff: sr_a - sr_b,
            p_mcnemar: mcnemar_exact(self.a_not_b, self.b_not_a),
            diff_lo,
            diff_hi,
            replicates: bootstrap.replicates,
            seed: bootstrap.seed,
        }
    }

    /// The percentile interval of [`PairedOutcomes::compare`]; `None` without episodes or
    /// replicates.
    fn interval(&self, bootstrap: Bootstrap) -> Option<(f64, f64)> {
        let n = self.episodes();
        if n == 0 || bootstrap.replicates == 0 {
            return None;
        }
        let (b, c) = (self.a_not_b, self.b_not_a);
        let p_b = b as f64 / n as f64;
        // With every episode in the a_not_b cell nothing else can be drawn.
        let p_c_given = if n == b { 0.0 } else { c as f64 / (n - b) as f64 };
        let mut rng = ChaCha8Rng::seed_from_u64(bootstrap.seed);
        let draw = |rng: &mut ChaCha8Rng, trials: u64, p: f64| -> u64 {
            // p is a ratio of counts in [0, 1], so the law always exists; 0 draws otherwise.
            Binomial::new(trials, p.clamp(0.0, 1.0)).map_or(0, |law| law.sample(rng))
        };
        let mut diffs: Vec<f64> = (0..bootstrap.replicates)
            .map(|_| {
                let x = draw(&mut rng, n, p_b);
                let y = draw(&mut rng, n - x, p_c_given);
                (x as f64 - y as f64) / n as f64
            })
            .collect();
        diffs.sort_by(f64::total_cmp);
        Some((percentile(&diffs, 0.025), percentile(&diffs, 0.975)))
    }
}

/// Type-7 percentile `q` of sorted, non-empty `v`.
fn percentile(v: &[f64], q: f64) -> f64 {
    let h = v.len().saturating_sub(1) as f64 * q;
    let lo = h.floor() as usize;
    match (v.get(lo), v.get(lo + 1)) {
        (Some(a), Some(b)) => a + (h - lo as f64) * (b - a),
        (Some(a), None) => *a,
        _ => f64::NAN,
    }
}

/// Whether the paired difference interval lies within `[-tolerance, tolerance]` (false for a
/// negative or NaN tolerance).
pub fn equivalent(cmp: &PairedComparison, tolerance: f64) -> bool {
    cmp.diff_lo >= -tolerance && cmp.diff_hi <= tolerance
}

#[cfg(test)]
#[path = "paired_tests.rs"]
mod tests;
