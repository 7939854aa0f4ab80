//! The Markdown summary of a run (`report/README.md`).

use std::fmt::Write;

use super::tables::{no_metrics, paper_tables, rate_ci, top_labels, unmapped_share};
use crate::analysis::planner::planners;
use crate::analysis::{Analysis, Bucket, RETENTION};
use crate::config::Role;
use crate::run::RunManifest;

/// The Markdown summary of a run.
pub fn markdown(a: &Analysis, m: &RunManifest, figures: &[&str]) -> String {
    let mut s = String::new();
    header(&mut s, a, m);
    arms(&mut s, a);
    unscored(&mut s, a);
    planner_list(&mut s, a, m);
    curves(&mut s, a);
    super::verdicts::sections(&mut s, a);
    s.push_str(&paper_tables(a));
    super::sweeps::sections(&mut s, a);
    perception(&mut s, a);
    buckets(&mut s, a);
    failures(&mut s, a);
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f}.png)");
        }
    }
    s
}

fn header(s: &mut String, a: &Analysis, m: &RunManifest) {
    let e = &m.experiment;
    let _ = writeln!(s, "# {}\n", e.name);
    if !e.description.is_empty() {
        let _ = writeln!(s, "{}\n", e.description);
    }
    let _ = writeln!(
        s,
        "- Episodes: {} from {} (hash `{}`)",
        a.episodes,
        m.source,
        &a.episode_hash[..a.episode_hash.len().min(16)]
    );
    let _ = writeln!(s, "- Seeds: {:?}; max steps {}; lambda {}", a.seeds, e.max_steps, e.lambda);
    let _ = writeln!(
        s,
        "- Config hash `{}`; vlnbound {}\n",
        &m.config_hash[..m.config_hash.len().min(16)],
        m.vlnbound_version
    );
}

fn unscored(s: &mut String, a: &Analysis) {
    let lines: Vec<String> = a
        .arms
        .iter()
        .filter(|x| x.unscored > 0 || x.empty_time_nodes > 0)
        .map(|x| format!("`{}` {} run(s), {} time node(s)", x.name, x.unscored, x.empty_time_nodes))
        .collect();
    if !lines.is_empty() {
        let _ = writeln!(
            s,
            "\nNothing to perceive: a run whose ideal graph is empty has no S_match and is left out of its means \
             (and of the buckets); a time node whose ideal set is empty is left out of the run's scores. Runs left \
             out, and time nodes with nothing to perceive in the scored runs: {}.",
            lines.join("; ")
        );
    }
}

fn arms(s: &mut String, a: &Analysis) {
    let _ = writeln!(
        s,
        "## Arms\n\nRates x100 with Wilson 95% intervals; NE and TL in metres; S_obj, S_edge and S_match over the runs that did not fail.\n"
    );
    let _ = writeln!(
        s,
        "| arm | planner | runs | SR [95% CI] | OSR | SPL | NE | TL | nDTW | SDTW | CLS | S_obj | S_edge | S_match | planner calls / step | failed |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for x in &a.arms {
        let q = &x.summary;
        let _ = write!(s, "| {} | {} | {} | ", x.name, x.planner_label, x.runs);
        if let Some(instead) = no_metrics(x) {
            let _ = writeln!(s, "{instead} |{} {} |", " - |".repeat(11), x.failed);
            continue;
        }
        let _ = writeln!(
            s,
            "{} | {:.1} | {:.1} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.3} | {:.3} | {:.3} | {:.2} | {} |",
            rate_ci(&x.sr),
            100.0 * x.osr.value,
            100.0 * q.spl,
            q.nav_error_m,
            q.trajectory_length_m,
            100.0 * q.ndtw,
            100.0 * q.sdtw,
            100.0 * q.cls,
            x.s_obj,
            x.s_edge,
            x.s_match,
            x.planner.calls_per_step,
            x.failed
        );
    }
}

/// Every planner with its parameters and arms, so a label with a digest can be read.
fn planner_list(s: &mut String, a: &Analysis, m: &RunManifest) {
    let _ = writeln!(s, "\n## Planners\n");
    for (label, params) in planners(&m.experiment) {
        let arms: Vec<String> =
            a.arms.iter().filter(|x| x.planner_label == label).map(|x| format!("`{}`", x.name)).collect();
        let params = params.map_or_else(|| "no parameters".to_string(), |p| format!("parameters `{p}`"));
        if arms.len() == a.arms.len() {
            let _ = writeln!(s, "- `{label}` ({params}): all {} arms", arms.len());
        } else {
            let _ = writeln!(s, "- `{label}` ({params}): {} arm(s): {}", arms.len(), arms.join(", "));
        }
    }
}

fn curves(s: &mut String, a: &Analysis) {
    let several = a.planner_labels().len() > 1;
    for (title, curves) in [("Retention (slow planner)", &a.retention), ("Drift (fast navigator)", &a.drift)] {
        if curves.is_empty() {
            continue;
        }
        let _ = writeln!(s, "\n## {title}\n");
        for c in curves.iter() {
            let planner = if several { format!("; planner `{}`", c.planner) } else { String::new() };
            if c.role == Role::Real && c.saturation.is_none() {
                let at: Vec<String> = c
                    .points
                    .iter()
                    .map(|p| format!("`{}` at {:.3} (SR {:.1})", p.arm, p.x, 100.0 * p.sr.value))
                    .collect();
                let _ = writeln!(
                    s,
                    "- `{}` (real, measured {}): {}{planner}",
                    c.base,
                    if c.control == RETENTION { "retention" } else { "IoU" },
                    at.join(", ")
                );
                continue;
            }
            let sat = c.saturation.map_or("-".to_string(), |v| format!("{v}"));
            let order = c
                .points
                .first()
                .and_then(|p| a.arms.iter().find(|x| x.name == p.arm))
                .and_then(|x| x.miss_order.as_deref())
                .map(|o| format!(", {o} order"))
                .unwrap_or_default();
            let _ = write!(
                s,
                "- `{}` ({:?}, {}{order}): Wilson intervals first overlap the best at {} = {sat} (descriptive; \
                 the verdict is the paired test's, below)",
                c.base,
                c.role,
                super::figures::planner_mode(a, &c.planner),
                c.control
            );
            if let Some(f) = c.smatch_fit_means.filter(|f| f.y_constant) {
                let _ = write!(s, "; S_match constant at {:.3} (no fit)", f.intercept);
            } else if let Some(f) = c.smatch_fit_means {
                let _ = write!(s, "; S_match = {:.3} x {:+.3} (R^2 {:.3} over arm means", f.slope, f.intercept, f.r2);
                if let Some(g) = c.smatch_fit_episodes {
                    let _ = write!(s, ", {:.3} over {} episode runs", g.r2, g.n);
                }
                let _ = write!(s, ")");
            }
            let _ = writeln!(s, "{planner}");
        }
    }
}

fn perception(s: &mut String, a: &Analysis) {
    let audited: Vec<_> = a.arms.iter().filter_map(|x| x.perception.as_ref().map(|m| (x, m))).collect();
    if audited.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n## Perception measured against the ideal observation\n\n\
         Retention: ideal objects matched by a same-label detection at IoU >= 0.25 (one to one), over ideal objects; \
         precision: matched detections over detections; measured IoU: for every ideal object the best IoU with a \
         same-label detection, averaged over the ideal objects, an ideal object that no detection of its label \
         overlaps counting 0 (so missed objects lower it as well as loose boxes). Labels of both sides are mapped to \
         the navigation vocabulary first; unmapped: detections whose label the vocabulary mapper gives no term \
         (dropped before the planner sees them), of all detections perception returned. \
         FP / viewpoint: unmatched detections per time node; matched IoU: mean IoU of the matched objects; aspect: \
         the matched boxes' shape error as a one-axis stretch at fixed volume (1 = true proportions). \
         Real arms sit on the retention and drift curves at these values.\n\n\
         | arm | runs | SR [95% CI] | measured retention | precision | measured IoU | matched IoU | FP / viewpoint | aspect | S_match | detections / ideal | unmapped |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for (x, m) in &audited {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {:.3} | {:.3} | {} / {} | {} |",
            x.name,
            x.runs,
            rate_ci(&x.sr),
            m.retention,
            m.precision,
            m.iou,
            m.matched_iou,
            m.fp_per_viewpoint,
            m.aspect_factor,
            x.s_match,
            m.detections,
            m.ideal,
            unmapped_share(x).unwrap_or_default()
        );
    }
    let dropped: Vec<String> = audited
        .iter()
        .filter_map(|(x, _)| {
            top_labels(x).map(|l| format!("- `{}`: {}: {l}", x.name, unmapped_share(x).unwrap_or_default()))
        })
        .collect();
    if !dropped.is_empty() {
        let _ = writeln!(
            s,
            "\nDetections the vocabulary mapper dropped, by label (a detector whose label set the mapper does not \
             cover loses these detections; the vocab-mapper's `unknown = \"pass\"` keeps unknown labels):\n\n{}",
            dropped.join("\n")
        );
    }
}

fn bucket_rows(s: &mut String, buckets: &[Bucket]) {
    let _ = writeln!(s, "| S_match | runs | SR [95% CI] |\n|---|---:|---:|");
    for b in buckets {
        let close = if b.hi >= 1.0 { "]" } else { ")" };
        let _ = writeln!(s, "| [{:.2}, {:.2}{close} | {} | {} |", b.lo, b.hi, b.sr.n, rate_ci(&b.sr));
    }
}

fn buckets(s: &mut String, a: &Analysis) {
    if !a.smatch_buckets.iter().any(|b| b.sr.n > 0) {
        return;
    }
    match a.bucket_planners.as_slice() {
        // Summaries written before the planners were recorded.
        [] => {
            let _ = writeln!(s, "\n## SR by S_match bucket (bound retention arms pooled)\n");
        }
        [one] => {
            let _ = writeln!(s, "\n## SR by S_match bucket (bound retention arms pooled; planner `{one}`)\n");
        }
        many => {
            let names: Vec<String> = many.iter().map(|p| format!("`{p}`")).collect();
            let _ = writeln!(
                s,
                "\n## SR by S_match bucket (bound retention arms of {} planners pooled: {})\n\n\
                 The pooled arms differ in planner: the pooled rows mix them; each planner's own buckets follow.\n",
                many.len(),
                names.join(", ")
            );
        }
    }
    bucket_rows(s, &a.smatch_buckets);
    for g in &a.smatch_buckets_by_planner {
        let _ = writeln!(s, "\nPlanner `{}` alone:\n", g.planner);
        bucket_rows(s, &g.buckets);
    }
}

fn failures(s: &mut String, a: &Analysis) {
    let mut lines: Vec<String> = a
        .arms
        .iter()
        .filter(|x| x.all_failed())
        .map(|x| {
            format!(
                "- `{}` failed in every episode ({}/{}): left out of the curves and figures",
                x.name, x.failed, x.runs
            )
        })
        .collect();
    lines.extend(a.arms.iter().flat_map(|x| x.failure_examples.iter().map(move |f| format!("- `{}`: {f}", x.name))));
    if !lines.is_empty() {
        let _ = writeln!(s, "\n## Failures\n\n{}", lines.join("\n"));
    }
}
