//! Sweep curves (control value -> SR, S_match), S_match buckets, saturation.

use serde::{Deserialize, Serialize};
use vlnbound_plugin_host::Quantity;

use super::ArmSummary;
use super::controls::curve_key;
use super::stats::{LinearFit, Rate, linear_fit};
use crate::config::Role;
use crate::run::ResultRecord;

/// One arm on a curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Arm name.
    pub arm: String,
    /// Control value.
    pub x: f64,
    /// Success rate with interval.
    pub sr: Rate,
    /// Mean S_match.
    pub s_match: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Oracle success rate.
    pub osr: Rate,
}

/// The arms of one base name over one control variable, sorted by the control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Arm base name.
    pub base: String,
    /// `retention` or `target_iou`.
    pub control: String,
    /// Bound (simulated) or real perception.
    pub role: Role,
    /// The planner of its arms (one file arm, so one planner); empty in summaries written
    /// before it was recorded.
    #[serde(default)]
    pub planner: String,
    /// Points sorted by `x`.
    pub points: Vec<CurvePoint>,
    /// Least-squares line of S_match on the control over arm means.
    pub smatch_fit_means: Option<LinearFit>,
    /// The same over every episode run.
    pub smatch_fit_episodes: Option<LinearFit>,
    /// Smallest control value whose SR interval overlaps the best point's interval (a
    /// descriptive reading only: the report's verdict is the paired test's,
    /// [`super::verdicts`]).
    pub saturation: Option<f64>,
}

/// One S_match bucket `[lo, hi)` (the last one closed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bucket {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Success rate of the episodes in the bucket.
    pub sr: Rate,
    /// Mean S_match of the episodes in the bucket.
    pub mean_s_match: f64,
}

/// The S_match buckets of the bound retention arms of one planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerBuckets {
    /// The planner's label.
    pub planner: String,
    /// Its buckets, with the edges of [`super::Analysis::smatch_buckets`].
    pub buckets: Vec<Bucket>,
}

/// Whether the arm is controlled by `control` (a curve key) alone (not a stacked arm).
pub(super) fn is_pure(a: &ArmSummary, control: &str) -> bool {
    a.controls.contains_key(control) && a.controls.len() == 1
}

/// Whether the arm goes on a curve over `control` of its own: controlled by it alone, with at
/// least one run that did not fail (an arm that failed everywhere has no SR to draw).
fn on_curve(a: &ArmSummary, control: &str) -> bool {
    is_pure(a, control) && a.has_results() && a.role != Role::Floor
}

/// One curve over `quantity` per base name whose arms all carry that control alone, at distinct
/// values: a base whose arms share a control value vary something else (a sweep of false
/// positives at a fixed retention), and go to the sweeps ([`super::sweeps`]) instead.
pub(super) fn curves(arms: &[ArmSummary], quantity: Quantity) -> Vec<Curve> {
    let control = curve_key(quantity);
    let mut bases: Vec<&str> = Vec::new();
    for a in arms {
        if on_curve(a, control) && !bases.contains(&a.base.as_str()) {
            bases.push(&a.base);
        }
    }
    bases.retain(|base| {
        let mut xs: Vec<f64> =
            arms.iter().filter(|a| a.base == *base && on_curve(a, control)).map(|a| a.controls[control]).collect();
        let n = xs.len();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        xs.len() == n
    });
    bases
        .into_iter()
        .map(|base| {
            let members: Vec<&ArmSummary> = arms.iter().filter(|a| a.base == base && on_curve(a, control)).collect();
            let mut points: Vec<CurvePoint> = members
                .iter()
                .map(|a| CurvePoint {
                    arm: a.name.clone(),
                    x: a.controls[control],
                    sr: a.sr,
                    s_match: a.s_match,
                    spl: a.summary.spl,
                    osr: a.osr,
                })
                .collect();
            points.sort_by(|p, q| p.x.total_cmp(&q.x));
            let means: Vec<(f64, f64)> = points.iter().map(|p| (p.x, p.s_match)).collect();
            Curve {
                base: base.to_string(),
                control: control.to_string(),
                role: members[0].role,
                planner: members[0].planner_label.clone(),
                smatch_fit_means: linear_fit(&means),
                smatch_fit_episodes: None,
                saturation: saturation(&points),
                points,
            }
        })
        .collect()
}

/// One curve over `quantity` per base name of the real arms that are not on a curve of that
/// quantity of their own but were measured: each arm at its measured proxy (the `measured`
/// table, else the in-loop audit's retention or IoU), as the paper places its ESAM variants.
/// No fits.
pub(super) fn measured(arms: &[ArmSummary], quantity: Quantity) -> Vec<Curve> {
    let control = curve_key(quantity);
    let mut bases: Vec<&str> = Vec::new();
    for a in arms {
        let placed = a.perception.is_some() || a.controls.contains_key(control);
        if a.role == Role::Real
            && !is_pure(a, control)
            && a.has_results()
            && placed
            && !bases.contains(&a.base.as_str())
        {
            bases.push(&a.base);
        }
    }
    bases
        .into_iter()
        .map(|base| {
            let mut points: Vec<CurvePoint> = arms
                .iter()
                .filter(|a| a.base == base && a.role == Role::Real && !is_pure(a, control) && a.has_results())
                .filter_map(|a| {
                    // An explicit `measured` proxy wins over the in-loop audit: the retention of
                    // the navigation vocabulary, and the IoU of the matched boxes (misses are
                    // the retention axis's business, not the drift axis's).
                    let audit = a.perception.as_ref().map(|m| match quantity {
                        Quantity::Retention => m.retention,
                        Quantity::Iou => m.matched_iou,
                    });
                    let x = a.controls.get(control).copied().or(audit)?;
                    Some(CurvePoint {
                        arm: a.name.clone(),
                        x,
                        sr: a.sr,
                        s_match: a.s_match,
                        spl: a.summary.spl,
                        osr: a.osr,
                    })
                })
                .collect();
            points.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.arm.cmp(&q.arm)));
            let planner = arms.iter().find(|a| a.base == base).map(|a| a.planner_label.clone()).unwrap_or_default();
            Curve {
                base: base.to_string(),
                control: control.to_string(),
                role: Role::Real,
                planner,
                smatch_fit_means: None,
                smatch_fit_episodes: None,
                saturation: None,
                points,
            }
        })
        .collect()
}

/// Adds the per-episode S_match fit to each curve.
pub(super) fn fit_episodes(curves: &mut [Curve], records: &[&ResultRecord]) {
    for c in curves {
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .flat_map(|p| {
                records
                    .iter()
                    .filter(move |r| r.arm == p.arm && !r.failed() && r.scores.scored)
                    .map(move |r| (p.x, r.scores.s_match))
            })
            .collect();
        c.smatch_fit_episodes = linear_fit(&pts);
    }
}

fn saturation(points: &[CurvePoint]) -> Option<f64> {
    let best = points.iter().max_by(|a, b| a.sr.value.total_cmp(&b.sr.value))?;
    points.iter().find(|p| p.sr.overlaps(&best.sr)).map(|p| p.x)
}

/// SR per S_match bucket; `edges` are strictly increasing.
pub(super) fn buckets(records: &[&ResultRecord], edges: &[f64]) -> Vec<Bucket> {
    let last = edges.len() - 1;
    (0..last)
        .map(|b| {
            let (lo, hi) = (edges[b], edges[b + 1]);
            let inside: Vec<&&ResultRecord> = records
                .iter()
                .filter(|r| {
                    let s = r.scores.s_match;
                    s >= lo && (s < hi || (b + 1 == last && s <= hi))
                })
                .collect();
            let k = inside.iter().filter(|r| r.metrics.success).count();
            Bucket {
                lo,
                hi,
                sr: Rate::new(k, inside.len()),
                mean_s_match: super::stats::mean(inside.iter().map(|r| r.scores.s_match)),
            }
        })
        .collect()
}
