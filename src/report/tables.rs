//! The terminal table printed after a run, the paper's Tables II and III, and the cell formats
//! every text form shares: a rate with no trials is "-", an arm whose every run failed says so
//! instead of showing metrics.

use std::fmt::Write;

use crate::analysis::stats::Rate;
use crate::analysis::{Analysis, ArmSummary, CurvePoint};
use crate::config::Role;

/// Labels the mapper dropped listed per arm before the rest is summed up.
const TOP_LABELS: usize = 8;

/// `value [lo, hi]` x100 with one decimal, `-` when there were no trials.
pub(super) fn rate_ci(r: &Rate) -> String {
    if r.n == 0 {
        "-".to_string()
    } else {
        format!("{:.1} [{:.1}, {:.1}]", 100.0 * r.value, 100.0 * r.lo, 100.0 * r.hi)
    }
}

/// What an arm without metrics shows in place of them: `failed (N/N episodes)`, or `no runs`.
pub(super) fn no_metrics(x: &ArmSummary) -> Option<String> {
    if x.all_failed() {
        Some(format!("failed ({}/{} episodes)", x.failed, x.runs))
    } else if x.runs == 0 {
        Some("no runs".to_string())
    } else {
        None
    }
}

/// `gizmo 120, wall 14, and 3 more labels`: the labels the mapper dropped, most frequent first.
pub(super) fn top_labels(x: &ArmSummary) -> Option<String> {
    let m = x.perception.as_ref().filter(|m| m.unmapped > 0)?;
    let mut labels: Vec<(&String, &u64)> = m.unmapped_labels.iter().collect();
    labels.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    let mut text: Vec<String> = labels.iter().take(TOP_LABELS).map(|(l, n)| format!("`{l}` {n}")).collect();
    if labels.len() > TOP_LABELS {
        text.push(format!("and {} more labels", labels.len() - TOP_LABELS));
    }
    Some(text.join(", "))
}

/// The unmapped detections of an arm as `N of M (p%)` of what perception returned.
pub(super) fn unmapped_share(x: &ArmSummary) -> Option<String> {
    let m = x.perception.as_ref()?;
    let total = m.detections + m.unmapped;
    let pct = if total == 0 { 0.0 } else { 100.0 * m.unmapped as f64 / total as f64 };
    Some(format!("{} of {total} ({pct:.1}%)", m.unmapped))
}

/// The per-arm table printed after a run (rates x100, distances in metres), with the planner
/// of every arm; arms whose every run failed show as failed. Notes under the table count the
/// detections whose labels the vocabulary mapper dropped, per arm.
pub fn table(a: &Analysis) -> String {
    let mut s = String::new();
    let w = a.arms.iter().map(|x| x.name.len()).max().unwrap_or(3).max(3);
    let pw = a.arms.iter().map(|x| x.planner_label.len()).max().unwrap_or(7).max(7);
    let _ = writeln!(
        s,
        "{:<w$}  {:<pw$}  {:>5}  {:>18}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>7}  {:>6}  {:>5}",
        "arm",
        "planner",
        "runs",
        "SR [95% CI]",
        "OSR",
        "SPL",
        "NE",
        "TL",
        "nDTW",
        "SDTW",
        "CLS",
        "S_match",
        "plan/t",
        "fail"
    );
    for x in &a.arms {
        let m = &x.summary;
        let _ = write!(s, "{:<w$}  {:<pw$}  {:>5}  ", x.name, x.planner_label, x.runs);
        if let Some(instead) = no_metrics(x) {
            let _ = writeln!(s, "{instead}");
            continue;
        }
        let _ = writeln!(
            s,
            "{:>18}  {:>5.1}  {:>5.1}  {:>5.2}  {:>5.2}  {:>5.1}  {:>5.1}  {:>5.1}  {:>7.3}  {:>6.2}  {:>5}",
            rate_ci(&x.sr),
            100.0 * x.osr.value,
            100.0 * m.spl,
            m.nav_error_m,
            m.trajectory_length_m,
            100.0 * m.ndtw,
            100.0 * m.sdtw,
            100.0 * m.cls,
            x.s_match,
            x.planner.calls_per_step,
            x.failed
        );
    }
    for x in &a.arms {
        if let (Some(share), Some(labels)) = (unmapped_share(x), top_labels(x)) {
            let _ = writeln!(
                s,
                "note: `{}`: {share} detections had a label the vocabulary mapper gives no term: {labels}",
                x.name
            );
        }
    }
    s
}

/// The paper's Tables II and III: per control, the bound rows (simulated perception at each
/// control value) and the detector rows (real arms at their measured proxy), with SR, OSR and
/// SPL. Empty unless a control has both. When the rows differ in planner, a planner column
/// says which row ran which, and a sentence says that rows of different planners do not compare.
pub fn paper_tables(a: &Analysis) -> String {
    let mut s = String::new();
    for (title, proxy, curves) in [
        ("Table II: slow LLM planner (retention)", "rho_ret / AP@25", &a.retention),
        ("Table III: fast reactive navigator (drift)", "phi_iou / instance IoU", &a.drift),
    ] {
        let bound: Vec<_> = curves.iter().filter(|c| c.role == Role::Bound).collect();
        let real: Vec<_> = curves.iter().filter(|c| c.role == Role::Real).collect();
        if bound.is_empty() || real.is_empty() {
            continue;
        }
        let mut rows: Vec<(&str, &str, &CurvePoint)> = Vec::new();
        for c in &bound {
            rows.extend(c.points.iter().map(|p| ("ideal perception", c.planner.as_str(), p)));
        }
        let mut detectors: Vec<_> =
            real.iter().flat_map(|c| c.points.iter().map(|p| (c.planner.as_str(), p))).collect();
        detectors.sort_by(|p, q| p.1.x.total_cmp(&q.1.x).then(p.1.arm.cmp(&q.1.arm)));
        rows.extend(detectors.into_iter().map(|(planner, p)| ("detector", planner, p)));
        let mixed = rows.iter().any(|r| r.1 != rows[0].1);
        let (note, head, rule) = if mixed {
            (" The rows differ in planner: compare rows of the same planner only.", " planner |", "---|")
        } else {
            ("", "", "")
        };
        let _ = writeln!(
            s,
            "\n## {title}\n\nRates x100 with Wilson 95% intervals.{note}\n\n| observation source | arm |{head} {proxy} | SR [95% CI] | OSR [95% CI] | SPL |\n|---|---|{rule}---:|---:|---:|---:|"
        );
        for (source, planner, p) in rows {
            let planner = if mixed { format!(" {planner} |") } else { String::new() };
            let _ = writeln!(
                s,
                "| {source} | {} |{planner} {:.3} | {} | {} | {:.1} |",
                p.arm,
                p.x,
                rate_ci(&p.sr),
                rate_ci(&p.osr),
                100.0 * p.spl
            );
        }
    }
    s
}
