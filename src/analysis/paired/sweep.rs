//! Across a sweep: Holm's correction of its comparisons, the episodes a McNemar test needs
//! (with the normal quantile it takes), and the saturation verdict.
//!
//! Std Rust has no inverse normal, and alpha and power are parameters here, so the quantile is
//! computed, not tabulated.

use serde::{Deserialize, Serialize};

use super::{PairedComparison, equivalent};

/// Holm's step-down adjusted p-values, in the input's order: the `j`-th smallest (from 0) of
/// `m` becomes `min(1, max over i <= j of (m - i) p_(i))`, so the adjusted values keep the
/// raw ones' order. A NaN counts as 1 (no evidence) and values are clamped to [0, 1].
pub fn holm(p: &[f64]) -> Vec<f64> {
    let clean: Vec<f64> = p.iter().map(|&x| if x.is_nan() { 1.0 } else { x.clamp(0.0, 1.0) }).collect();
    let mut order: Vec<usize> = (0..clean.len()).collect();
    order.sort_by(|&i, &j| clean[i].total_cmp(&clean[j]));
    let m = clean.len();
    let mut out = vec![1.0; m];
    let mut running = 0.0_f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * clean[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The standard normal quantile `z` with `P[Z <= z] = p`: Acklam's rational approximation
/// (relative error 1.15e-9) refined by one Halley step against [`normal_cdf`], which leaves
/// about 1e-14. `-inf` at 0, `+inf` at 1, NaN outside [0, 1].
pub fn normal_quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p > 0.5 {
        // 1 - p is exact for p in [0.5, 1] (Sterbenz), so the upper half mirrors the lower.
        return -normal_quantile(1.0 - p);
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] =
        [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let poly = |coef: &[f64], x: f64| coef.iter().fold(0.0, |acc, c| acc * x + c);
    let x = if p < 0.02425 {
        let q = (-2.0 * p.ln()).sqrt();
        poly(&C, q) / (poly(&D, q) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        poly(&A, r) * q / (poly(&B, r) * r + 1.0)
    };
    // Halley's step on f(x) = cdf(x) - p, with f' = pdf(x) and f'' = -x pdf(x).
    let u = (normal_cdf(x) - p) * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    // Below p ~ 1e-310 the pdf underflows and the step is 0 * inf: Acklam's value stands.
    let refined = x - u / (1.0 + 0.5 * x * u);
    if refined.is_finite() { refined } else { x }
}

/// The standard normal distribution function, to about 1e-14 relative in either tail.
pub fn normal_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x > 0.0 {
        return 1.0 - normal_cdf(-x);
    }
    let pdf = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    if x > -2.0 {
        // Marsaglia's series 1/2 + pdf (x + x^3/3 + x^5/15 + ...): every term has x's sign.
        let (mut term, mut sum) = (x, x);
        for k in 1..200 {
            term *= x * x / f64::from(2 * k + 1);
            if sum + term == sum {
                break;
            }
            sum += term;
        }
        0.5 + pdf * sum
    } else {
        // Laplace's continued fraction of the Mills ratio, evaluated from depth 100 up; at
        // |x| >= 2 it has converged to the last bit there.
        let t = -x;
        let cf = (1..=100).rev().fold(t, |f, k| t + f64::from(k) / f);
        pdf / cf
    }
}

/// The real-valued number of paired episodes a two-sided McNemar test at level `alpha` needs
/// to detect a difference `d` in SR with probability `power`, when a fraction `q` of episodes
/// is discordant (Connor's normal approximation):
/// `(z(1 - alpha/2) sqrt(q) + z(power) sqrt(q - d^2))^2 / d^2`. `None` when `d = 0`, `q < d^2`,
/// `q > 1`, `alpha` or `power` outside (0, 1), or any input is not finite.
pub fn episodes_needed_real(d: f64, q: f64, alpha: f64, power: f64) -> Option<f64> {
    let finite = [d, q, alpha, power].iter().all(|v| v.is_finite());
    let d2 = d * d;
    let open = |v: f64| v > 0.0 && v < 1.0;
    if !finite || d == 0.0 || q < d2 || q > 1.0 || !open(alpha) || !open(power) {
        return None;
    }
    let za = normal_quantile(1.0 - alpha / 2.0);
    let zb = normal_quantile(power);
    let n = (za * q.sqrt() + zb * (q - d2).sqrt()).powi(2) / d2;
    n.is_finite().then_some(n)
}

/// [`episodes_needed_real`] rounded up to whole episodes.
pub fn episodes_needed(d: f64, q: f64, alpha: f64, power: f64) -> Option<u64> {
    let n = episodes_needed_real(d, q, alpha, power)?.ceil();
    // u64::MAX as f64 rounds up to 2^64, so `<` keeps the cast exact.
    (n < u64::MAX as f64).then_some(n as u64)
}

/// [`episodes_needed`] at the usual alpha = 0.05 (two-sided) and power = 0.8.
pub fn episodes_needed_default(d: f64, q: f64) -> Option<u64> {
    episodes_needed(d, q, 0.05, 0.8)
}

/// Whether a sweep's SR saturates, from [`saturation`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum Saturation {
    /// The smallest swept value that passes: not significantly below the best arm (Holm) and
    /// within the tolerance of it (bootstrap interval).
    SaturatesFrom {
        /// The swept value.
        x: f64,
        /// Its arm.
        arm: String,
        /// Its Holm-adjusted McNemar p-value against the best (1 for the best itself).
        p_holm: f64,
        /// Lower end of its difference interval against the best.
        diff_lo: f64,
        /// Upper end.
        diff_hi: f64,
        /// Whether every larger swept value passes too (a plateau, not a lucky point).
        monotone: bool,
    },
    /// No value other than the best passes.
    NotShown {
        /// Paired episodes that would detect a difference of the tolerance at 80% power and the
        /// given alpha, at the pooled discordance rate (`None` where [`episodes_needed`] is).
        episodes_needed: Option<u64>,
        /// Discordant episodes over paired episodes, pooled over the comparisons with the best.
        pooled_discordance: f64,
    },
}

/// The saturation verdict of a sweep: `points` are `(x, comparison)` with each point's arm as A
/// against the sweep's best arm (highest SR) as B; the best's own entry (`arm_a == arm_b`) has
/// p = 1 and interval [0, 0]. A point passes when it is not significantly below the best
/// (`p_holm < alpha` with `diff < 0`, Holm over all comparisons but the best's own) and
/// [`equivalent`] within `tolerance`. The verdict is the smallest passing `x` (any order of
/// `points` is fine), or [`Saturation::NotShown`] when no point but the best passes: the best
/// passes against itself trivially, which alone shows no plateau.
pub fn saturation(points: &[(f64, PairedComparison)], alpha: f64, tolerance: f64) -> Saturation {
    let is_best = |c: &PairedComparison| c.arm_a == c.arm_b;
    let others: Vec<usize> = (0..points.len()).filter(|&i| !is_best(&points[i].1)).collect();
    let adjusted = holm(&others.iter().map(|&i| points[i].1.p_mcnemar).collect::<Vec<_>>());
    let mut p_holm: Vec<f64> = points.iter().map(|(_, c)| c.p_mcnemar).collect();
    for (&i, p) in others.iter().zip(adjusted) {
        p_holm[i] = p;
    }
    let passes: Vec<bool> = points
        .iter()
        .zip(&p_holm)
        .map(|((_, c), &p)| !(p < alpha && c.diff < 0.0) && equivalent(c, tolerance))
        .collect();
    let first = (0..points.len()).filter(|&i| passes[i]).min_by(|&i, &j| points[i].0.total_cmp(&points[j].0));
    let other_passes = others.iter().any(|&i| passes[i]);
    match first {
        Some(i) if other_passes => {
            let (x, c) = &points[i];
            let monotone = (0..points.len()).all(|j| passes[j] || points[j].0.total_cmp(x).is_le());
            Saturation::SaturatesFrom {
                x: *x,
                arm: c.arm_a.clone(),
                p_holm: p_holm[i],
                diff_lo: c.diff_lo,
                diff_hi: c.diff_hi,
                monotone,
            }
        }
        _ => {
            let discordant: u64 = others.iter().map(|&i| points[i].1.a_not_b + points[i].1.b_not_a).sum();
            let paired: u64 = others.iter().map(|&i| points[i].1.episodes).sum();
            let q = if paired == 0 { 0.0 } else { discordant as f64 / paired as f64 };
            Saturation::NotShown { episodes_needed: episodes_needed(tolerance, q, alpha, 0.8), pooled_discordance: q }
        }
    }
}
