//! The statistics come out as configured: the false-positive count per viewpoint (Poisson mean
//! or ratio of the true objects) and the label distribution (scene frequencies, uniform over a
//! vocabulary, a confusion table), over thousands of seeded viewpoints. Each check also shows it
//! has the power to fail: the observed counts reject a plausible wrong distribution.

mod common;

use std::collections::BTreeMap;

use common::*;
use serde_json::json;
use vlnbound_ideal_false_positives::IdealFalsePositives;
use vlnbound_plugin_sdk::core::{Perception, PerceptionInput};

/// Upper 1e-4 quantiles of chi-square with 1..=6 degrees of freedom: a correct distribution
/// fails one of these tests once in 10 000 seeds (and the seeds are fixed).
const CHI2_CRITICAL: [f64; 6] = [15.14, 18.42, 21.11, 23.51, 25.74, 27.86];

/// The number of false positives at each input.
fn counts(m: &mut IdealFalsePositives, inputs: &[PerceptionInput]) -> Vec<usize> {
    inputs.iter().map(|i| invented(&m.observe(i).unwrap()).len()).collect()
}

/// Label counts of every false positive over `inputs`.
fn label_counts(m: &mut IdealFalsePositives, inputs: &[PerceptionInput]) -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    for i in inputs {
        for d in invented(&m.observe(i).unwrap()) {
            *out.entry(d.label.clone()).or_insert(0.0) += 1.0;
        }
    }
    out
}

/// Pearson's chi-square of `observed` against probabilities `expected` (labels outside
/// `expected` make it infinite), and its degrees of freedom.
fn chi2(observed: &BTreeMap<String, f64>, expected: &[(&str, f64)]) -> (f64, usize) {
    let total: f64 = observed.values().sum();
    if observed.keys().any(|l| !expected.iter().any(|(e, _)| e == l)) {
        return (f64::INFINITY, expected.len() - 1);
    }
    let stat = expected
        .iter()
        .map(|(label, p)| {
            let e = p * total;
            (observed.get(*label).copied().unwrap_or(0.0) - e).powi(2) / e
        })
        .sum();
    (stat, expected.len() - 1)
}

fn assert_follows(observed: &BTreeMap<String, f64>, expected: &[(&str, f64)], wrong: &[(&str, f64)]) {
    let (stat, df) = chi2(observed, expected);
    assert!(stat < CHI2_CRITICAL[df - 1], "chi2 {stat:.1} (df {df}) for {observed:?} against {expected:?}");
    let (against_wrong, df) = chi2(observed, wrong);
    assert!(against_wrong > 10.0 * CHI2_CRITICAL[df - 1], "no power: chi2 {against_wrong:.1} against {wrong:?}");
}

#[test]
fn poisson_counts_have_the_configured_mean_variance_and_zeros() {
    let inputs = rooms(4000, 12, 1);
    for mean in [0.4, 1.7, 6.0] {
        let mut m = module(json!({"mean_per_viewpoint": mean, "seed": 3}));
        m.reset(&ctx(5)).unwrap();
        let c: Vec<f64> = counts(&mut m, &inputs).into_iter().map(|c| c as f64).collect();
        let n = c.len() as f64;
        let observed = c.iter().sum::<f64>() / n;
        let var = c.iter().map(|x| (x - observed).powi(2)).sum::<f64>() / (n - 1.0);
        let zeros = c.iter().filter(|x| **x == 0.0).count() as f64 / n;
        // 4.5 standard errors (for the mean: 5.5 % of 1.7, 2.9 % of 6: a mean 10 % off fails):
        // the mean's is sqrt(mean / n); the variance's about sqrt((mean + 2 mean^2) / n); P(0)'s
        // sqrt(p (1 - p) / n).
        assert!((observed - mean).abs() < 4.5 * (mean / n).sqrt(), "mean {mean}: observed {observed}");
        assert!((var - mean).abs() < 4.5 * ((mean + 2.0 * mean * mean) / n).sqrt(), "mean {mean}: variance {var}");
        let p0 = (-mean).exp();
        assert!((zeros - p0).abs() < 4.5 * (p0 * (1.0 - p0) / n).sqrt(), "mean {mean}: P(0) {zeros} vs {p0}");
    }
}

#[test]
fn ratio_counts_bracket_and_average_to_the_ratio_of_true_objects() {
    let inputs = rooms(2000, 12, 2);
    for ratio in [0.15, 0.5, 1.3] {
        let mut m = module(json!({"ratio": ratio}));
        m.reset(&ctx(1)).unwrap();
        let c = counts(&mut m, &inputs);
        let (mut total, mut expected, mut variance) = (0.0, 0.0, 0.0);
        for (k, i) in c.iter().zip(&inputs) {
            let x = ratio * i.ideal.len() as f64;
            assert!(*k as f64 == x.floor() || *k as f64 == x.floor() + 1.0, "ratio {ratio}: {k} for r N = {x}");
            let frac = x - x.floor();
            total += *k as f64;
            expected += x;
            variance += frac * (1.0 - frac);
        }
        assert!((total - expected).abs() < 4.5 * variance.sqrt() + 1.0, "ratio {ratio}: {total} vs {expected}");
    }
    // No true objects, no false positives by ratio.
    let mut m = module(json!({"ratio": 3.0, "labels": "uniform", "vocabulary": ["box"]}));
    assert!(invented(&m.observe(&room("empty", &[], 0)).unwrap()).is_empty());
}

#[test]
fn scene_labels_follow_the_viewpoint_frequencies() {
    // chair x6, door x3, dining table x2, lamp x1 at every viewpoint (different ids, so different draws).
    let inputs: Vec<_> = (0..2500).map(|v| room(&format!("vp{v}"), &[6, 3, 2, 1, 0], 4)).collect();
    let mut m = module(json!({"mean_per_viewpoint": 2.0}));
    m.reset(&ctx(2)).unwrap();
    let observed = label_counts(&mut m, &inputs);
    let expected = [("chair", 0.5), ("dining table", 2.0 / 12.0), ("door", 0.25), ("lamp", 1.0 / 12.0)];
    let uniform = [("chair", 0.25), ("dining table", 0.25), ("door", 0.25), ("lamp", 0.25)];
    assert_follows(&observed, &expected, &uniform);
}

#[test]
fn uniform_labels_follow_the_vocabulary() {
    let inputs = rooms(2000, 10, 6);
    let vocabulary = ["stool", "plant", "trashcan", "picture", "chair"];
    let mut m = module(json!({"mean_per_viewpoint": 2.5, "labels": "uniform", "vocabulary": vocabulary}));
    m.reset(&ctx(3)).unwrap();
    let observed = label_counts(&mut m, &inputs);
    let expected: Vec<(&str, f64)> = vocabulary.iter().map(|l| (*l, 0.2)).collect();
    let skewed: Vec<(&str, f64)> = vocabulary.iter().zip([0.3, 0.2, 0.2, 0.2, 0.1]).map(|(l, p)| (*l, p)).collect();
    assert_follows(&observed, &expected, &skewed);
}

#[test]
fn confusion_labels_follow_the_table_rows() {
    let dir = vlnbound_testkit::TempDir::new("fp", "confusion");
    let with_any = dir.0.join("with_any.tsv");
    let without_any = dir.0.join("without_any.tsv");
    let rows = "true_label\tfalse_label\tweight\nchair\tstool\t3\nchair\tsofa chair\t1\ntable\tdesk\t1\n";
    std::fs::write(&with_any, format!("{rows}*\ttrashcan\t1\n")).unwrap();
    std::fs::write(&without_any, rows).unwrap();
    // chair x2, door x1, dining table x1 (matched by its category `table`).
    let inputs: Vec<_> = (0..2500).map(|v| room(&format!("vp{v}"), &[2, 1, 1, 0, 0], 8)).collect();
    let table = |path: &std::path::Path| {
        module(json!({"mean_per_viewpoint": 2.0, "labels": "confusion", "confusion_table": path.to_str().unwrap()}))
    };
    // With `*`: the door is an anchor too (through `*`), so anchors are uniform over 4 objects.
    let observed = label_counts(&mut table(&with_any), &inputs);
    let expected = [("desk", 0.25), ("sofa chair", 0.125), ("stool", 0.375), ("trashcan", 0.25)];
    let by_label = [("desk", 0.25), ("sofa chair", 0.25), ("stool", 0.25), ("trashcan", 0.25)];
    assert_follows(&observed, &expected, &by_label);
    // Without `*`: the door has no row; the chairs and the table are the anchors.
    let observed = label_counts(&mut table(&without_any), &inputs);
    let expected = [("desk", 1.0 / 3.0), ("sofa chair", 1.0 / 6.0), ("stool", 0.5)];
    // Wrong: rows drawn per label (chair, table) instead of per object.
    let per_label = [("desk", 0.5), ("sofa chair", 0.125), ("stool", 0.375)];
    assert_follows(&observed, &expected, &per_label);
}
