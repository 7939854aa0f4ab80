//! The report's sections and figures for the sweeps beyond retention and drift (SR vs one key,
//! SR per cell of two keys) and for the explained gap.

use std::fmt::Write;

use plotters::style::RGBColor;

use super::chart::{BOUND, Chart, Pt, Series, Style, fit_range};
use super::tables::rate_ci;
use crate::analysis::gap::Interval;
use crate::analysis::stats::Rate;
use crate::analysis::{Analysis, ExplainedGap, Factor, SweepCurve, SweepGrid};
use crate::plot::palette;

fn pct(r: &Rate) -> Pt {
    Pt { x: 0.0, y: 100.0 * r.value, lo: 100.0 * r.lo, hi: 100.0 * r.hi }
}

/// `12.5` for a whole or short value, else three decimals.
fn value(v: f64) -> String {
    let s = format!("{v}");
    if s.len() <= 6 { s } else { format!("{v:.3}") }
}

fn interval(i: &Interval) -> String {
    format!("{:.1} [{:.1}, {:.1}]", 100.0 * i.value, 100.0 * i.lo, 100.0 * i.hi)
}

/// A file stem from a name: letters, digits, `-` and `_` kept, the rest `_`.
fn stem(prefix: &str, name: &str) -> String {
    let clean: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    format!("{prefix}_{clean}")
}

/// The distinct keys of the one-key sweeps, in order.
fn sweep_keys(a: &Analysis) -> Vec<&str> {
    let mut keys: Vec<&str> = Vec::new();
    for c in &a.sweeps {
        if !keys.contains(&c.key.as_str()) {
            keys.push(&c.key);
        }
    }
    keys
}

/// Markdown: "SR vs <key>" per swept key, "SR over <x> x <y>" per grid, and the explained gap.
pub(super) fn sections(s: &mut String, a: &Analysis) {
    for key in sweep_keys(a) {
        let curves: Vec<&SweepCurve> = a.sweeps.iter().filter(|c| c.key == key).collect();
        let mut xs: Vec<f64> = curves.iter().flat_map(|c| c.points.iter().map(|p| p.x)).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let _ = writeln!(s, "\n## SR vs {key}\n\nRates x100 with Wilson 95% intervals; one column per arm.\n");
        let heads: Vec<String> = curves.iter().map(|c| format!("{} (`{}`)", c.base, c.planner)).collect();
        let _ = writeln!(s, "| {key} | {} |\n|---:|{}", heads.join(" | "), "---:|".repeat(curves.len()));
        for x in xs {
            let cells: Vec<String> = curves
                .iter()
                .map(|c| c.points.iter().find(|p| p.x == x).map_or("-".to_string(), |p| rate_ci(&p.sr)))
                .collect();
            let _ = writeln!(s, "| {} | {} |", value(x), cells.join(" | "));
        }
    }
    for g in &a.grids {
        let _ = writeln!(
            s,
            "\n## SR over {} x {} (`{}`)\n\nPlanner `{}`. SR x100 [Wilson 95% CI]; columns {}, rows {}.\n",
            g.x_key, g.y_key, g.base, g.planner, g.x_key, g.y_key
        );
        let heads: Vec<String> = g.xs.iter().map(|x| format!("{} = {}", g.x_key, value(*x))).collect();
        let _ = writeln!(s, "| {} | {} |\n|---:|{}", g.y_key, heads.join(" | "), "---:|".repeat(g.xs.len()));
        for y in &g.ys {
            let cells: Vec<String> =
                g.xs.iter().map(|x| g.cell(*x, *y).map_or("-".to_string(), |c| rate_ci(&c.sr))).collect();
            let _ = writeln!(s, "| {} | {} |", value(*y), cells.join(" | "));
        }
    }
    if let Some(gap) = &a.gap {
        gap_section(s, gap);
    }
}

fn gap_section(s: &mut String, gap: &ExplainedGap) {
    let axes: Vec<String> = gap
        .axes
        .iter()
        .map(|x| {
            let at: Vec<String> =
                x.nominal.iter().zip(&x.measured).map(|(n, m)| format!("{} -> {m:.3}", value(*n))).collect();
            format!("`{}` sets {} ({})", x.key, x.factor.label(), at.join(", "))
        })
        .collect();
    let _ = writeln!(
        s,
        "\n## Explained gap\n\n\
         Each audited real arm placed in the audited bound grid `{}` ({} arms, planner `{}`) at its own measured \
         values, and its SR predicted by multilinear interpolation between the grid's arms. Factors (all from the \
         perception audit, so one measurement places both sides): retention (ideal objects matched at IoU >= 0.25), \
         matched IoU (mean IoU of the matched objects), FP / viewpoint (unmatched detections per time node), aspect \
         factor (the matched boxes' shape error as a one-axis stretch at fixed volume). Grid axes: {}. The grid points \
         sit at their measured values and a real arm is placed by inverting the multilinear map, so a coupling (a \
         stretched box also loses IoU) is accounted for. Outside the grid the placement is clamped to its edge (the \
         edge's SR, no extrapolation; the row names the factors, *). Predicted interval: the cells' binomial variances \
         through the interpolation weights; difference = measured - predicted, both variances summed (conservative: \
         both sides ran on the same episodes). Explained: the difference interval holds 0.\n",
        gap.grid_base,
        gap.cells,
        gap.planner,
        axes.join("; ")
    );
    if !gap.unmodelled.is_empty() {
        let un: Vec<String> = gap
            .unmodelled
            .iter()
            .map(|(f, lo, hi)| format!("{} ({lo:.3} to {hi:.3} in the grid)", f.label()))
            .collect();
        let _ = writeln!(s, "Not swept by the grid, so not modelled: {}.\n", un.join(", "));
    }
    let heads: Vec<&str> = Factor::ALL.iter().map(|f| f.label()).collect();
    let _ = writeln!(
        s,
        "| arm | {} | predicted SR [95% CI] | measured SR [95% CI] | difference [95% CI] | explained |\n|---|{}---:|---:|---:|---|",
        heads.join(" | "),
        "---:|".repeat(heads.len())
    );
    for r in &gap.rows {
        let f: Vec<String> =
            r.factors.iter().map(|(f, v)| format!("{v:.3}{}", if r.clamped.contains(f) { " *" } else { "" })).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:+.1} [{:+.1}, {:+.1}] | {} |",
            r.arm,
            f.join(" | "),
            interval(&r.predicted),
            rate_ci(&r.sr),
            100.0 * r.difference.value,
            100.0 * r.difference.lo,
            100.0 * r.difference.hi,
            if r.explained() { "yes" } else { "no" }
        );
    }
}

/// A chart whose x axis fits `xs` and whose SR axis fits the series.
fn fitted(title: String, x_label: &str, xs: &[f64], series: Vec<Series>) -> Chart {
    let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
    let pad = if hi > lo { 0.04 * (hi - lo) } else { 0.5 };
    let values = series.iter().flat_map(|s| s.points.iter().flat_map(|p| [p.y, p.lo, p.hi]));
    Chart {
        title,
        x_label: x_label.into(),
        y_label: "SR (%)".into(),
        x_range: (lo - pad, hi + pad),
        y_range: fit_range(values, (0.0, 100.0), 10.0),
        series,
        note: None,
    }
}

fn line(label: String, color: RGBColor, points: Vec<Pt>) -> Series {
    Series { label, style: Style::Line, color, points, tag: None, point_labels: Vec::new() }
}

/// The figures of the sweeps and the explained gap, with their file stems.
pub fn sweep_figures(a: &Analysis) -> Vec<(String, Chart)> {
    let mut out = Vec::new();
    for key in sweep_keys(a) {
        let curves: Vec<&SweepCurve> = a.sweeps.iter().filter(|c| c.key == key).collect();
        let series = curves
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let pts = c.points.iter().map(|p| Pt { x: p.x, ..pct(&p.sr) }).collect();
                line(format!("{} ({})", c.base, c.planner), palette(k), pts)
            })
            .collect();
        let xs: Vec<f64> = curves.iter().flat_map(|c| c.points.iter().map(|p| p.x)).collect();
        out.push((stem("fig_sweep", key), fitted(format!("SR vs {key}"), key, &xs, series)));
    }
    for g in &a.grids {
        out.push((stem("fig_grid", &g.base), grid_chart(g)));
    }
    if let Some(gap) = a.gap.as_ref().filter(|g| !g.rows.is_empty()) {
        out.push(("fig_explained_gap".to_string(), gap_chart(gap)));
    }
    out
}

fn grid_chart(g: &SweepGrid) -> Chart {
    let series =
        g.ys.iter()
            .enumerate()
            .map(|(k, y)| {
                let pts = g.cells.iter().filter(|c| c.y == *y).map(|c| Pt { x: c.x, ..pct(&c.sr) }).collect();
                line(format!("{} = {}", g.y_key, value(*y)), palette(k), pts)
            })
            .collect();
    let title = format!("SR over {} x {} ({})", g.x_key, g.y_key, g.base);
    fitted(title, &g.x_key, &g.xs, series)
}

fn gap_chart(gap: &ExplainedGap) -> Chart {
    let mut series = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, r) in gap.rows.iter().enumerate() {
        // Palette from its second colour: the first is the diagonal's blue.
        let color = palette(k + 1);
        let (x, y) = (100.0 * r.predicted.value, 100.0 * r.sr.value);
        for v in [100.0 * r.predicted.lo, 100.0 * r.predicted.hi, 100.0 * r.sr.lo, 100.0 * r.sr.hi] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let clamped = if r.clamped.is_empty() { "" } else { ", clamped" };
        series.push(Series {
            label: format!("{}{clamped}", r.arm),
            style: Style::Points,
            color,
            points: vec![Pt { x, y, lo: 100.0 * r.sr.lo, hi: 100.0 * r.sr.hi }],
            tag: Some(format!("{}", k + 1)),
            point_labels: Vec::new(),
        });
        series.push(Series {
            label: String::new(),
            style: Style::HBar,
            color,
            points: vec![Pt { x, y, lo: 100.0 * r.predicted.lo, hi: 100.0 * r.predicted.hi }],
            tag: None,
            point_labels: Vec::new(),
        });
    }
    let range = fit_range([lo, hi], (0.0, 100.0), 10.0);
    series.push(Series {
        label: "predicted = measured".into(),
        style: Style::Dashed,
        color: BOUND,
        points: [range.0, range.1].map(|v| Pt { x: v, y: v, lo: v, hi: v }).to_vec(),
        tag: None,
        point_labels: Vec::new(),
    });
    Chart {
        title: format!("Explained gap: detectors vs the bound grid `{}`", gap.grid_base),
        x_label: "predicted SR (%) from the bound grid".into(),
        y_label: "measured SR (%)".into(),
        x_range: range,
        y_range: range,
        series,
        note: None,
    }
}

/// `gap.csv`: one row per real arm of the explained gap (empty without one).
pub fn gap_csv(a: &Analysis) -> String {
    let mut s = String::from(
        "arm,planner,retention,matched_iou,fp_per_viewpoint,aspect_factor,predicted,predicted_lo,predicted_hi,sr,sr_lo,sr_hi,difference,difference_lo,difference_hi,clamped\n",
    );
    for r in a.gap.iter().flat_map(|g| &g.rows) {
        let f: Vec<String> = r.factors.iter().map(|(_, v)| v.to_string()).collect();
        let clamped: Vec<&str> = r.clamped.iter().map(|f| f.label()).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
            r.arm,
            r.planner.replace(',', ";"),
            f.join(","),
            r.predicted.value,
            r.predicted.lo,
            r.predicted.hi,
            r.sr.value,
            r.sr.lo,
            r.sr.hi,
            r.difference.value,
            r.difference.lo,
            r.difference.hi,
            clamped.join(";")
        );
    }
    s
}

/// `sweeps.csv`: one row per point of every one-key sweep and cell of every grid.
pub fn sweeps_csv(a: &Analysis) -> String {
    let mut s = String::from("base,planner,x_key,x,y_key,y,arm,sr,sr_lo,sr_hi,spl,s_match\n");
    let q = |t: &str| if t.contains([',', '"']) { format!("\"{}\"", t.replace('"', "\"\"")) } else { t.to_string() };
    for c in &a.sweeps {
        for p in &c.points {
            let (lo, hi) = (p.sr.lo, p.sr.hi);
            let _ = writeln!(
                s,
                "{},{},{},{},,,{},{},{lo},{hi},{},{}",
                q(&c.base),
                q(&c.planner),
                c.key,
                p.x,
                q(&p.arm),
                p.sr.value,
                p.spl,
                p.s_match
            );
        }
    }
    for g in &a.grids {
        for c in &g.cells {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                q(&g.base),
                q(&g.planner),
                g.x_key,
                c.x,
                g.y_key,
                c.y,
                q(&c.arm),
                c.sr.value,
                c.sr.lo,
                c.sr.hi,
                c.spl,
                c.s_match
            );
        }
    }
    s
}
