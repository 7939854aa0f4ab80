//! The report's CSV files. A value that does not exist (the rate of an empty bucket, the
//! metrics of an arm whose every run failed) is an empty field, never a number.

use std::fmt::Write;

use crate::analysis::stats::Rate;
use crate::analysis::{Analysis, DRIFT, RETENTION};

pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// `value,lo,hi` of a rate, three empty fields when it has no trials.
fn rate_fields(r: &Rate) -> String {
    if r.n == 0 { ",,".to_string() } else { format!("{},{},{}", r.value, r.lo, r.hi) }
}

/// One row per arm. An arm whose every run failed has its metric fields empty.
pub fn arms_csv(a: &Analysis) -> String {
    let mut s = String::from(
        "arm,base,role,planner,retention,target_iou,runs,sr,sr_lo,sr_hi,osr,spl,spl_ref,ne_m,oracle_error_m,tl_m,ndtw,sdtw,cls,steps,s_obj,s_edge,s_match,planner_calls_per_step,llm_calls,prompt_tokens,completion_tokens,cache_hits,fallbacks,unmapped_detections,failed,audited_retention,audited_precision,audited_matched_iou,fp_per_viewpoint,aspect_factor,card_retention,card_target_iou,miss_order,unscored_runs,empty_time_nodes\n",
    );
    for x in &a.arms {
        let q = &x.summary;
        let ctl = |k: &str| x.controls.get(k).map_or(String::new(), |v| v.to_string());
        let card = |k: &str| x.card.get(k).map_or(String::new(), |v| v.to_string());
        // The in-loop audit (real arms, or every arm with `audit_perception`).
        let audit = x.perception.as_ref().map_or(",,,,".to_string(), |m| {
            format!("{},{},{},{},{}", m.retention, m.precision, m.matched_iou, m.fp_per_viewpoint, m.aspect_factor)
        });
        // 16 fields, sr to s_match.
        let metrics = if x.has_results() {
            format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                rate_fields(&x.sr),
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
            )
        } else {
            ",".repeat(15)
        };
        let _ = writeln!(
            s,
            "{},{},{:?},{},{},{},{},{metrics},{},{},{},{},{},{},{},{},{audit},{},{},{},{},{}",
            csv_field(&x.name),
            csv_field(&x.base),
            x.role,
            csv_field(&x.planner_label),
            ctl(RETENTION),
            ctl(DRIFT),
            x.runs,
            x.planner.calls_per_step,
            x.planner.llm_calls,
            x.planner.prompt_tokens,
            x.planner.completion_tokens,
            x.planner.cache_hits,
            x.planner.fallbacks,
            x.perception.as_ref().map_or(String::new(), |m| m.unmapped.to_string()),
            x.failed,
            card(RETENTION),
            card(DRIFT),
            x.miss_order.as_deref().map(csv_field).unwrap_or_default(),
            x.unscored,
            x.empty_time_nodes
        );
    }
    s
}

/// One row per arm and scan.
pub fn scenes_csv(a: &Analysis) -> String {
    let mut s = String::from("arm,scan,episodes,sr,sr_lo,sr_hi,spl\n");
    for x in &a.arms {
        for (scan, v) in &x.by_scene {
            let _ = writeln!(s, "{},{},{},{},{}", csv_field(&x.name), scan, v.episodes, rate_fields(&v.sr), v.spl);
        }
    }
    s
}

/// One row per curve point.
pub fn curves_csv(a: &Analysis) -> String {
    let mut s = String::from("control,base,role,planner,arm,x,sr,sr_lo,sr_hi,osr,spl,s_match\n");
    for c in a.retention.iter().chain(&a.drift) {
        for p in &c.points {
            let _ = writeln!(
                s,
                "{},{},{:?},{},{},{},{},{},{},{}",
                c.control,
                csv_field(&c.base),
                c.role,
                csv_field(&c.planner),
                csv_field(&p.arm),
                p.x,
                rate_fields(&p.sr),
                p.osr.value,
                p.spl,
                p.s_match
            );
        }
    }
    s
}

/// One row per S_match bucket: the pooled buckets (planner `all`), then each planner's own
/// when the pooled arms differ in planner. An empty bucket has empty rate fields.
pub fn buckets_csv(a: &Analysis) -> String {
    let mut s = String::from("planner,lo,hi,runs,sr,sr_lo,sr_hi,mean_s_match\n");
    let pooled = match a.bucket_planners.as_slice() {
        [one] => one.as_str(),
        _ => "all",
    };
    let groups = std::iter::once((pooled, &a.smatch_buckets))
        .chain(a.smatch_buckets_by_planner.iter().map(|g| (g.planner.as_str(), &g.buckets)));
    for (planner, buckets) in groups {
        for b in buckets {
            let mean = if b.sr.n == 0 { String::new() } else { b.mean_s_match.to_string() };
            let _ = writeln!(s, "{},{},{},{},{},{mean}", csv_field(planner), b.lo, b.hi, b.sr.n, rate_fields(&b.sr));
        }
    }
    s
}
