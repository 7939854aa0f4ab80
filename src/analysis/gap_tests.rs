//! The explained gap and the sweeps on crafted results with hand-computed answers.

use std::path::Path;

use vlnbound_agent::episode::audit::PerceptionAudit;
use vlnbound_plugin_host::{Control, Quantity};

use super::Factor;
use crate::analysis::tests::record;
use crate::analysis::{Analysis, Declarations, analyse_with};
use crate::config::{self, Experiment};
use crate::run::ResultRecord;

const TOML: &str = r#"
[experiment]
name = "t"
seeds = [0]
[dataset]
kind = "synthetic"
houses = 1
[[arms]]
name = "grid"
[[arms.perception]]
plugin = "ideal-masking"
sweep = { retention = [0.5, 1.0] }
[[arms.perception]]
plugin = "ideal-false-positives"
sweep = { mean_per_viewpoint = [0.0, 2.0] }
[[arms]]
name = "vocab"
vocabulary = { plugin = "vocab-mapper", sweep = { core_k = [5, 100] } }
[[arms.perception]]
plugin = "ideal-masking"
params = { retention = 1.0 }
[[arms]]
name = "same"
role = "real"
[[arms.perception]]
plugin = "d"
[[arms]]
name = "between"
role = "real"
[[arms.perception]]
plugin = "d"
[[arms]]
name = "outside"
role = "real"
[[arms.perception]]
plugin = "d"
"#;

/// 20 episodes of 3 time nodes and 10 ideal objects each.
const EPISODES: usize = 20;

/// Successes of a grid cell out of 20.
fn wins(retention: f64, fp: f64) -> usize {
    match (retention == 1.0, fp == 0.0) {
        (false, true) => 10,
        (true, true) => 16,
        (false, false) => 6,
        (true, false) => 8,
    }
}

/// The records of an arm whose perception keeps `retention` of 10 objects exactly and adds
/// `fp` unmatched detections per time node.
fn arm(name: &str, retention: f64, fp: f64, k: usize) -> Vec<ResultRecord> {
    (0..EPISODES)
        .map(|i| {
            let mut r = record(name, i, "s", i < k, retention);
            let matched = (10.0 * retention).round() as u32 * 3;
            r.perception = Some(PerceptionAudit {
                ideal: 30,
                detections: matched + (3.0 * fp).round() as u32,
                matched_25: matched,
                iou_sum: f64::from(matched),
                aspect_log_sum: 0.0,
                unmapped: Default::default(),
            });
            r
        })
        .collect()
}

fn analysis() -> (Experiment, Analysis) {
    let exp = config::parse(Path::new("t.toml"), TOML).unwrap();
    let mut recs = Vec::new();
    for a in exp.arms.iter().filter(|a| a.base == "grid") {
        let (r, m) = (a.swept["retention"].as_f64().unwrap(), a.swept["mean_per_viewpoint"].as_f64().unwrap());
        recs.extend(arm(&a.name, r, m, wins(r, m)));
    }
    for a in exp.arms.iter().filter(|a| a.base == "vocab") {
        let k = if a.swept["core_k"].as_f64() == Some(5.0) { 4 } else { 12 };
        recs.extend((0..EPISODES).map(|i| record(&a.name, i, "s", i < k, 1.0)));
    }
    recs.extend(arm("same", 1.0, 2.0, 8));
    recs.extend(arm("between", 0.7, 1.0, 9));
    recs.extend(arm("outside", 0.3, 0.0, 3));
    let mut d = Declarations::new();
    d.insert("ideal-masking", Control { param: "retention".into(), quantity: Quantity::Retention });
    let refs: Vec<&ResultRecord> = recs.iter().collect();
    let a = analyse_with(&exp, &d, &refs, EPISODES, "h");
    (exp, a)
}

#[test]
fn two_swept_keys_give_a_grid_along_the_control_and_one_key_a_curve() {
    let (_, a) = analysis();
    // The grid shares retention values across its arms: no retention curve of its own.
    assert!(a.retention.iter().all(|c| c.base != "grid"), "{:?}", a.retention);
    let g = a.grids.iter().find(|g| g.base == "grid").expect("a grid");
    assert_eq!((g.x_key.as_str(), g.y_key.as_str()), ("retention", "mean_per_viewpoint"));
    assert_eq!((g.xs.clone(), g.ys.clone()), (vec![0.5, 1.0], vec![0.0, 2.0]));
    assert_eq!(g.cells.len(), 4);
    assert_eq!(g.cell(1.0, 2.0).unwrap().sr.k, 8);
    assert_eq!(g.cell(0.5, 0.0).unwrap().sr.k, 10);
    let c = a.sweeps.iter().find(|c| c.base == "vocab").expect("SR vs core_k");
    assert_eq!(c.key, "core_k");
    assert_eq!(c.points.iter().map(|p| (p.x, p.sr.k)).collect::<Vec<_>>(), vec![(5.0, 4), (100.0, 12)]);
    assert!(a.sweeps.iter().all(|c| c.base != "grid"));
}

#[test]
fn real_arms_are_placed_at_their_measured_values() {
    let (_, a) = analysis();
    let gap = a.gap.as_ref().expect("an explained gap");
    assert_eq!((gap.grid_base.as_str(), gap.cells), ("grid", 4));
    let factors: Vec<(&str, Factor)> = gap.axes.iter().map(|x| (x.key.as_str(), x.factor)).collect();
    assert_eq!(factors, vec![("mean_per_viewpoint", Factor::FalsePositives), ("retention", Factor::Retention)]);
    assert_eq!(gap.axes[0].measured, vec![0.0, 2.0]);
    assert!(gap.unmodelled.iter().any(|u| u.0 == Factor::Iou && u.1 == 1.0 && u.2 == 1.0));
    let row = |n: &str| gap.rows.iter().find(|r| r.arm == n).unwrap();
    // An arm that measures as a grid point is predicted at that point's SR, within its interval.
    let same = row("same");
    assert!((same.predicted.value - 0.4).abs() < 1e-9, "{same:?}");
    assert!(same.predicted.lo < 0.4 && same.predicted.hi > 0.4 && same.explained() && same.clamped.is_empty());
    // Between the points: bilinear. Retention 0.7 is 0.4 of the way from 0.5 to 1.0, FP 1 halfway.
    let between = row("between");
    let at = |r: f64, m: f64| wins(r, m) as f64 / EPISODES as f64;
    let expect = 0.5 * (0.6 * at(0.5, 0.0) + 0.4 * at(1.0, 0.0)) + 0.5 * (0.6 * at(0.5, 2.0) + 0.4 * at(1.0, 2.0));
    assert!((between.predicted.value - expect).abs() < 1e-6, "{between:?} vs {expect}");
    assert!((between.position[1] - 0.7).abs() < 1e-6 && (between.position[0] - 1.0).abs() < 1e-6);
    // Below the grid's retention: clamped to its edge, not extrapolated.
    let outside = row("outside");
    assert_eq!(outside.clamped, vec![Factor::Retention]);
    assert!((outside.predicted.value - at(0.5, 0.0)).abs() < 1e-9, "{outside:?}");
    assert!(!outside.explained(), "3/20 measured vs 10/20 predicted: {outside:?}");
}
