//! The paired statistics on hand cases, and against an independent Python computation (exact
//! integer arithmetic for McNemar and the bootstrap distribution, Holm from its definition,
//! `statistics.NormalDist`).

use std::io::Write;
use std::process::{Command, Stdio};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use super::*;
use crate::analysis::stats;

/// The reference side: reads the cases as JSON on stdin, prints the answers as JSON.
const REFERENCE: &str = r#"
import json, math, sys
from fractions import Fraction
from statistics import NormalDist

def mcnemar(b, c):
    n, k = b + c, min(b, c)
    if n == 0:
        return 1.0
    # sum_{i <= k} C(n, i) in exact integers (the recurrence; math.comb checks its last term).
    total, term = 0, 1
    for i in range(k + 1):
        total += term
        if i == k:
            assert term == math.comb(n, k)
        term = term * (n - i) // (i + 1)
    return float(min(Fraction(1), Fraction(2 * total, 2 ** n)))

def holm(p):
    # From the definition: the j-th smallest of m is scaled by (m - j), then the running max.
    m = len(p)
    rank = sorted(range(m), key=lambda i: p[i])
    pos = {i: r for r, i in enumerate(rank)}
    return [max(min(1.0, (m - pos[j]) * p[j]) for j in range(m) if pos[j] <= pos[i]) for i in range(m)]

def needed(d, q, alpha, power):
    z = NormalDist().inv_cdf
    return (z(1 - alpha / 2) * math.sqrt(q) + z(power) * math.sqrt(q - d * d)) ** 2 / (d * d)

def bootstrap(n, b, c):
    # The exact bootstrap distribution of x - y, summed over every multinomial (x, y, rest) in
    # exact fractions; the interval's ends are the smallest k / n whose cumulative
    # probability reaches 2.5% and 97.5%.
    pmf = {}
    for x in range(n + 1):
        for y in range(n - x + 1):
            ways = math.comb(n, x) * math.comb(n - x, y)
            p = Fraction(ways * b**x * c**y * (n - b - c)**(n - x - y), n**n)
            pmf[x - y] = pmf.get(x - y, 0) + p
    ends = []
    for q in (Fraction(25, 1000), Fraction(975, 1000)):
        cum = Fraction(0)
        for k in sorted(pmf):
            cum += pmf[k]
            if cum >= q:
                ends.append(k / n)
                break
    return ends

cases = json.load(sys.stdin)
json.dump({
    "bootstrap": [bootstrap(*t) for t in cases["bootstrap"]],
    "mcnemar": [mcnemar(b, c) for b, c in cases["mcnemar"]],
    "holm": [holm(p) for p in cases["holm"]],
    "needed": [needed(*c) for c in cases["needed"]],
    "quantile": [NormalDist().inv_cdf(p) for p in cases["quantile"]],
}, sys.stdout)
"#;

/// The reference answers to `cases`, or `None` (skipped with a notice) without Python.
fn reference(cases: &Value) -> Option<Value> {
    let py = vlnbound_testkit::python("the paired statistics' Python reference")?;
    let mut child = Command::new(&py)
        .args(["-c", REFERENCE])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", py.display()));
    child.stdin.take().unwrap().write_all(cases.to_string().as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "the Python reference failed: {}", out.status);
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn mcnemar_hand_cases() {
    assert_eq!(mcnemar_exact(0, 0), 1.0);
    assert_eq!(mcnemar_exact(3, 3), 1.0);
    assert_eq!(mcnemar_exact(1, 0), 1.0);
    assert!((mcnemar_exact(0, 5) - 0.0625).abs() < 1e-15);
    // n = 10, k = 2: 2 (1 + 10 + 45) / 1024.
    assert!((mcnemar_exact(2, 8) - 112.0 / 1024.0).abs() < 1e-15);
    for (b, c) in [(0, 5), (2, 8), (17, 40), (24_900, 25_100)] {
        assert_eq!(mcnemar_exact(b, c), mcnemar_exact(c, b), "({b}, {c})");
    }
    // n = 50000 with close counts: near the continuity-corrected normal approximation, and
    // closer counts give larger p.
    let (far, near) = (mcnemar_exact(24_900, 25_100), mcnemar_exact(24_950, 25_050));
    let approx = 2.0 * normal_cdf(-(199.0 / 50_000f64.sqrt()));
    assert!((far - approx).abs() < 1e-3, "{far} vs {approx}");
    assert!(far < near && near < 1.0, "{far} {near}");
    assert_eq!(mcnemar_exact(25_000, 25_000), 1.0);
    // 2 * 2^-1000 is far below f64 factorials' reach but representable.
    assert!((mcnemar_exact(0, 1000) / 2f64.powi(-999) - 1.0).abs() < 1e-12);
}

#[test]
fn against_python() {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut tables: Vec<(u64, u64)> = (0..20).map(|_| (rng.random_range(0..=300), rng.random_range(0..=300))).collect();
    tables.extend([
        (20_000, 19_700),
        (9_000, 9_310),
        (12, 988),
        (12, 19_988),
        (0, 1_000),
        (50_000, 49_400),
        (49_990, 50_010),
    ]);
    let holm_cases: Vec<Vec<f64>> = (0..20)
        .map(|_| {
            let m = rng.random_range(1..=12);
            // Some tiny p-values, so the adjustment is not always capped at 1.
            (0..m).map(|_| rng.random::<f64>().powi(rng.random_range(1..=6))).collect()
        })
        .collect();
    let needed_cases: Vec<[f64; 4]> = (0..20)
        .map(|_| {
            let d: f64 = rng.random_range(0.01..0.3);
            let q = d * d + rng.random_range(0.0..(1.0 - d * d));
            [d, q, rng.random_range(0.001..0.2), rng.random_range(0.5..0.99)]
        })
        .collect();
    let quantiles = [1e-300, 1e-12, 1e-6, 0.001, 0.02, 0.025, 0.03, 0.2, 0.5, 0.8, 0.975, 0.999_999];
    // Bootstrap tables small enough for the exact O(n^2) sum in fractions.
    let boot_cases: Vec<(u64, u64, u64)> = (0..20)
        .map(|_| {
            let n = rng.random_range(1..=70u64);
            let b = rng.random_range(0..=n);
            (n, b, rng.random_range(0..=n - b))
        })
        .collect();
    let cases = json!({
        "mcnemar": tables, "holm": holm_cases, "needed": needed_cases, "quantile": quantiles, "bootstrap": boot_cases,
    });
    let Some(answers) = reference(&cases) else { return };
    let lengths =
        ["mcnemar", "holm", "needed", "quantile", "bootstrap"].map(|k| answers[k].as_array().map_or(0, Vec::len));
    assert_eq!(lengths, [tables.len(), holm_cases.len(), needed_cases.len(), quantiles.len(), boot_cases.len()]);
    for (&(n, b, c), want) in boot_cases.iter().zip(answers["bootstrap"].as_array().unwrap()) {
        let t = table(0, b, c, n - b - c).compare("a", "b");
        let want = floats(want);
        assert!(
            (t.diff_lo - want[0]).abs() <= 1e-12 && (t.diff_hi - want[1]).abs() <= 1e-12,
            "bootstrap interval of (n {n}, b {b}, c {c}): [{}, {}] vs Python {want:?}",
            t.diff_lo,
            t.diff_hi
        );
    }
    for ((b, c), want) in tables.iter().zip(floats(&answers["mcnemar"])) {
        let got = mcnemar_exact(*b, *c);
        assert!((got - want).abs() <= 1e-12, "McNemar ({b}, {c}): {got} vs Python {want}");
        assert!((got - want).abs() <= 1e-11 * want, "McNemar ({b}, {c}) relative: {got} vs Python {want}");
    }
    for (p, want) in holm_cases.iter().zip(answers["holm"].as_array().unwrap()) {
        for (got, want) in holm(p).iter().zip(floats(want)) {
            assert!((got - want).abs() <= 1e-12, "Holm of {p:?}: {got} vs Python {want}");
        }
    }
    for (&[d, q, alpha, power], want) in needed_cases.iter().zip(floats(&answers["needed"])) {
        let got = episodes_needed_real(d, q, alpha, power).unwrap();
        assert!((got - want).abs() <= 1e-9 * want, "episodes for {d} {q} {alpha} {power}: {got} vs Python {want}");
        // Rounding agrees unless the two straddle an integer (not in this draw).
        assert_eq!(episodes_needed(d, q, alpha, power), Some(want.ceil() as u64));
    }
    for (&p, want) in quantiles.iter().zip(floats(&answers["quantile"])) {
        let got = normal_quantile(p);
        assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "quantile({p}): {got} vs Python {want}");
    }
}

fn table(both: u64, a_not_b: u64, b_not_a: u64, neither: u64) -> PairedOutcomes {
    PairedOutcomes { both, a_not_b, b_not_a, neither }
}

#[test]
fn comparison_counts_and_rates() {
    let a = [true, true, false, false, true, false];
    let b = [true, false, true, false, false, false];
    let t = PairedOutcomes::from_aligned(&a, &b).unwrap();
    assert_eq!(t, table(1, 2, 1, 2));
    assert!(PairedOutcomes::from_aligned(&a, &b[1..]).is_none());
    let c = t.compare("a", "b");
    assert_eq!((c.episodes, c.a_not_b, c.b_not_a), (6, 2, 1));
    assert!((c.sr_a - 0.5).abs() < 1e-15 && (c.sr_b - 2.0 / 6.0).abs() < 1e-15);
    // n = 3, k = 1: 2 (1 + 3) / 8 = 1.
    assert!((c.diff - 1.0 / 6.0).abs() < 1e-15 && (c.p_mcnemar - 1.0).abs() < 1e-15);
    let back: PairedComparison = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
    // No episode: nothing known about the difference; no discordance: the interval is a point.
    let none = table(0, 0, 0, 0).compare("a", "b");
    assert_eq!((none.diff_lo, none.diff_hi, none.p_mcnemar, none.sr_a), (-1.0, 1.0, 1.0, 0.0));
    let same = table(40, 0, 0, 60).compare("a", "b");
    assert_eq!((same.diff_lo, same.diff_hi, same.p_mcnemar), (0.0, 0.0, 1.0));
}

#[test]
fn bootstrap_matches_the_normal_approximation_at_large_n() {
    let t = table(1_200, 480, 320, 2_000);
    let c = t.compare("a", "b");
    let (n, d) = (4_000.0, 0.04);
    assert!((c.diff - d).abs() < 1e-15);
    assert!(c.diff_lo < d && d < c.diff_hi, "{c:?}");
    // The paired difference's variance: ((b + c) / n - d^2) / n.
    let normal = 2.0 * stats::Z95 * ((800.0 / n) - d * d).sqrt() / n.sqrt();
    let width = c.diff_hi - c.diff_lo;
    assert!((width / normal - 1.0).abs() < 0.05, "bootstrap width {width} vs normal {normal}");
    assert!(((c.diff_lo + c.diff_hi) / 2.0 - d).abs() < 0.05 * width, "{c:?}");
    // The distribution sums to 1 (the left-out terms are negligible; the log-factorials of n = 4000
    // carry about 1e-12 of relative error) and has mean b - c.
    let (pmf, offset) = bootstrap_pmf(4_000, 480, 320);
    let total: f64 = pmf.iter().sum();
    let mean: f64 = pmf.iter().enumerate().map(|(i, p)| (i as f64 - offset as f64) * p).sum();
    assert!((total - 1.0).abs() < 1e-10 && (mean - 160.0).abs() < 1e-6, "{total} {mean}");
}

#[test]
fn bootstrap_ignores_the_episode_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let a: Vec<bool> = (0..200).map(|_| rng.random_bool(0.6)).collect();
    let b: Vec<bool> = a.iter().map(|&x| if rng.random_bool(0.2) { !x } else { x }).collect();
    let mut order: Vec<usize> = (0..200).collect();
    order.reverse();
    order.swap(3, 150);
    let (ra, rb): (Vec<bool>, Vec<bool>) = order.iter().map(|&i| (a[i], b[i])).unzip();
    let first = PairedOutcomes::from_aligned(&a, &b).unwrap().compare("a", "b");
    let again = PairedOutcomes::from_aligned(&ra, &rb).unwrap().compare("a", "b");
    assert_eq!(first, again);
}

#[test]
fn alignment_keeps_common_keys_in_order() {
    let a = [("e5", true), ("e1", true), ("e2", false), ("e3", true), ("e5", false), ("e6", true)];
    let b = [("e3", false), ("e1", true), ("e4", true), ("e2", true), ("e7", true), ("e7", true)];
    let al = align(a, b);
    assert_eq!(al.keys, ["e1", "e2", "e3"]);
    assert_eq!((al.a.as_slice(), al.b.as_slice()), ([true, false, true].as_slice(), [true, true, false].as_slice()));
    assert_eq!((al.only_in_a, al.only_in_b, al.repeated), (1, 1, 2));
    assert_eq!(al.outcomes(), table(1, 1, 1, 0));
}

#[test]
fn holm_by_hand() {
    // Sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 -> running max 0.06.
    let got = holm(&[0.01, 0.04, 0.03, 0.005]);
    for (g, w) in got.iter().zip([0.03, 0.06, 0.06, 0.02]) {
        assert!((g - w).abs() < 1e-15, "{got:?}");
    }
    assert!(holm(&[]).is_empty());
    assert_eq!(holm(&[f64::NAN, 0.3]), [1.0, 0.6]);
    assert_eq!(holm(&[0.9, 0.8]), [1.0, 1.0]);
}

#[test]
fn episodes_needed_by_hand() {
    // (1.959964 sqrt(0.2) + 0.841621 sqrt(0.19))^2 / 0.01 = 154.60...
    let n = episodes_needed_real(0.1, 0.2, 0.05, 0.8).unwrap();
    assert!((n - 154.6).abs() < 0.05, "{n}");
    assert_eq!(episodes_needed_default(0.1, 0.2), Some(155));
    assert_eq!(episodes_needed_default(-0.1, 0.2), Some(155));
    assert_eq!(episodes_needed_default(0.0, 0.2), None);
    assert_eq!(episodes_needed_default(0.5, 0.2), None);
    assert_eq!(episodes_needed_default(f64::NAN, 0.2), None);
    assert_eq!(episodes_needed(0.1, 0.2, 0.0, 0.8), None);
    assert!((normal_quantile(0.975) - stats::Z95).abs() < 1e-14);
    assert_eq!((normal_quantile(0.0), normal_quantile(1.0)), (f64::NEG_INFINITY, f64::INFINITY));
    assert!(normal_quantile(1.5).is_nan());
    let smallest = normal_quantile(f64::from_bits(1));
    assert!(smallest.is_finite() && (-39.0..-38.0).contains(&smallest), "{smallest}");
}

fn vs_best(arm: &str, diff: f64, lo: f64, hi: f64, p: f64) -> PairedComparison {
    PairedComparison {
        arm_a: arm.into(),
        arm_b: "best".into(),
        episodes: 100,
        both: 50,
        a_not_b: 5,
        b_not_a: 15,
        neither: 30,
        sr_a: 0.55,
        sr_b: 0.65,
        diff,
        p_mcnemar: p,
        diff_lo: lo,
        diff_hi: hi,
    }
}

fn best() -> PairedComparison {
    PairedComparison { arm_a: "best".into(), a_not_b: 0, b_not_a: 0, ..vs_best("best", 0.0, 0.0, 0.0, 1.0) }
}

#[test]
fn saturation_from_the_first_passing_value() {
    let points = vec![
        (0.2, vs_best("r0.2", -0.3, -0.4, -0.2, 1e-6)),
        (0.4, vs_best("r0.4", -0.1, -0.15, -0.05, 0.001)),
        (0.6, vs_best("r0.6", -0.01, -0.03, 0.01, 0.5)),
        (0.8, vs_best("r0.8", -0.005, -0.02, 0.015, 0.6)),
        (1.0, best()),
    ];
    let want = Saturation::SaturatesFrom {
        x: 0.6,
        arm: "r0.6".into(),
        p_holm: 1.0,
        diff_lo: -0.03,
        diff_hi: 0.01,
        monotone: true,
    };
    assert_eq!(saturation(&points, 0.05, 0.05), want);
    let mut shuffled = points.clone();
    shuffled.reverse();
    shuffled.swap(0, 2);
    assert_eq!(saturation(&shuffled, 0.05, 0.05), want);
    let back: Saturation = serde_json::from_str(&serde_json::to_string(&want).unwrap()).unwrap();
    assert_eq!(back, want);
}

#[test]
fn saturation_says_when_a_larger_value_fails() {
    let points = vec![
        (0.4, vs_best("r0.4", -0.01, -0.04, 0.02, 0.5)),
        // Not significant, but too uncertain to call equivalent.
        (0.6, vs_best("r0.6", -0.02, -0.08, 0.02, 0.2)),
        (0.8, vs_best("r0.8", 0.0, -0.02, 0.02, 1.0)),
        (1.0, best()),
    ];
    let Saturation::SaturatesFrom { x, monotone, .. } = saturation(&points, 0.05, 0.05) else { panic!() };
    assert_eq!((x, monotone), (0.4, false));
}

#[test]
fn holm_rescues_a_raw_significance() {
    // p = 0.03 < 0.05 alone, but 3 comparisons make it at least 0.06 after Holm.
    let points = vec![
        (0.5, vs_best("r0.5", -0.02, -0.04, 0.0, 0.03)),
        (0.7, vs_best("r0.7", -0.01, -0.03, 0.01, 0.4)),
        (0.9, vs_best("r0.9", -0.01, -0.03, 0.01, 0.5)),
        (1.0, best()),
    ];
    let Saturation::SaturatesFrom { x, p_holm, .. } = saturation(&points, 0.05, 0.05) else { panic!() };
    assert_eq!(x, 0.5);
    assert!((p_holm - 0.09).abs() < 1e-15, "{p_holm}");
}

#[test]
fn only_the_best_passing_is_not_shown() {
    let mut wide = vs_best("r0.5", -0.05, -0.15, 0.05, 0.2);
    (wide.a_not_b, wide.b_not_a) = (10, 30);
    let points = vec![(0.5, wide), (0.8, vs_best("r0.8", -0.2, -0.3, -0.1, 1e-5)), (1.0, best())];
    // Pooled discordance (40 + 20) / 200 = 0.3.
    let want = Saturation::NotShown { episodes_needed: episodes_needed(0.05, 0.3, 0.05, 0.8), pooled_discordance: 0.3 };
    assert_eq!(saturation(&points, 0.05, 0.05), want);
    assert!(matches!(want, Saturation::NotShown { episodes_needed: Some(n), .. } if n > 900));
    assert_eq!(saturation(&[], 0.05, 0.05), Saturation::NotShown { episodes_needed: None, pooled_discordance: 0.0 });
}

#[test]
fn equivalence_is_the_interval_inside_the_tolerance() {
    let c = vs_best("r", -0.01, -0.03, 0.02, 0.5);
    assert!(equivalent(&c, 0.03) && equivalent(&c, 0.05));
    assert!(!equivalent(&c, 0.025) && !equivalent(&c, -1.0) && !equivalent(&c, f64::NAN));
}
