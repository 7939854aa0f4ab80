//! The report's verdicts section: saturation, detectors against the bounds and the
//! language-only floor, each with its paired test ([`crate::analysis::verdicts`]), and the
//! per-world breakdown of replicate worlds.

use std::fmt::Write;

use super::tables::rate_ci;
use crate::analysis::paired::{PairedComparison, Saturation};
use crate::analysis::verdicts::Relation;
use crate::analysis::{Analysis, RETENTION};

fn axis(control: &str) -> &'static str {
    if control == RETENTION { "rho" } else { "phi" }
}

fn pts(v: f64) -> String {
    format!("{:+.1}", 100.0 * v)
}

/// `-4.2 [-7.0, -1.5], p = 0.003`: a paired difference in SR points with its interval and
/// McNemar p.
pub fn diff_text(c: &PairedComparison) -> String {
    format!("{} [{}, {}] points, McNemar p = {}", pts(c.diff), pts(c.diff_lo), pts(c.diff_hi), p_text(c.p_mcnemar))
}

/// A p-value as a reader wants it: three significant digits, scientific below 0.001.
pub fn p_text(p: f64) -> String {
    if p >= 0.001 { format!("{p:.3}") } else { format!("{p:.1e}") }
}

/// The verdicts section, empty when the run has nothing to compare.
pub fn sections(s: &mut String, a: &Analysis) {
    let v = &a.paired;
    if v.saturation.is_empty() && v.detectors.is_empty() && v.floors.is_empty() && a.worlds.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n## Verdicts (paired tests on identical episodes)\n\n\
         Every pair of arms is compared on the episode runs they share: the exact McNemar test on success \
         (two-sided) and the exact paired bootstrap 95% percentile interval of the SR difference (the bootstrap \
         distribution itself, no sampling); all \
         {} pairs are in `report.json` (`paired.pairs`) and `pairs.csv`. Significance level {}; a sweep \
         saturates from the smallest value whose SR is not significantly below the sweep's best (Holm-corrected \
         across the sweep) and whose difference interval lies within +-{:.1} SR points.\n",
        v.pairs.len(),
        v.alpha,
        100.0 * v.tolerance
    );
    if !v.saturation.is_empty() {
        let _ = writeln!(s, "### Saturation\n");
        for sat in &v.saturation {
            let ax = axis(&sat.control);
            let best = format!("best SR at {ax} = {} (`{}`)", sat.best_x, sat.best_arm);
            let line = match &sat.verdict {
                Saturation::SaturatesFrom { x, monotone, .. } if *x == sat.best_x => format!(
                    "saturates from {ax} = {x}, where SR is highest: every smaller value is significantly lower or \
                     outside the tolerance{}; {best}",
                    if *monotone { "" } else { " (not every larger value passes)" }
                ),
                Saturation::SaturatesFrom { x, p_holm, diff_lo, diff_hi, monotone, .. } => format!(
                    "saturates from {ax} = {x}: SR there is not significantly below the best (Holm p = {}) and the \
                     difference interval [{}, {}] points lies within the tolerance{}; {best}",
                    p_text(*p_holm),
                    pts(*diff_lo),
                    pts(*diff_hi),
                    if *monotone { "" } else { " (not every larger value passes too)" }
                ),
                Saturation::NotShown { episodes_needed, .. } => format!(
                    "no saturation shown: no value below the best is both not significantly lower and within the \
                     tolerance; {}; {best}",
                    match episodes_needed {
                        Some(n) => format!(
                            "about {n} episodes would detect a {:.1}-point difference at 80% power",
                            100.0 * v.tolerance
                        ),
                        None => "the episodes a tolerance-sized difference needs cannot be estimated here".into(),
                    }
                ),
            };
            let _ = writeln!(s, "- `{}` ({}): {line}", sat.base, super::figures::planner_mode(a, &sat.planner));
        }
    }
    if !v.detectors.is_empty() {
        let _ = writeln!(
            s,
            "\n### Detectors against the bounds\n\n\
             Each detector at its audited placement (retention of the navigation vocabulary; matched-box IoU), \
             beside its model card's proxy (AP@25; instance box IoU), against the bound's swept values around it. \
             Against a `random`-order retention bound is the comparison that matches how a detector misses \
             (whatever the instruction names); an `instruction-first` bound keeps the instruction's objects \
             longest, the kinder ceiling.\n\n\
             | detector | bound | placement (card) | bound arm | SR detector | SR bound | difference [95% CI], McNemar p | verdict |\n\
             |---|---|---:|---|---:|---:|---|---|"
        );
        for d in &v.detectors {
            let card = a
                .arms
                .iter()
                .find(|x| x.name == d.arm)
                .and_then(|x| x.card.get(&d.control))
                .map_or(String::new(), |c| format!(" ({c:.3})"));
            let verdict = match d.relation {
                Relation::Below => "below the bound",
                Relation::Above => "above the bound",
                Relation::Between => "between the bound's neighbours (on the bound)",
                Relation::NotDistinguished => "not distinguished",
            };
            for (k, c) in d.neighbours.iter().enumerate() {
                let (det, bound, place) = if k == 0 {
                    (
                        format!("`{}`", d.arm),
                        format!("`{}`", d.bound),
                        format!("{} = {:.3}{card}", axis(&d.control), d.x),
                    )
                } else {
                    (String::new(), String::new(), String::new())
                };
                let _ = writeln!(
                    s,
                    "| {det} | {bound} | {place} | `{}` | {:.1} | {:.1} | {} | {} |",
                    c.arm_b,
                    100.0 * c.sr_a,
                    100.0 * c.sr_b,
                    diff_text(c),
                    if k == 0 { verdict } else { "" }
                );
            }
        }
    }
    if !v.floors.is_empty() {
        let _ = writeln!(s, "\n### The language-only floor\n");
        for f in &v.floors {
            let _ = writeln!(
                s,
                "- `{}` (SR {:.1}) against `{}`: at its lowest {} (`{}`, SR {:.1}) {}; at its highest (`{}`, SR {:.1}) {}",
                f.arm,
                100.0 * f.at_min.sr_a,
                f.bound,
                axis(&f.control),
                f.at_min.arm_b,
                100.0 * f.at_min.sr_b,
                diff_text(&f.at_min),
                f.at_max.arm_b,
                100.0 * f.at_max.sr_b,
                diff_text(&f.at_max)
            );
        }
    }
    worlds(s, a);
}

/// Per-world SR of every arm, with the across-world spread.
fn worlds(s: &mut String, a: &Analysis) {
    if a.worlds.is_empty() {
        return;
    }
    let heads: Vec<String> = a.worlds.iter().map(|w| format!("world {w}")).collect();
    let _ = writeln!(
        s,
        "\n### Replicate worlds\n\nSR per world (pooled in every other table and figure); spread = highest minus \
         lowest world SR. An effect smaller than the spread needs more worlds, not more episodes of one.\n\n\
         | arm | pooled SR [95% CI] | {} | spread |\n|---|---:|{}---:|",
        heads.join(" | "),
        "---:|".repeat(a.worlds.len())
    );
    for x in a.arms.iter().filter(|x| x.has_results()) {
        let per: Vec<f64> = a.worlds.iter().filter_map(|w| x.sr_by_world.get(w).map(|r| 100.0 * r.value)).collect();
        let cells: Vec<String> = a
            .worlds
            .iter()
            .map(|w| x.sr_by_world.get(w).map_or("-".into(), |r| format!("{:.1} (n {})", 100.0 * r.value, r.n)))
            .collect();
        let spread =
            per.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - per.iter().cloned().fold(f64::INFINITY, f64::min);
        let _ = writeln!(s, "| {} | {} | {} | {:.1} |", x.name, rate_ci(&x.sr), cells.join(" | "), spread);
    }
}

/// `pairs.csv`: every paired comparison.
pub fn pairs_csv(a: &Analysis) -> String {
    let mut s = String::from("a,b,n,a_only,b_only,sr_a,sr_b,diff,diff_lo,diff_hi,p_mcnemar\n");
    for c in &a.paired.pairs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6e}",
            super::csv::csv_field(&c.arm_a),
            super::csv::csv_field(&c.arm_b),
            c.episodes,
            c.a_not_b,
            c.b_not_a,
            c.sr_a,
            c.sr_b,
            c.diff,
            c.diff_lo,
            c.diff_hi,
            c.p_mcnemar
        );
    }
    s
}

/// `worlds.csv`: every arm's SR per replicate world.
pub fn worlds_csv(a: &Analysis) -> String {
    let mut s = String::from("arm,world,k,n,sr,lo,hi\n");
    for x in &a.arms {
        for (w, r) in &x.sr_by_world {
            let _ = writeln!(
                s,
                "{},{w},{},{},{:.6},{:.6},{:.6}",
                super::csv::csv_field(&x.name),
                r.k,
                r.n,
                r.value,
                r.lo,
                r.hi
            );
        }
    }
    s
}
