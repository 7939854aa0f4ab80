//! Analyses on crafted results with hand-computed answers.

use std::path::Path;

use vlnbound_agent::EpisodeOutcome;
use vlnbound_agent::episode::{ModuleRole, StopBy};
use vlnbound_core::metrics::EpisodeMetrics;
use vlnbound_core::modules::PlanUsage;
use vlnbound_core::{MatchScores, ModuleError, TrajectoryPoint};

use super::*;
use crate::config;

const TOML: &str = r#"
[experiment]
name = "t"
seeds = [0]
[dataset]
kind = "synthetic"
houses = 1
[[arms]]
name = "mask"
[[arms.perception]]
plugin = "ideal-masking"
sweep = { retention = [0.0, 0.5, 1.0] }
[[arms]]
name = "esam"
role = "real"
measured = { retention = 0.4 }
[[arms.perception]]
plugin = "esam-replay"
"#;

pub(super) fn record(arm: &str, i: usize, scan: &str, success: bool, s_match: f64) -> ResultRecord {
    let d = if success { 1.0 } else { 5.0 };
    ResultRecord {
        arm: arm.into(),
        seed: 0,
        instr_id: format!("{i}_0"),
        scan: scan.into(),
        outcome: EpisodeOutcome::Stopped(StopBy::Planner),
        failure: None,
        trajectory: vec![TrajectoryPoint::at("a")],
        metrics: EpisodeMetrics {
            nav_error_m: d,
            oracle_error_m: d,
            success,
            oracle_success: success,
            trajectory_length_m: 4.0,
            shortest_path_m: 4.0,
            reference_length_m: 4.0,
            spl: if success { 1.0 } else { 0.0 },
            spl_ref: if success { 1.0 } else { 0.0 },
            ndtw: 0.5,
            sdtw: 0.0,
            cls: 0.5,
            steps: 2,
        },
        scores: MatchScores { s_obj: s_match, s_edge: s_match, s_match, scored: true, empty_time_nodes: 0 },
        time_nodes: 3,
        detections: 0,
        ideal_objects: 0,
        planner_calls: 1,
        usage: PlanUsage::default(),
        fallbacks: 0,
        perception: None,
    }
}

/// What the plugins of [`TOML`] declare in their manifests (the analyses read it from the
/// loaded plugins; these tests need no library).
fn declared() -> Declarations {
    use vlnbound_plugin_host::{Control, Quantity};
    let mut d = Declarations::new();
    d.insert("ideal-masking", Control { param: "retention".into(), quantity: Quantity::Retention });
    d.insert("ideal-drift", Control { param: "target_iou".into(), quantity: Quantity::Iou });
    d
}

/// 10 episodes per arm: mask[0.0] succeeds on 0, mask[0.5] on 6, mask[1.0] on 7, esam on 5.
fn records() -> Vec<ResultRecord> {
    let mut out = Vec::new();
    for (arm, wins, sm) in [
        ("mask[retention=0.0]", 0, 0.0),
        ("mask[retention=0.5]", 6, 0.5),
        ("mask[retention=1.0]", 7, 1.0),
        ("esam", 5, 0.45),
    ] {
        for i in 0..10 {
            out.push(record(arm, i, if i < 5 { "s1" } else { "s2" }, i < wins, sm));
        }
    }
    out
}

#[test]
fn arm_rates_curves_and_saturation() {
    let exp = config::parse(Path::new("t.toml"), TOML).unwrap();
    let recs = records();
    let refs: Vec<&ResultRecord> = recs.iter().collect();
    let a = analyse_with(&exp, &declared(), &refs, 10, "h");
    assert_eq!(a.arms.len(), 4);
    let half = &a.arms[1];
    assert_eq!((half.sr.k, half.sr.n), (6, 10));
    assert!((half.summary.sr - 0.6).abs() < 1e-12);
    assert_eq!(half.by_scene["s1"].sr.k, 5);
    assert_eq!(half.by_scene["s2"].sr.k, 1);
    assert!((half.planner.calls_per_step - 1.0 / 3.0).abs() < 1e-12);
    // Two retention curves: the bound sweep and the real arm as a one-point curve.
    assert_eq!(a.retention.len(), 2);
    let bound = &a.retention[0];
    assert_eq!(bound.role, Role::Bound);
    assert_eq!(bound.points.iter().map(|p| p.x).collect::<Vec<_>>(), vec![0.0, 0.5, 1.0]);
    let fit = bound.smatch_fit_means.unwrap();
    assert!((fit.slope - 1.0).abs() < 1e-12 && (fit.r2 - 1.0).abs() < 1e-12);
    // Best is 7/10; 6/10 overlaps it, 0/10 does not: saturation at 0.5.
    assert_eq!(bound.saturation, Some(0.5));
    assert_eq!(a.retention[1].points[0].x, 0.4);
    assert!(a.drift.is_empty());
}

#[test]
fn smatch_buckets_pool_bound_arms_only() {
    let exp = config::parse(Path::new("t.toml"), TOML).unwrap();
    let recs = records();
    let refs: Vec<&ResultRecord> = recs.iter().collect();
    let a = analyse_with(&exp, &declared(), &refs, 10, "h");
    let b = &a.smatch_buckets;
    assert_eq!(b.len(), 5);
    // [0, 0.2): mask 0.0 (0 of 10); [0.4, 0.6): mask 0.5 (6 of 10), esam excluded;
    // [0.8, 1.0]: mask 1.0 (7 of 10), closed at 1.
    assert_eq!((b[0].sr.k, b[0].sr.n), (0, 10));
    assert_eq!((b[2].sr.k, b[2].sr.n), (6, 10));
    assert_eq!((b[4].sr.k, b[4].sr.n), (7, 10));
    assert_eq!(b[1].sr.n + b[3].sr.n, 0);
}

#[test]
fn measured_perception_pools_counts_and_places_undeclared_real_arms() {
    use vlnbound_agent::episode::audit::PerceptionAudit;
    let exp = config::parse(
        Path::new("t.toml"),
        &format!("{TOML}[[arms]]\nname = \"det\"\nrole = \"real\"\n[[arms.perception]]\nplugin = \"nearest-k\"\n"),
    )
    .unwrap();
    let mut recs = records();
    // Two runs of `det`: 3 of 10 and 5 of 10 ideal objects matched, 12 detections in all,
    // IoU sums 2.5 and 4.5; a third run failed and is left out.
    for (i, (matched, dets, iou_sum), failed) in [((3, 5, 2.5), false), ((5, 7, 4.5), false), ((9, 9, 9.0), true)]
        .into_iter()
        .enumerate()
        .map(|(i, (a, f))| (i, a, f))
    {
        let mut r = record("det", i, "s1", i == 0, 0.3);
        r.perception =
            Some(PerceptionAudit { ideal: 10, detections: dets, matched_25: matched, iou_sum, ..Default::default() });
        if failed {
            r.outcome = EpisodeOutcome::Failed { role: ModuleRole::Perception, error: ModuleError::failed("test") };
        }
        recs.push(r);
    }
    let refs: Vec<&ResultRecord> = recs.iter().collect();
    let a = analyse_with(&exp, &declared(), &refs, 10, "h");
    let m = a.arms.iter().find(|x| x.name == "det").unwrap().perception.clone().unwrap();
    assert_eq!((m.ideal, m.detections), (20, 12));
    assert!(
        (m.retention - 8.0 / 20.0).abs() < 1e-12
            && (m.precision - 8.0 / 12.0).abs() < 1e-12
            && (m.iou - 7.0 / 20.0).abs() < 1e-12,
        "{m:?}"
    );
    // Placed at its audited values on both axes (retention; the matched boxes' IoU, misses
    // being the retention axis's); the declared `esam` keeps its own curve.
    let on = |curves: &[Curve]| curves.iter().find(|c| c.base == "det").map(|c| (c.role, c.points[0].x));
    assert_eq!(on(&a.retention), Some((Role::Real, 0.4)));
    assert_eq!(on(&a.drift), Some((Role::Real, 7.0 / 8.0)));
    assert_eq!(a.retention.iter().find(|c| c.base == "esam").unwrap().points[0].x, 0.4);
    // Arms without an audit have none.
    assert!(a.arms[0].perception.is_none());
}
