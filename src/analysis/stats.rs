//! Small statistics: least-squares lines, rates with Wilson intervals, interval overlap.

use serde::{Deserialize, Serialize};
use vlnbound_core::metrics::wilson_interval;

/// The 97.5% normal quantile (two-sided 95% intervals).
pub const Z95: f64 = 1.959963984540054;

/// A least-squares line `y = slope * x + intercept` and its coefficient of determination.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearFit {
    /// Slope.
    pub slope: f64,
    /// Intercept.
    pub intercept: f64,
    /// R^2 (1 when all y are equal and fitted exactly).
    pub r2: f64,
    /// Number of points.
    pub n: usize,
    /// Whether every y is the same (the line is flat and R^2 says nothing; drift arms, whose
    /// names never change, give a constant S_match).
    #[serde(default)]
    pub y_constant: bool,
}

/// Fits a line to `(x, y)` points; `None` with fewer than two distinct x.
pub fn linear_fit(points: &[(f64, f64)]) -> Option<LinearFit> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = points.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= f64::EPSILON * nf {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_tot: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    let ss_res: f64 = points.iter().map(|p| (p.1 - (slope * p.0 + intercept)).powi(2)).sum();
    let r2 = if ss_tot <= 0.0 { 1.0 } else { 1.0 - ss_res / ss_tot };
    Some(LinearFit { slope, intercept, r2, n, y_constant: ss_tot <= 0.0 })
}

/// A rate with its Wilson 95% interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// `k / n` (0 when `n = 0`).
    pub value: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
}

impl Rate {
    /// The rate of `k` in `n`.
    pub fn new(k: usize, n: usize) -> Self {
        let (lo, hi) = wilson_interval(k, n, Z95);
        Self { k, n, value: if n == 0 { 0.0 } else { k as f64 / n as f64 }, lo, hi }
    }

    /// Whether the two intervals overlap.
    pub fn overlaps(&self, other: &Rate) -> bool {
        self.lo <= other.hi && other.lo <= self.hi
    }
}

/// Mean of a slice (0 for an empty one).
pub fn mean(values: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in values {
        s += v;
        n += 1;
    }
    if n == 0 { 0.0 } else { s / n as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_has_r2_one() {
        let f = linear_fit(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && (f.intercept - 1.0).abs() < 1e-12 && (f.r2 - 1.0).abs() < 1e-12);
        assert!(!f.y_constant);
    }

    #[test]
    fn constant_y_is_flagged_not_a_perfect_fit() {
        // Drift arms keep every name: S_match is 1 at every target IoU, and R^2 = 1 means nothing.
        let f = linear_fit(&[(0.05, 1.0), (0.4, 1.0), (0.8, 1.0)]).unwrap();
        assert!(f.y_constant && f.slope == 0.0 && f.intercept == 1.0, "{f:?}");
    }

    #[test]
    fn noisy_line_by_hand() {
        // x = 0,1,2,3; y = 0,2,1,3: slope 0.8, intercept 0.3, R^2 = 0.64.
        let f = linear_fit(&[(0.0, 0.0), (1.0, 2.0), (2.0, 1.0), (3.0, 3.0)]).unwrap();
        assert!((f.slope - 0.8).abs() < 1e-12, "{f:?}");
        assert!((f.intercept - 0.3).abs() < 1e-12);
        assert!((f.r2 - 0.64).abs() < 1e-12);
        assert!(linear_fit(&[(1.0, 0.0), (1.0, 2.0)]).is_none());
    }

    #[test]
    fn overlap_of_rates() {
        assert!(Rate::new(40, 100).overlaps(&Rate::new(45, 100)));
        assert!(!Rate::new(10, 100).overlaps(&Rate::new(60, 100)));
    }
}
