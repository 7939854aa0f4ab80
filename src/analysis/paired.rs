//! Paired statistics for arms that ran the same episodes.
//!
//! Two arms on identical episodes differ only where one succeeds and the other fails, so a
//! paired test sees differences that two independent Wilson intervals hide. This module gives
//! the exact McNemar test ([`mcnemar_exact`]), the exact paired bootstrap interval of the SR
//! difference ([`PairedOutcomes::compare`], [`bootstrap_pmf`]), Holm's correction ([`holm`]),
//! the episodes a McNemar test needs ([`episodes_needed`]), an equivalence check ([`equivalent`]) and a saturation verdict
//! over a sweep ([`saturation`]). Every function is total and deterministic.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

mod sweep;
pub use sweep::{
    Saturation, episodes_needed, episodes_needed_default, episodes_needed_real, holm, normal_cdf, normal_quantile,
    saturation,
};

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

    /// A (named `arm_a`) against B: SRs, their difference, McNemar's p and the paired bootstrap
    /// interval of the difference.
    ///
    /// The bootstrap is exact, not drawn: the percentile interval of the bootstrap distribution
    /// itself (what infinitely many replicates would give), so it needs no seed, is the same on
    /// every machine, and an independent computation can check it exactly. A replicate
    /// resamples the `n` episodes with replacement, the same episode for both arms; its
    /// difference is `(x - y) / n` for `x` resampled episodes of the `a_not_b` cell and `y` of
    /// the `b_not_a` cell, `(x, y)` multinomial. With `m = x + y ~ Binomial(n, (b + c) / n)` and
    /// `x | m ~ Binomial(m, b / (b + c))`, `P(x - y = k) = sum_m P(m) P(x = (m + k) / 2 | m)`
    /// ([`bootstrap_pmf`]). The interval's ends are the smallest `k / n` whose cumulative
    /// probability reaches 2.5% and 97.5%. Depends only on the 2x2 table.
    pub fn compare(&self, arm_a: &str, arm_b: &str) -> PairedComparison {
        let n = self.episodes();
        let rate = |k: u64| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        let (sr_a, sr_b) = (rate(self.both + self.a_not_b), rate(self.both + self.b_not_a));
        let (diff_lo, diff_hi) = self.interval().unwrap_or((-1.0, 1.0));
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
        }
    }

    /// The 95% percentile interval of [`PairedOutcomes::compare`]; `None` without episodes.
    fn interval(&self) -> Option<(f64, f64)> {
        let n = self.episodes();
        if n == 0 {
            return None;
        }
        let (pmf, offset) = bootstrap_pmf(n, self.a_not_b, self.b_not_a);
        let quantile = |q: f64| -> f64 {
            let mut cum = 0.0;
            for (i, p) in pmf.iter().enumerate() {
                cum += p;
                if cum >= q {
                    return (i as f64 - offset as f64) / n as f64;
                }
            }
            (pmf.len() as f64 - 1.0 - offset as f64) / n as f64
        };
        Some((quantile(0.025), quantile(0.975)))
    }
}

/// The exact bootstrap distribution of `x - y` for `n` episodes of which `b` are in the
/// `a_not_b` cell and `c` in the `b_not_a` cell: `pmf[k + offset] = P(x - y = k)` for
/// `k = -offset ..= offset`. Terms below `e^-50` of the largest are left out (their total is
/// far under the precision of a percentile); probabilities come from log-factorials summed
/// once, so a pair costs about `(12 sd(m)) x (12 sd(x | m))` terms, not `n^2`.
pub fn bootstrap_pmf(n: u64, b: u64, c: u64) -> (Vec<f64>, usize) {
    let offset = n as usize;
    let mut pmf = vec![0.0; 2 * offset + 1];
    if b + c == 0 {
        pmf[offset] = 1.0;
        return (pmf, offset);
    }
    let ln_fact = log_factorials(n);
    let ln_choose = |m: u64, k: u64| ln_fact[m as usize] - ln_fact[k as usize] - ln_fact[(m - k) as usize];
    let q = (b + c) as f64 / n as f64;
    let r = b as f64 / (b + c) as f64;
    // ln Binomial(k; m, p), with the edge probabilities 0 and 1 exact.
    let ln_binom = |k: u64, m: u64, p: f64| -> f64 {
        let term = |count: u64, prob: f64| if count == 0 { 0.0 } else { count as f64 * prob.ln() };
        ln_choose(m, k) + term(k, p) + term(m - k, 1.0 - p)
    };
    let range = |trials: u64, p: f64| -> (u64, u64) {
        // The mean +- 12 standard deviations (and at least 20 values) holds all the mass that
        // matters: the tail beyond is below e^-70.
        let mean = trials as f64 * p;
        let half = (12.0 * (trials as f64 * p * (1.0 - p)).sqrt()).max(20.0);
        (((mean - half).floor().max(0.0)) as u64, ((mean + half).ceil() as u64).min(trials))
    };
    let (m_lo, m_hi) = range(n, q);
    for m in m_lo..=m_hi {
        let ln_pm = ln_binom(m, n, q);
        if ln_pm < -745.0 {
            continue;
        }
        let (x_lo, x_hi) = range(m, r);
        for x in x_lo..=x_hi {
            let ln_p = ln_pm + ln_binom(x, m, r);
            if ln_p > -745.0 {
                // x - y = 2x - m.
                pmf[(offset as i64 + 2 * x as i64 - m as i64) as usize] += ln_p.exp();
            }
        }
    }
    (pmf, offset)
}

/// `ln k!` for `k = 0..=n`, each a compensated running sum of `ln i`.
fn log_factorials(n: u64) -> Vec<f64> {
    let mut out = Vec::with_capacity(n as usize + 1);
    let mut sum = Neumaier::default();
    out.push(0.0);
    for i in 1..=n {
        sum.add((i as f64).ln());
        out.push(sum.total());
    }
    out
}

/// Whether the paired difference interval lies within `[-tolerance, tolerance]` (false for a
/// negative or NaN tolerance).
pub fn equivalent(cmp: &PairedComparison, tolerance: f64) -> bool {
    cmp.diff_lo >= -tolerance && cmp.diff_hi <= tolerance
}

#[cfg(test)]
#[path = "paired_tests.rs"]
mod tests;
