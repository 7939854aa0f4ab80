//! The random draws of one viewpoint: how many false positives, and which label each one gets
//! (with the input object, if any, it is modelled on: its anchor).

use rand::Rng;
use vlnbound_plugin_sdk::core::SceneObject;

use crate::params::Rate;
use crate::tables::{ConfusionTable, WeightedLabels};

/// The number of false positives at a viewpoint with `n_true` input objects.
pub fn count(rng: &mut impl Rng, rate: Rate, n_true: usize) -> usize {
    match rate {
        Rate::Poisson(mean) => poisson(rng, mean),
        Rate::Ratio(r) => stochastic_round(rng, r * n_true as f64),
    }
}

/// A Poisson draw by inversion: walk the CDF from 0 until it passes a uniform `u`. Exact up to
/// rounding for the means accepted (<= 100, so `exp(-mean)` is far from underflow); about
/// `mean` steps, which is cheap next to placing the boxes.
pub fn poisson(rng: &mut impl Rng, mean: f64) -> usize {
    if !(mean > 0.0 && mean.is_finite()) {
        return 0;
    }
    let u: f64 = rng.random();
    let mut p = (-mean).exp();
    let mut cdf = p;
    // Rounding can leave the summed CDF a few ulps short of 1; the tail past this cap has no
    // mass in f64, so stopping there changes nothing else.
    let cap = (mean + 40.0 * mean.sqrt() + 40.0) as usize;
    let mut k = 0;
    while u >= cdf && k < cap {
        k += 1;
        p *= mean / k as f64;
        cdf += p;
    }
    k
}

/// `floor(x)` or `floor(x) + 1`, the latter with probability `x - floor(x)`: mean exactly `x`,
/// never further than 1 from it.
pub fn stochastic_round(rng: &mut impl Rng, x: f64) -> usize {
    if !(x > 0.0 && x.is_finite()) {
        return 0;
    }
    let whole = x.floor();
    whole as usize + usize::from(rng.random::<f64>() < x - whole)
}

/// Where labels come from, with the data each source needs.
#[derive(Debug, Clone, PartialEq)]
pub enum Labels {
    /// The raw name of a uniformly drawn input object.
    Scene,
    /// Uniform over these labels.
    Uniform(Vec<String>),
    /// Per the anchor's row of this table.
    Confusion(ConfusionTable),
}

/// One drawn label and its anchor (an index into the input objects).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LabelDraw<'a> {
    /// The false positive's label.
    pub label: &'a str,
    /// The input object it is modelled on, if any (placement next to it, size of its kind).
    pub anchor: Option<usize>,
}

/// The label draws of one viewpoint, prepared once per call (the confusion rows of its objects).
#[derive(Debug)]
pub struct ViewpointLabels<'a> {
    labels: &'a Labels,
    objects: &'a [SceneObject],
    /// Confusion only: the objects that have a row (raw name, category or `*`) and that row.
    rows: Vec<(usize, &'a WeightedLabels)>,
}

impl<'a> ViewpointLabels<'a> {
    /// Prepares the draws of `labels` over the input `objects`.
    pub fn new(labels: &'a Labels, objects: &'a [SceneObject]) -> Self {
        let rows = match labels {
            Labels::Confusion(table) => objects
                .iter()
                .enumerate()
                .filter_map(|(i, o)| Some((i, table.row_for(&o.raw_name, &o.category)?)))
                .collect(),
            _ => Vec::new(),
        };
        Self { labels, objects, rows }
    }

    /// One label, or `None` when this source has nothing to draw from at this viewpoint: no
    /// input object for `Scene`; for `Confusion`, no object with a row and no `*` row to use
    /// without one.
    ///
    /// - `Scene`: an object uniformly; its raw name, itself as the anchor.
    /// - `Uniform`: a label uniformly; an object uniformly as the anchor (if there is one).
    /// - `Confusion`: an object uniformly among those with a row; a false label from its row. With
    ///   no objects at all, the `*` row without an anchor.
    pub fn draw(&self, rng: &mut impl Rng) -> Option<LabelDraw<'a>> {
        match self.labels {
            Labels::Scene => {
                let i = pick(rng, self.objects.len())?;
                Some(LabelDraw { label: &self.objects[i].raw_name, anchor: Some(i) })
            }
            Labels::Uniform(vocabulary) => {
                let label = vocabulary.get(pick(rng, vocabulary.len())?)?;
                Some(LabelDraw { label, anchor: pick(rng, self.objects.len()) })
            }
            Labels::Confusion(table) => {
                if self.rows.is_empty() {
                    let row = table.any_row().filter(|_| self.objects.is_empty())?;
                    return Some(LabelDraw { label: row.draw(rng.random()), anchor: None });
                }
                let (i, row) = *self.rows.get(pick(rng, self.rows.len())?)?;
                Some(LabelDraw { label: row.draw(rng.random()), anchor: Some(i) })
            }
        }
    }
}

/// A uniform index below `len`; `None` when `len` is 0.
pub fn pick(rng: &mut impl Rng, len: usize) -> Option<usize> {
    (len > 0).then(|| rng.random_range(0..len))
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn poisson_has_the_right_mean_variance_and_zero_mass() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for mean in [0.3, 2.0, 17.0, 100.0] {
            let n = 40_000;
            let draws: Vec<f64> = (0..n).map(|_| poisson(&mut rng, mean) as f64).collect();
            let m = draws.iter().sum::<f64>() / n as f64;
            let var = draws.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            // 5 standard errors of the mean; the variance of a Poisson equals its mean.
            assert!((m - mean).abs() < 5.0 * (mean / n as f64).sqrt(), "mean {mean}: {m}");
            assert!((var / mean - 1.0).abs() < 0.05, "mean {mean}: variance {var}");
            let zeros = draws.iter().filter(|d| **d == 0.0).count() as f64 / n as f64;
            assert!((zeros - (-mean).exp()).abs() < 0.01, "mean {mean}: P(0) {zeros}");
        }
        assert_eq!(poisson(&mut rng, 0.0), 0);
    }

    #[test]
    fn stochastic_rounding_brackets_and_averages_to_x() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for x in [0.0, 0.25, 3.0, 7.6] {
            let n = 20_000;
            let draws: Vec<usize> = (0..n).map(|_| stochastic_round(&mut rng, x)).collect();
            assert!(draws.iter().all(|d| *d as f64 == x.floor() || *d as f64 == x.floor() + 1.0));
            let m = draws.iter().sum::<usize>() as f64 / n as f64;
            assert!((m - x).abs() < 0.02, "{x}: {m}");
        }
    }
}
