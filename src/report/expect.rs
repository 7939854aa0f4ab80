//! The block of the README's "What to expect" for one run: a compact table of its arms and
//! the verdicts of its paired tests. `scripts/readme_tables.sh` splices it into README.md
//! between `<!-- expect:NAME -->` markers, and a test checks that the README's block is what
//! the code produces (so no figure in the README drifts from the code).

use std::fmt::Write;

use super::tables::rate_ci;
use super::verdicts::{diff_text, p_text};
use crate::analysis::Analysis;
use crate::analysis::paired::Saturation;
use crate::analysis::verdicts::Relation;
use crate::config::Role;

/// The README block of `a` (deterministic: only the run's results, no dates or commits).
pub fn expect_block(a: &Analysis) -> String {
    let mut s = String::new();
    let worlds = if a.worlds.is_empty() {
        String::new()
    } else {
        let w: Vec<String> = a.worlds.iter().map(u64::to_string).collect();
        format!(", worlds {} pooled", w.join(", "))
    };
    let _ = writeln!(s, "{} episodes per arm and seed{worlds}; rates x100 with Wilson 95% intervals.\n", a.episodes);
    let spread_head = if a.worlds.is_empty() { "" } else { " world spread |" };
    let _ = writeln!(s, "| arm | role | planner | SR [95% CI] | OSR | SPL | TL (m) | S_match |{spread_head}");
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|{}", if a.worlds.is_empty() { "" } else { "---:|" });
    for x in a.arms.iter().filter(|x| x.has_results()) {
        let role = match x.role {
            Role::Bound => "bound",
            Role::Real => "detector",
            Role::Floor => "floor",
        };
        let spread = if a.worlds.is_empty() {
            String::new()
        } else {
            let per: Vec<f64> = x.sr_by_world.values().map(|r| 100.0 * r.value).collect();
            let hi = per.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let lo = per.iter().cloned().fold(f64::INFINITY, f64::min);
            format!(" {:.1} |", hi - lo)
        };
        let _ = writeln!(
            s,
            "| {} | {role} | {} | {} | {:.1} | {:.1} | {:.1} | {:.3} |{spread}",
            x.name,
            super::figures::planner_mode(a, &x.planner_label),
            rate_ci(&x.sr),
            100.0 * x.osr.value,
            100.0 * x.summary.spl,
            x.summary.trajectory_length_m,
            x.s_match
        );
    }
    let v = &a.paired;
    let mut lines = Vec::new();
    for sat in &v.saturation {
        let ax = if sat.control == crate::analysis::RETENTION { "rho" } else { "phi" };
        lines.push(match &sat.verdict {
            Saturation::SaturatesFrom { x, .. } if *x == sat.best_x => {
                format!("`{}` saturates from {ax} = {x}, its best value (every smaller one is significantly lower or outside the tolerance)", sat.base)
            }
            Saturation::SaturatesFrom { x, p_holm, diff_lo, diff_hi, .. } => format!(
                "`{}` saturates from {ax} = {x} (Holm p = {}, difference to the best [{:+.1}, {:+.1}] points)",
                sat.base,
                p_text(*p_holm),
                100.0 * diff_lo,
                100.0 * diff_hi
            ),
            Saturation::NotShown { episodes_needed, .. } => format!(
                "`{}`: no saturation shown ({} episodes would detect a {:.0}-point difference)",
                sat.base,
                episodes_needed.map_or("-".to_string(), |n| n.to_string()),
                100.0 * v.tolerance
            ),
        });
    }
    for d in &v.detectors {
        let rel = match d.relation {
            Relation::Below => "below",
            Relation::Above => "above",
            Relation::Between => "between the neighbours of",
            Relation::NotDistinguished => "not distinguished from",
        };
        let against: Vec<String> = d.neighbours.iter().map(|c| format!("`{}` {}", c.arm_b, diff_text(c))).collect();
        lines.push(format!("`{}` at {:.3} is {rel} `{}`: {}", d.arm, d.x, d.bound, against.join("; ")));
    }
    for f in &v.floors {
        lines.push(format!(
            "floor `{}` vs `{}`: at the lowest value {}; at the highest {}",
            f.arm,
            f.bound,
            diff_text(&f.at_min),
            diff_text(&f.at_max)
        ));
    }
    if !lines.is_empty() {
        let _ = writeln!(s);
        for l in lines {
            let _ = writeln!(s, "- {l}");
        }
    }
    s
}
