//! Aggregates of episode metrics and binomial confidence intervals.

use serde::{Deserialize, Serialize};

use super::EpisodeMetrics;

/// Means over a set of episodes; rates are fractions in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of episodes.
    pub episodes: usize,
    /// Success rate.
    pub sr: f64,
    /// Oracle success rate.
    pub osr: f64,
    /// Mean official SPL.
    pub spl: f64,
    /// Mean SPL over the reference length.
    pub spl_ref: f64,
    /// Mean navigation error `NE`, metres (written as `ne_m`, the key reports and tools read).
    #[serde(rename = "ne_m")]
    pub nav_error_m: f64,
    /// Mean oracle error, metres.
    pub oracle_error_m: f64,
    /// Mean trajectory length `TL`, metres (written as `tl_m`).
    #[serde(rename = "tl_m")]
    pub trajectory_length_m: f64,
    /// Mean nDTW.
    pub ndtw: f64,
    /// Mean SDTW.
    pub sdtw: f64,
    /// Mean CLS.
    pub cls: f64,
    /// Mean steps.
    pub steps: f64,
    /// Wilson 95% interval of SR.
    pub sr_ci95: (f64, f64),
    /// Wilson 95% interval of OSR.
    pub osr_ci95: (f64, f64),
}

impl Summary {
    /// Aggregates `metrics`; an empty slice gives zeros and the interval `(0, 1)`.
    pub fn of<'a>(metrics: impl IntoIterator<Item = &'a EpisodeMetrics>) -> Self {
        let mut n = 0usize;
        let mut succ = 0usize;
        let mut osucc = 0usize;
        let mut sums = [0.0f64; 9];
        for m in metrics {
            n += 1;
            succ += m.success as usize;
            osucc += m.oracle_success as usize;
            let vals = [
                m.spl,
                m.spl_ref,
                m.nav_error_m,
                m.oracle_error_m,
                m.trajectory_length_m,
                m.ndtw,
                m.sdtw,
                m.cls,
                m.steps as f64,
            ];
            for (s, v) in sums.iter_mut().zip(vals) {
                *s += v;
            }
        }
        let mean = |k: usize| if n == 0 { 0.0 } else { sums[k] / n as f64 };
        let rate = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        Self {
            episodes: n,
            sr: rate(succ),
            osr: rate(osucc),
            spl: mean(0),
            spl_ref: mean(1),
            nav_error_m: mean(2),
            oracle_error_m: mean(3),
            trajectory_length_m: mean(4),
            ndtw: mean(5),
            sdtw: mean(6),
            cls: mean(7),
            steps: mean(8),
            sr_ci95: wilson_interval(succ, n, 1.959963984540054),
            osr_ci95: wilson_interval(osucc, n, 1.959963984540054),
        }
    }
}

/// Wilson score interval for `successes` out of `n` at normal quantile `z`.
pub fn wilson_interval(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_known_values() {
        // 40 of 100 at 95%: (0.3094, 0.4980) by the textbook formula.
        let (lo, hi) = wilson_interval(40, 100, 1.959963984540054);
        assert!((lo - 0.30948).abs() < 1e-4, "{lo}");
        assert!((hi - 0.49802).abs() < 1e-4, "{hi}");
        let (lo, hi) = wilson_interval(0, 10, 1.959963984540054);
        assert_eq!(lo, 0.0);
        assert!(hi > 0.27 && hi < 0.28);
    }
}
