//! Helpers of the `objects_*` tests beyond `eval_support` (data directory, scratch directories).
#![allow(dead_code)]

/// Median and the given percentile (0..=100, nearest rank) of a non-empty list.
pub fn median_and_percentile(mut v: Vec<f64>, pct: f64) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let med = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
    let k = ((pct / 100.0) * n as f64).ceil() as usize;
    (med, v[k.clamp(1, n) - 1])
}
