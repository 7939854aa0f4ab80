//! The paper's four panels, from a run's analyses:
//! (a) SR vs rho_ret, (b) S_match vs rho_ret, (c) SR vs S_match buckets, (d) SR vs phi_iou.
//!
//! Bounds (simulated perception) are lines with 95% bands, one per curve. Every real arm is
//! its own series: its own colour, legend entry and number, written beside its marker in every
//! figure, so two detectors never share an entry; markers that would cover each other are
//! moved apart sideways (the note under the title says so). A real arm sits at its audited
//! placement (retention of the navigation vocabulary; matched-box IoU), its model card's proxy
//! (AP@25; instance IoU) an open marker joined to it. The language-only floor is a dashed grey
//! line. With replicate worlds each bound point carries the range of its per-world SR (thin
//! bars) beside the pooled curve and its band. SR axes start at 0; legends name each bound's planner mode and miss order; S_match
//! buckets print their `n`.

use plotters::style::RGBColor;

use super::chart::{BOUND, Chart, Pt, REAL, Series, Style, fit_range};
use crate::analysis::stats::Rate;
use crate::analysis::{Analysis, ArmSummary, Bucket, Curve};
use crate::config::Role;

/// Bound curves, one colour each (blues and greens, apart from the real arms' colours).
const BOUND_COLORS: [RGBColor; 4] = [BOUND, RGBColor(0, 140, 130), RGBColor(70, 70, 200), RGBColor(60, 130, 40)];

/// Real arms, one colour each.
const REAL_COLORS: [RGBColor; 7] = [
    REAL,
    RGBColor(230, 110, 0),
    RGBColor(200, 30, 60),
    RGBColor(150, 100, 40),
    RGBColor(220, 80, 180),
    RGBColor(90, 90, 90),
    RGBColor(170, 160, 0),
];

/// The smallest SR axis span, percentage points.
const MIN_SR_SPAN: f64 = 10.0;

/// The x axis of every panel: the control or S_match in [0, 1], with room for a marker at
/// either end.
const X_RANGE: (f64, f64) = (-0.02, 1.02);

fn pct(r: &Rate) -> Pt {
    Pt { x: 0.0, y: 100.0 * r.value, lo: 100.0 * r.lo, hi: 100.0 * r.hi }
}

/// How the figures name and colour things: real arms by number, bounds by planner mode and
/// miss order, planners when several.
struct Labels<'a> {
    real: Vec<&'a str>,
    several_planners: bool,
    arms: &'a [ArmSummary],
    analysis: &'a Analysis,
}

/// The colour of the language-only floor (a neutral grey, apart from bounds and detectors).
const FLOOR: RGBColor = RGBColor(90, 90, 90);

/// The mode of the planner labelled `planner` in `a`, as a legend says it (`landmark
/// grounded`): the recorded mode of an arm running it; from the label for summaries written
/// before modes were recorded.
pub(super) fn planner_mode(a: &Analysis, planner: &str) -> String {
    if let Some(x) = a.arms.iter().find(|x| x.planner_label == planner && !x.planner_mode.is_empty()) {
        return x.planner_mode.clone();
    }
    let name = planner.split_whitespace().next().unwrap_or(planner);
    if planner.contains("\"grounded\":true") { format!("{name} grounded") } else { name.to_string() }
}

impl<'a> Labels<'a> {
    fn new(a: &'a Analysis) -> Self {
        let real = a.arms.iter().filter(|x| x.role == Role::Real && x.has_results()).map(|x| x.name.as_str()).collect();
        Self { real, several_planners: a.planner_labels().len() > 1, arms: &a.arms, analysis: a }
    }

    fn arm(&self, name: &str) -> Option<&'a ArmSummary> {
        self.arms.iter().find(|x| x.name == name)
    }

    fn planner_suffix(&self, planner: &str) -> String {
        if self.several_planners { format!(", {}", planner_mode(self.analysis, planner)) } else { String::new() }
    }

    /// The legend text of a bound curve: its base, planner mode and (masking) miss order.
    fn bound_label(&self, c: &Curve) -> String {
        let order = c
            .points
            .first()
            .and_then(|p| self.arm(&p.arm))
            .and_then(|a| a.miss_order.as_deref())
            .map(|o| format!(", {o} order"))
            .unwrap_or_default();
        format!("{}: bound, {}{order}", c.base, planner_mode(self.analysis, &c.planner))
    }

    /// The series of one real arm at `point`.
    fn real_arm(&self, arm: &str, point: Pt) -> Series {
        let k = self.real.iter().position(|r| *r == arm).unwrap_or(self.real.len());
        let planner = self.arm(arm).map_or("", |a| a.planner_label.as_str());
        Series {
            label: format!("{arm} (detector{})", self.planner_suffix(planner)),
            style: Style::Points,
            color: REAL_COLORS[k % REAL_COLORS.len()],
            points: vec![point],
            tag: Some(format!("{}", k + 1)),
            point_labels: Vec::new(),
        }
    }

    /// One series per bound curve, one per point of a real curve; a real arm with a model
    /// card proxy for `control` also gets an open marker there, joined to its placement.
    fn curves(&self, curves: &[Curve], sr_axis: bool, y: impl Fn(&crate::analysis::CurvePoint) -> Pt) -> Vec<Series> {
        let mut out = Vec::new();
        let mut bound = 0usize;
        let mut cards = Vec::new();
        for c in curves {
            match c.role {
                Role::Bound => {
                    let color = BOUND_COLORS[bound % BOUND_COLORS.len()];
                    let points: Vec<Pt> = c.points.iter().map(|p| Pt { x: p.x, ..y(p) }).collect();
                    let ranges = if sr_axis { self.world_ranges(c, &points) } else { Vec::new() };
                    out.push(Series {
                        label: self.bound_label(c),
                        style: Style::Line,
                        color,
                        points,
                        tag: None,
                        point_labels: Vec::new(),
                    });
                    if !ranges.is_empty() {
                        out.push(Series {
                            label: format!("{}: range over the worlds", c.base),
                            style: Style::Range,
                            color,
                            points: ranges,
                            tag: None,
                            point_labels: Vec::new(),
                        });
                    }
                    bound += 1;
                }
                Role::Real | Role::Floor => {
                    for p in &c.points {
                        let placed = Pt { x: p.x, ..y(p) };
                        let series = self.real_arm(&p.arm, placed);
                        let card = self.arm(&p.arm).and_then(|a| a.card.get(&c.control)).copied();
                        if let Some(cx) = card {
                            let at = Pt { x: cx, y: placed.y, lo: placed.y, hi: placed.y };
                            let link = [at, Pt { lo: placed.y, hi: placed.y, ..placed }];
                            cards.push(Series {
                                label: String::new(),
                                style: Style::Link,
                                points: link.to_vec(),
                                tag: None,
                                ..series.clone()
                            });
                            cards.push(Series {
                                label: String::new(),
                                style: Style::Hollow,
                                points: vec![at],
                                tag: None,
                                ..series.clone()
                            });
                        }
                        out.push(series);
                    }
                }
            }
        }
        if !cards.is_empty() {
            let proxy =
                if curves.iter().any(|c| c.control == crate::analysis::DRIFT) { "instance box IoU" } else { "AP@25" };
            out.push(Series {
                label: format!(
                    "open circles: the model card's {proxy} (the paper's proxy), joined to the audited placement"
                ),
                style: Style::Hollow,
                color: FLOOR,
                points: Vec::new(),
                tag: None,
                point_labels: Vec::new(),
            });
            out.extend(cards);
        }
        out
    }

    /// The lowest and highest per-world SR of each point of a bound curve (pooled SR at `y`),
    /// empty for a run of one world.
    fn world_ranges(&self, c: &Curve, pooled: &[Pt]) -> Vec<Pt> {
        c.points
            .iter()
            .zip(pooled)
            .filter_map(|(p, at)| {
                let per: Vec<f64> =
                    self.arm(&p.arm)?.sr_by_world.values().filter(|r| r.n > 0).map(|r| 100.0 * r.value).collect();
                let lo = per.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = per.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (per.len() > 1).then_some(Pt { x: at.x, y: at.y, lo, hi })
            })
            .collect()
    }

    /// A dashed line across the panel per floor arm at its SR, with its interval in the label.
    fn floors(&self) -> Vec<Series> {
        self.arms
            .iter()
            .filter(|a| a.role == Role::Floor && a.has_results())
            .map(|a| {
                let y = 100.0 * a.sr.value;
                Series {
                    label: format!(
                        "{}: language-only floor, {} (SR {:.1} [{:.1}, {:.1}])",
                        a.name,
                        planner_mode(self.analysis, &a.planner_label),
                        y,
                        100.0 * a.sr.lo,
                        100.0 * a.sr.hi
                    ),
                    style: Style::Dashed,
                    color: FLOOR,
                    points: [X_RANGE.0, X_RANGE.1].map(|x| Pt { x, y, lo: y, hi: y }).to_vec(),
                    tag: None,
                    point_labels: Vec::new(),
                }
            })
            .collect()
    }
}

/// An SR axis from 0 over every point and interval end of `series`: differences are read
/// against the whole scale, not magnified by a zoomed axis.
fn sr_range(series: &[Series]) -> (f64, f64) {
    let values = series.iter().flat_map(|s| s.points.iter().flat_map(|p| [p.y, p.lo, p.hi]));
    let (_, hi) = fit_range(values.chain([0.0]), (0.0, 100.0), MIN_SR_SPAN);
    (0.0, hi)
}

/// Moves real-arm markers that would cover each other apart along x, symmetrically about
/// their value; returns whether any was moved.
fn dodge(series: &mut [Series], x_range: (f64, f64), y_range: (f64, f64)) -> bool {
    let (dx, dy) = (x_range.1 - x_range.0, y_range.1 - y_range.0);
    let close = |a: &Pt, b: &Pt| (a.x - b.x).abs() < 0.015 * dx && (a.y - b.y).abs() < 0.03 * dy;
    let singles: Vec<usize> =
        (0..series.len()).filter(|&i| series[i].style == Style::Points && series[i].points.len() == 1).collect();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &singles {
        let p = series[i].points[0];
        match groups.iter_mut().find(|g| close(&series[g[0]].points[0], &p)) {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let mut moved = false;
    for g in groups.iter().filter(|g| g.len() > 1) {
        let mid = (g.len() - 1) as f64 / 2.0;
        for (j, &i) in g.iter().enumerate() {
            series[i].points[0].x += (j as f64 - mid) * 0.025 * dx;
        }
        moved = true;
    }
    moved
}

/// A chart over x in [0, 1] whose SR axis fits its series, real markers dodged.
fn sr_chart(title: &str, x_label: &str, mut series: Vec<Series>) -> Chart {
    let y_range = sr_range(&series);
    let x_range = X_RANGE;
    let moved = dodge(&mut series, x_range, y_range);
    Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "SR (%)".into(),
        x_range,
        y_range,
        series,
        note: moved.then(|| "coinciding markers offset sideways".to_string()),
    }
}

fn bucket_points(buckets: &[Bucket]) -> Vec<Pt> {
    buckets.iter().filter(|b| b.sr.n > 0).map(|b| Pt { x: 0.5 * (b.lo + b.hi), ..pct(&b.sr) }).collect()
}

/// `n = ...` under each drawn bucket: a bucket's interval is only as wide as its count allows.
fn bucket_counts(buckets: &[Bucket]) -> Vec<String> {
    buckets.iter().filter(|b| b.sr.n > 0).map(|b| format!("n={}", b.sr.n)).collect()
}

/// The figures that the analyses have data for, with their file stems.
pub fn figures(a: &Analysis) -> Vec<(&'static str, Chart)> {
    let labels = Labels::new(a);
    let mut out = Vec::new();
    if !a.retention.is_empty() {
        let mut series = labels.floors();
        series.extend(labels.curves(&a.retention, true, |p| pct(&p.sr)));
        out.push(("fig_a_sr_vs_retention", sr_chart("(a) SR vs retention ratio", "retention ratio rho_ret", series)));
        let mut series = Vec::new();
        // Each fit in its curve's colour (bound curves are coloured in order), named by it.
        let bounds = a.retention.iter().filter(|c| c.role == Role::Bound);
        for (k, c) in bounds.enumerate() {
            if let Some(f) = c.smatch_fit_means {
                let (x0, x1) = (c.points[0].x, c.points[c.points.len() - 1].x);
                let line = [x0, x1].map(|x| Pt { x, y: f.slope * x + f.intercept, lo: 0.0, hi: 0.0 }).to_vec();
                series.push(Series {
                    label: format!("{} fit {:.2}x{:+.2} (R^2 {:.3})", c.base, f.slope, f.intercept, f.r2),
                    style: Style::Dashed,
                    color: BOUND_COLORS[k % BOUND_COLORS.len()],
                    points: line,
                    tag: None,
                    point_labels: Vec::new(),
                });
            }
        }
        series.extend(labels.curves(&a.retention, false, |p| Pt {
            x: p.x,
            y: p.s_match,
            lo: p.s_match,
            hi: p.s_match,
        }));
        let moved = dodge(&mut series, X_RANGE, (0.0, 1.05));
        let note = moved.then(|| "coinciding markers offset sideways".to_string());
        out.push((
            "fig_b_smatch_vs_retention",
            Chart {
                title: "(b) S_match vs retention ratio".into(),
                x_label: "retention ratio rho_ret".into(),
                y_label: "S_match".into(),
                x_range: X_RANGE,
                y_range: (0.0, 1.05),
                series,
                note,
            },
        ));
    }
    // With several planners, each planner's own buckets: a pooled line would mix them.
    let mut series: Vec<Series> = if a.smatch_buckets_by_planner.is_empty() {
        vec![Series {
            label: "retention arms, by S_match bucket (bound)".into(),
            style: Style::Line,
            color: BOUND,
            points: bucket_points(&a.smatch_buckets),
            tag: None,
            point_labels: bucket_counts(&a.smatch_buckets),
        }]
    } else {
        a.smatch_buckets_by_planner
            .iter()
            .enumerate()
            .map(|(k, g)| Series {
                label: format!("retention arms, planner {} (bound)", g.planner),
                style: Style::Line,
                color: BOUND_COLORS[k % BOUND_COLORS.len()],
                points: bucket_points(&g.buckets),
                tag: None,
                point_labels: bucket_counts(&g.buckets),
            })
            .collect()
    };
    series.retain(|s| !s.points.is_empty());
    if !series.is_empty() {
        for arm in a.arms.iter().filter(|x| x.role == Role::Real && x.has_results()) {
            series.push(labels.real_arm(&arm.name, Pt { x: arm.s_match, ..pct(&arm.sr) }));
        }
        out.push(("fig_c_sr_vs_smatch", sr_chart("(c) SR vs matching score", "S_match (bucket centre)", series)));
    }
    if !a.drift.is_empty() {
        let mut series = labels.floors();
        series.extend(labels.curves(&a.drift, true, |p| pct(&p.sr)));
        out.push(("fig_d_sr_vs_target_iou", sr_chart("(d) SR vs target IoU", "target IoU phi_iou", series)));
    }
    out
}
