//! The report's verdicts, each resting on paired tests of arms on identical episodes
//! ([`super::paired`]): every pair of arms compared (exact McNemar on success, a paired
//! bootstrap interval of the SR difference), the saturation of each bound curve, where each
//! detector lies against each bound at its audited placement, and the language-only floor.
//!
//! Why paired: every arm runs on the same episodes, so their outcomes are correlated and
//! overlapping Wilson intervals say nothing about a difference (they confuse low power with
//! saturation). A verdict of "no difference" always comes with the episodes a difference of
//! the tolerance would need.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::paired::{self, PairedComparison, PairedOutcomes, Saturation};
use super::{ArmSummary, Curve};
use crate::config::{Experiment, Role};
use crate::run::ResultRecord;

/// The paired comparisons of a run and the verdicts resting on them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PairedAnalysis {
    /// Significance level of every test.
    pub alpha: f64,
    /// Equivalence tolerance of the saturation verdict, as a rate.
    pub tolerance: f64,
    /// Every pair of arms with results on shared episodes, in arm order (`a` before `b`).
    pub pairs: Vec<PairedComparison>,
    /// The saturation verdict of each bound curve.
    pub saturation: Vec<SaturationVerdict>,
    /// Each real arm against each bound curve of its planner, at its placement.
    pub detectors: Vec<DetectorVerdict>,
    /// Each floor arm against the ends of each bound curve.
    pub floors: Vec<FloorVerdict>,
}

/// Whether a bound curve saturates, from the paired tests of its points against its best.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaturationVerdict {
    /// The curve's arm base.
    pub base: String,
    /// Its control (`retention`, `target_iou`).
    pub control: String,
    /// Its planner.
    pub planner: String,
    /// The arm with the highest SR.
    pub best_arm: String,
    /// Its control value.
    pub best_x: f64,
    /// The verdict.
    pub verdict: Saturation,
}

/// Where one real arm lies against one bound curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectorVerdict {
    /// The real arm.
    pub arm: String,
    /// The bound curve's base.
    pub bound: String,
    /// The control (`retention`, `target_iou`).
    pub control: String,
    /// The arm's placement on that axis (audited, unless `measured` overrides it).
    pub x: f64,
    /// The bound's points the arm is compared with: the one at `x`, or the two around it (the
    /// nearest end outside the swept range), each as (detector vs bound point).
    pub neighbours: Vec<PairedComparison>,
    /// The reading.
    pub relation: Relation,
}

/// A real arm's SR against the bound at its placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// Significantly below every neighbour.
    Below,
    /// Significantly above every neighbour.
    Above,
    /// Significantly above the lower neighbour and below the upper one: on the bound, between
    /// its swept values.
    Between,
    /// Not significantly different from at least one neighbour.
    NotDistinguished,
}

/// A floor arm against a bound curve's ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorVerdict {
    /// The floor arm.
    pub arm: String,
    /// The bound curve's base.
    pub bound: String,
    /// The curve's control.
    pub control: String,
    /// Floor vs the curve's lowest control value (no perception, for retention).
    pub at_min: PairedComparison,
    /// Floor vs the curve's highest control value (perfect perception).
    pub at_max: PairedComparison,
}

/// Per-arm success vectors aligned on the episode runs every arm shares.
struct Outcomes<'a> {
    by_arm: BTreeMap<&'a str, Vec<bool>>,
}

impl<'a> Outcomes<'a> {
    /// Success per (seed, instruction) for each arm, kept only on the runs all analysed arms
    /// have (a resumed or partial run may lack some), in canonical key order.
    fn of(arms: &[&'a ArmSummary], records: &[&'a ResultRecord]) -> Self {
        let mut runs: BTreeMap<&str, BTreeMap<(u64, &str), bool>> = BTreeMap::new();
        for r in records {
            if arms.iter().any(|a| a.name == r.arm) {
                runs.entry(r.arm.as_str()).or_default().insert((r.seed, r.instr_id.as_str()), r.metrics.success);
            }
        }
        let shared: Vec<(u64, &str)> = match runs.values().next() {
            Some(first) => first.keys().filter(|k| runs.values().all(|m| m.contains_key(*k))).copied().collect(),
            None => Vec::new(),
        };
        let by_arm = runs
            .iter()
            .map(|(arm, m)| (*arm, shared.iter().map(|k| m.get(k).copied().unwrap_or(false)).collect()))
            .collect();
        Self { by_arm }
    }

    fn compare(&self, a: &str, b: &str) -> Option<PairedComparison> {
        let (xa, xb) = (self.by_arm.get(a)?, self.by_arm.get(b)?);
        Some(PairedOutcomes::from_aligned(xa, xb)?.compare(a, b))
    }
}

/// The paired analysis of `records` (any order) of `exp`, over its arm summaries and curves.
pub fn analyse(
    exp: &Experiment,
    arms: &[ArmSummary],
    retention: &[Curve],
    drift: &[Curve],
    records: &[&ResultRecord],
) -> PairedAnalysis {
    let settings = exp.paired;
    let with_results: Vec<&ArmSummary> = arms.iter().filter(|a| a.has_results()).collect();
    let outcomes = Outcomes::of(&with_results, records);
    let mut pairs = Vec::new();
    for (i, a) in with_results.iter().enumerate() {
        for b in &with_results[i + 1..] {
            pairs.extend(outcomes.compare(&a.name, &b.name));
        }
    }
    let curves: Vec<&Curve> = retention.iter().chain(drift).collect();
    let bounds: Vec<&&Curve> = curves.iter().filter(|c| c.role == Role::Bound && !c.points.is_empty()).collect();
    let mut saturation = Vec::new();
    for c in &bounds {
        let Some(best) = c.points.iter().max_by(|p, q| p.sr.value.total_cmp(&q.sr.value).then(q.x.total_cmp(&p.x)))
        else {
            continue;
        };
        let points: Vec<(f64, PairedComparison)> =
            c.points.iter().filter_map(|p| Some((p.x, outcomes.compare(&p.arm, &best.arm)?))).collect();
        saturation.push(SaturationVerdict {
            base: c.base.clone(),
            control: c.control.clone(),
            planner: c.planner.clone(),
            best_arm: best.arm.clone(),
            best_x: best.x,
            verdict: paired::saturation(&points, settings.alpha, settings.tolerance),
        });
    }
    let mut detectors = Vec::new();
    for real in curves.iter().filter(|c| c.role == Role::Real) {
        for p in &real.points {
            let planner = arms.iter().find(|a| a.name == p.arm).map_or("", |a| a.planner_label.as_str());
            for c in bounds.iter().filter(|c| c.control == real.control && c.planner == planner) {
                let neighbours: Vec<PairedComparison> =
                    neighbours(c, p.x).into_iter().filter_map(|arm| outcomes.compare(&p.arm, arm)).collect();
                if neighbours.is_empty() {
                    continue;
                }
                let significant = |q: &PairedComparison| q.p_mcnemar < settings.alpha;
                let relation = if neighbours.iter().all(|q| significant(q) && q.diff < 0.0) {
                    Relation::Below
                } else if neighbours.iter().all(|q| significant(q) && q.diff > 0.0) {
                    Relation::Above
                } else if let [lower, upper] = neighbours.as_slice()
                    && significant(lower)
                    && lower.diff > 0.0
                    && significant(upper)
                    && upper.diff < 0.0
                {
                    Relation::Between
                } else {
                    Relation::NotDistinguished
                };
                detectors.push(DetectorVerdict {
                    arm: p.arm.clone(),
                    bound: c.base.clone(),
                    control: c.control.clone(),
                    x: p.x,
                    neighbours,
                    relation,
                });
            }
        }
    }
    let mut floors = Vec::new();
    for f in with_results.iter().filter(|a| a.role == Role::Floor) {
        for c in &bounds {
            let (Some(lo), Some(hi)) = (c.points.first(), c.points.last()) else { continue };
            let (Some(at_min), Some(at_max)) = (outcomes.compare(&f.name, &lo.arm), outcomes.compare(&f.name, &hi.arm))
            else {
                continue;
            };
            floors.push(FloorVerdict {
                arm: f.name.clone(),
                bound: c.base.clone(),
                control: c.control.clone(),
                at_min,
                at_max,
            });
        }
    }
    PairedAnalysis { alpha: settings.alpha, tolerance: settings.tolerance, pairs, saturation, detectors, floors }
}

/// The arms of curve `c` to compare a placement `x` with: the point at `x` (within 1e-9), else
/// the two around it, else the nearest end.
fn neighbours(c: &Curve, x: f64) -> Vec<&str> {
    if let Some(p) = c.points.iter().find(|p| (p.x - x).abs() < 1e-9) {
        return vec![&p.arm];
    }
    let below = c.points.iter().rev().find(|p| p.x < x);
    let above = c.points.iter().find(|p| p.x > x);
    [below, above].into_iter().flatten().map(|p| p.arm.as_str()).collect()
}
