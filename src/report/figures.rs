//! The paper's four panels, from a run's analyses:
//! (a) SR vs rho_ret, (b) S_match vs rho_ret, (c) SR vs S_match buckets, (d) SR vs phi_iou.
//! Bounds (simulated perception) are lines in one colour with 95% bands; real-perception arms
//! are points with error bars in another.

use super::chart::{BOUND, Chart, FIT, Pt, REAL, Series, Style};
use crate::analysis::stats::Rate;
use crate::analysis::{Analysis, Curve};
use crate::config::Role;

fn pct(r: &Rate) -> Pt {
    Pt { x: 0.0, y: 100.0 * r.value, lo: 100.0 * r.lo, hi: 100.0 * r.hi }
}

fn sr_series(curves: &[Curve]) -> Vec<Series> {
    curves
        .iter()
        .map(|c| {
            let points = c.points.iter().map(|p| Pt { x: p.x, ..pct(&p.sr) }).collect();
            let (style, color, kind) = match c.role {
                Role::Bound => (Style::Line, BOUND, "bound"),
                Role::Real => (Style::Points, REAL, "real"),
            };
            Series { label: format!("{} ({kind})", c.base), style, color, points }
        })
        .collect()
}

/// The figures that the analyses have data for, with their file stems.
pub fn figures(a: &Analysis) -> Vec<(&'static str, Chart)> {
    let mut out = Vec::new();
    if !a.retention.is_empty() {
        out.push((
            "fig_a_sr_vs_retention",
            Chart {
                title: "(a) SR vs retention ratio".into(),
                x_label: "retention ratio rho_ret".into(),
                y_label: "SR (%)".into(),
                x_range: (0.0, 1.0),
                y_range: (0.0, 100.0),
                series: sr_series(&a.retention),
                note: None,
            },
        ));
        let mut series = Vec::new();
        let mut note = None;
        for c in &a.retention {
            let points: Vec<Pt> =
                c.points.iter().map(|p| Pt { x: p.x, y: p.s_match, lo: p.s_match, hi: p.s_match }).collect();
            match c.role {
                Role::Bound => {
                    if let Some(f) = c.smatch_fit_means {
                        let (x0, x1) = (c.points[0].x, c.points[c.points.len() - 1].x);
                        let line = [x0, x1].map(|x| Pt { x, y: f.slope * x + f.intercept, lo: 0.0, hi: 0.0 }).to_vec();
                        series.push(Series {
                            label: format!("fit {:.2}x{:+.2}", f.slope, f.intercept),
                            style: Style::Dashed,
                            color: FIT,
                            points: line,
                        });
                        note = Some(format!("R^2 = {:.3}", f.r2));
                    }
                    series.push(Series {
                        label: format!("{} (bound)", c.base),
                        style: Style::Line,
                        color: BOUND,
                        points,
                    });
                }
                Role::Real => series.push(Series {
                    label: format!("{} (real)", c.base),
                    style: Style::Points,
                    color: REAL,
                    points,
                }),
            }
        }
        out.push((
            "fig_b_smatch_vs_retention",
            Chart {
                title: "(b) S_match vs retention ratio".into(),
                x_label: "retention ratio rho_ret".into(),
                y_label: "S_match".into(),
                x_range: (0.0, 1.0),
                y_range: (0.0, 1.05),
                series,
                note,
            },
        ));
    }
    let filled: Vec<Pt> =
        a.smatch_buckets.iter().filter(|b| b.sr.n > 0).map(|b| Pt { x: 0.5 * (b.lo + b.hi), ..pct(&b.sr) }).collect();
    if !filled.is_empty() {
        let mut series = vec![Series {
            label: "retention arms, by S_match bucket (bound)".into(),
            style: Style::Line,
            color: BOUND,
            points: filled,
        }];
        let real: Vec<Pt> = a
            .arms
            .iter()
            .filter(|arm| arm.role == Role::Real)
            .map(|arm| Pt { x: arm.s_match, ..pct(&arm.sr) })
            .collect();
        if !real.is_empty() {
            series.push(Series { label: "real perception".into(), style: Style::Points, color: REAL, points: real });
        }
        out.push((
            "fig_c_sr_vs_smatch",
            Chart {
                title: "(c) SR vs matching score".into(),
                x_label: "S_match (bucket centre)".into(),
                y_label: "SR (%)".into(),
                x_range: (0.0, 1.0),
                y_range: (0.0, 100.0),
                series,
                note: None,
            },
        ));
    }
    if !a.drift.is_empty() {
        out.push((
            "fig_d_sr_vs_target_iou",
            Chart {
                title: "(d) SR vs target IoU".into(),
                x_label: "target IoU phi_iou".into(),
                y_label: "SR (%)".into(),
                x_range: (0.0, 1.0),
                y_range: (0.0, 100.0),
                series: sr_series(&a.drift),
                note: None,
            },
        ));
    }
    out
}
