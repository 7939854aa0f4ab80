//! Text forms of the analyses: the terminal table, Markdown, CSV.

use std::fmt::Write;

use crate::analysis::{Analysis, DRIFT, RETENTION};
use crate::config::Role;
use crate::run::RunManifest;

/// The per-arm table printed after a run (rates x100, distances in metres).
pub fn table(a: &Analysis) -> String {
    let mut s = String::new();
    let w = a.arms.iter().map(|x| x.name.len()).max().unwrap_or(3).max(3);
    let _ = writeln!(
        s,
        "{:<w$}  {:>5}  {:>16}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>5}  {:>7}  {:>6}  {:>5}",
        "arm", "runs", "SR [95% CI]", "OSR", "SPL", "NE", "TL", "nDTW", "SDTW", "CLS", "S_match", "plan/t", "fail"
    );
    for x in &a.arms {
        let m = &x.summary;
        let _ = writeln!(
            s,
            "{:<w$}  {:>5}  {:>5.1} [{:>4.1},{:>4.1}]  {:>5.1}  {:>5.1}  {:>5.2}  {:>5.2}  {:>5.1}  {:>5.1}  {:>5.1}  {:>7.3}  {:>6.2}  {:>5}",
            x.name,
            x.runs,
            100.0 * x.sr.value,
            100.0 * x.sr.lo,
            100.0 * x.sr.hi,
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
    s
}

/// The Markdown summary of a run.
pub fn markdown(a: &Analysis, m: &RunManifest, figures: &[&str]) -> String {
    let mut s = String::new();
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
    let _ = writeln!(s, "## Arms\n\nRates x100 with Wilson 95% intervals; NE and TL in metres.\n");
    let _ = writeln!(
        s,
        "| arm | runs | SR [95% CI] | OSR | SPL | NE | TL | nDTW | SDTW | CLS | S_obj | S_edge | S_match | planner calls / step | failed |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for x in &a.arms {
        let q = &x.summary;
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} [{:.1}, {:.1}] | {:.1} | {:.1} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.3} | {:.3} | {:.3} | {:.2} | {} |",
            x.name,
            x.runs,
            100.0 * x.sr.value,
            100.0 * x.sr.lo,
            100.0 * x.sr.hi,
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
    for (title, curves) in [("Retention (slow planner)", &a.retention), ("Drift (fast navigator)", &a.drift)] {
        if curves.is_empty() {
            continue;
        }
        let _ = writeln!(s, "\n## {title}\n");
        for c in curves.iter() {
            if c.role == Role::Real && c.saturation.is_none() {
                let at: Vec<String> = c
                    .points
                    .iter()
                    .map(|p| format!("`{}` at {:.3} (SR {:.1})", p.arm, p.x, 100.0 * p.sr.value))
                    .collect();
                let _ = writeln!(
                    s,
                    "- `{}` (real, measured {}): {}",
                    c.base,
                    if c.control == RETENTION { "retention" } else { "IoU" },
                    at.join(", ")
                );
                continue;
            }
            let sat = c.saturation.map_or("-".to_string(), |v| format!("{v}"));
            let _ = write!(s, "- `{}` ({:?}): saturation at {} = {sat}", c.base, c.role, c.control);
            if let Some(f) = c.smatch_fit_means.filter(|f| f.y_constant) {
                let _ = write!(s, "; S_match constant at {:.3} (no fit)", f.intercept);
            } else if let Some(f) = c.smatch_fit_means {
                let _ = write!(s, "; S_match = {:.3} x {:+.3} (R^2 {:.3} over arm means", f.slope, f.intercept, f.r2);
                if let Some(g) = c.smatch_fit_episodes {
                    let _ = write!(s, ", {:.3} over {} episode runs", g.r2, g.n);
                }
                let _ = write!(s, ")");
            }
            let _ = writeln!(s);
        }
    }
    s.push_str(&paper_tables(a));
    let audited: Vec<_> = a.arms.iter().filter_map(|x| x.perception.map(|m| (x, m))).collect();
    if !audited.is_empty() {
        let _ = writeln!(
            s,
            "\n## Perception measured against the ideal observation\n\nRetention: ideal objects matched by a same-label detection at IoU >= 0.25 (one to one); \
             precision: matched detections over detections; IoU: the best same-label IoU per ideal object, averaged. \
             Real arms sit on the retention and drift curves at these values.\n\n\
             | arm | runs | SR [95% CI] | measured retention | precision | measured IoU | S_match | detections / ideal |\n|---|---:|---:|---:|---:|---:|---:|---:|"
        );
        for (x, m) in audited {
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} [{:.1}, {:.1}] | {:.3} | {:.3} | {:.3} | {:.3} | {} / {} |",
                x.name,
                x.runs,
                100.0 * x.sr.value,
                100.0 * x.sr.lo,
                100.0 * x.sr.hi,
                m.retention,
                m.precision,
                m.iou,
                x.s_match,
                m.detections,
                m.ideal
            );
        }
    }
    if a.smatch_buckets.iter().any(|b| b.sr.n > 0) {
        let _ = writeln!(
            s,
            "\n## SR by S_match bucket (bound retention arms pooled)\n\n| S_match | runs | SR [95% CI] |\n|---|---:|---:|"
        );
        for b in &a.smatch_buckets {
            let _ = writeln!(
                s,
                "| [{:.2}, {:.2}{} | {} | {:.1} [{:.1}, {:.1}] |",
                b.lo,
                b.hi,
                if b.hi >= 1.0 { "]" } else { ")" },
                b.sr.n,
                100.0 * b.sr.value,
                100.0 * b.sr.lo,
                100.0 * b.sr.hi
            );
        }
    }
    let failures: Vec<String> =
        a.arms.iter().flat_map(|x| x.failure_examples.iter().map(move |f| format!("- `{}`: {f}", x.name))).collect();
    if !failures.is_empty() {
        let _ = writeln!(s, "\n## Failures\n\n{}", failures.join("\n"));
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f}.png)");
        }
    }
    s
}

/// The paper's Tables II and III: per control, the bound rows (simulated perception at each
/// control value) and the detector rows (real arms at their measured proxy), with SR, OSR and
/// SPL. Empty unless a control has both.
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
        let _ = writeln!(
            s,
            "\n## {title}\n\nRates x100 with Wilson 95% intervals.\n\n| observation source | arm | {proxy} | SR [95% CI] | OSR [95% CI] | SPL |\n|---|---|---:|---:|---:|---:|"
        );
        let mut rows: Vec<(&str, &crate::analysis::CurvePoint)> = Vec::new();
        for c in &bound {
            rows.extend(c.points.iter().map(|p| ("ideal perception", p)));
        }
        let mut detectors: Vec<_> = real.iter().flat_map(|c| c.points.iter()).collect();
        detectors.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.arm.cmp(&q.arm)));
        rows.extend(detectors.into_iter().map(|p| ("detector", p)));
        for (source, p) in rows {
            let _ = writeln!(
                s,
                "| {source} | {} | {:.3} | {:.1} [{:.1}, {:.1}] | {:.1} [{:.1}, {:.1}] | {:.1} |",
                p.arm,
                p.x,
                100.0 * p.sr.value,
                100.0 * p.sr.lo,
                100.0 * p.sr.hi,
                100.0 * p.osr.value,
                100.0 * p.osr.lo,
                100.0 * p.osr.hi,
                100.0 * p.spl
            );
        }
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// One row per arm.
pub fn arms_csv(a: &Analysis) -> String {
    let mut s = String::from(
        "arm,base,role,retention,target_iou,runs,sr,sr_lo,sr_hi,osr,spl,spl_ref,ne_m,oracle_error_m,tl_m,ndtw,sdtw,cls,steps,s_obj,s_edge,s_match,planner_calls_per_step,llm_calls,prompt_tokens,completion_tokens,cache_hits,fallbacks,failed\n",
    );
    for x in &a.arms {
        let q = &x.summary;
        let ctl = |k: &str| x.controls.get(k).map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            s,
            "{},{},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_field(&x.name),
            csv_field(&x.base),
            x.role,
            ctl(RETENTION),
            ctl(DRIFT),
            x.runs,
            x.sr.value,
            x.sr.lo,
            x.sr.hi,
            x.osr.value,
            q.spl,
            q.spl_ref,
            q.nav_error_m,
            q.oracle_error_m,
            q.trajectory_length_m,
            q.ndtw,
            q.sdtw,
            q.cls,
            q.steps,
            x.s_obj,
            x.s_edge,
            x.s_match,
            x.planner.calls_per_step,
            x.planner.llm_calls,
            x.planner.prompt_tokens,
            x.planner.completion_tokens,
            x.planner.cache_hits,
            x.planner.fallbacks,
            x.failed
        );
    }
    s
}

/// One row per arm and scan.
pub fn scenes_csv(a: &Analysis) -> String {
    let mut s = String::from("arm,scan,episodes,sr,sr_lo,sr_hi,spl\n");
    for x in &a.arms {
        for (scan, v) in &x.by_scene {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{}",
                csv_field(&x.name),
                scan,
                v.episodes,
                v.sr.value,
                v.sr.lo,
                v.sr.hi,
                v.spl
            );
        }
    }
    s
}

/// One row per curve point.
pub fn curves_csv(a: &Analysis) -> String {
    let mut s = String::from("control,base,role,arm,x,sr,sr_lo,sr_hi,osr,spl,s_match\n");
    for c in a.retention.iter().chain(&a.drift) {
        for p in &c.points {
            let _ = writeln!(
                s,
                "{},{},{:?},{},{},{},{},{},{},{},{}",
                c.control,
                csv_field(&c.base),
                c.role,
                csv_field(&p.arm),
                p.x,
                p.sr.value,
                p.sr.lo,
                p.sr.hi,
                p.osr.value,
                p.spl,
                p.s_match
            );
        }
    }
    s
}

/// One row per S_match bucket.
pub fn buckets_csv(a: &Analysis) -> String {
    let mut s = String::from("lo,hi,runs,sr,sr_lo,sr_hi,mean_s_match\n");
    for b in &a.smatch_buckets {
        let _ = writeln!(s, "{},{},{},{},{},{},{}", b.lo, b.hi, b.sr.n, b.sr.value, b.sr.lo, b.sr.hi, b.mean_s_match);
    }
    s
}
