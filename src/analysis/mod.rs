//! The paper's analyses of a finished run, per arm and across the sweeps.
//!
//! - Per arm: SR, OSR, SPL, NE, TL, nDTW, SDTW, CLS with Wilson 95% intervals on the rates;
//!   mean S_obj, S_edge and S_match against the ideal graph; planner statistics; failures; a
//!   per-scene breakdown.
//! - Retention curves (arms whose plugins declare a control of [`Quantity::Retention`], see
//!   [`controls`]): rho -> SR, rho -> S_match with a least-squares line and R^2 (over arm means
//!   and over episodes), and S_match -> SR by buckets pooled over the retention arms.
//! - Drift curves (control of [`Quantity::Iou`]): phi -> SR.
//! - Saturation: the smallest sweep value whose SR interval overlaps the best arm's interval.
//! - Planners: every arm carries the label of its planner ([`planner`]); the S_match buckets
//!   pool arms of different planners only alongside each planner's own buckets, and say so.
//! - Sweeps of other parameters ([`sweeps`]): SR vs one swept key (`core_k`, false
//!   positives), SR per cell of two swept keys (rho x false positives, phi x aspect).
//! - The explained gap ([`gap`]): each audited real arm's SR predicted from an audited bound grid
//!   of retention, IoU, false positives and aspect at the arm's measured values.
//! - Arms whose every episode failed are reported as failed and left out of the curves: their
//!   rates and scores describe no navigation.

pub mod controls;
mod curves;
pub mod gap;
pub mod interp;
pub mod paired;
pub mod planner;
pub mod stats;
pub mod sweeps;
pub mod verdicts;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use vlnbound_core::metrics::Summary;
use vlnbound_plugin_host::Quantity;

pub use controls::{DRIFT, Declarations, RETENTION, curve_key};
pub use curves::{Bucket, Curve, CurvePoint, PlannerBuckets};
pub use gap::{ExplainedGap, Factor, GapRow};
use stats::{Rate, mean};
pub use sweeps::{GridCell, SweepCurve, SweepGrid};

use crate::config::{ArmSpec, Experiment, Role};
use crate::run::ResultRecord;

/// Planner statistics of an arm.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlannerStats {
    /// Planner calls per episode.
    pub calls_per_episode: f64,
    /// Planner calls per time node (the slow/fast trigger rate).
    pub calls_per_step: f64,
    /// LLM requests sent.
    pub llm_calls: u64,
    /// Answers served from the cache.
    pub cache_hits: u64,
    /// Prompt tokens.
    pub prompt_tokens: u64,
    /// Completion tokens.
    pub completion_tokens: u64,
    /// Prompt tokens per LLM request.
    pub prompt_tokens_per_call: f64,
    /// Planner calls that fell back.
    pub fallbacks: u64,
}

/// SR and SPL of an arm on one scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneSummary {
    /// Episodes.
    pub episodes: usize,
    /// Success rate with interval.
    pub sr: Rate,
    /// Mean SPL.
    pub spl: f64,
}

/// Everything about one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSummary {
    /// Arm name.
    pub name: String,
    /// Arm name in the file.
    pub base: String,
    /// Bound or real.
    pub role: Role,
    /// The planner it runs ([`planner::arm_planner_labels`]); empty in summaries written before
    /// it was recorded.
    #[serde(default)]
    pub planner_label: String,
    /// The planner and its mode ([`planner::planner_mode`]: `landmark grounded`); empty in
    /// summaries written before it was recorded.
    #[serde(default)]
    pub planner_mode: String,
    /// Control values of this arm by curve key ([`RETENTION`], [`DRIFT`]).
    pub controls: BTreeMap<String, f64>,
    /// Its swept values by key ([`sweeps::swept_number`]); empty when a swept value is not a
    /// number or boolean, or in summaries written before it was recorded.
    #[serde(default)]
    pub swept: BTreeMap<String, f64>,
    /// Episode runs (episodes x seeds).
    pub runs: usize,
    /// R2R metrics.
    pub summary: Summary,
    /// Success rate with its Wilson interval.
    pub sr: Rate,
    /// Oracle success rate with its Wilson interval.
    pub osr: Rate,
    /// Mean S_obj over the runs that did not fail (a failed run has no graph to score).
    pub s_obj: f64,
    /// Mean S_edge over the runs that did not fail.
    pub s_edge: f64,
    /// Mean S_match over the runs that did not fail.
    pub s_match: f64,
    /// SR of each seed, in seed order.
    pub sr_by_seed: Vec<f64>,
    /// SR on each replicate synthetic world, by world seed (empty for one world or R2R).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sr_by_world: BTreeMap<u64, Rate>,
    /// The model card's offline proxies of a real arm (`retention` = AP@25, `target_iou` =
    /// instance box IoU), for the secondary markers.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub card: BTreeMap<String, f64>,
    /// The order in which a masking stage drops objects (its `order` parameter:
    /// `instruction-first`, `random`, `distance`), when the arm has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub miss_order: Option<String>,
    /// Runs whose ideal graph held nothing to perceive (no S_match: left out of its means).
    #[serde(default)]
    pub unscored: usize,
    /// Time nodes whose ideal set was empty, summed over the scored runs ("time nodes with
    /// nothing to perceive").
    #[serde(default)]
    pub empty_time_nodes: u64,
    /// Episodes that failed in a module, with the first reasons.
    pub failed: usize,
    /// Up to five distinct failure reasons.
    pub failure_examples: Vec<String>,
    /// Planner statistics.
    pub planner: PlannerStats,
    /// Per-scan breakdown.
    pub by_scene: BTreeMap<String, SceneSummary>,
    /// Perception measured against the ideal observation, when the arm was audited.
    #[serde(default)]
    pub perception: Option<MeasuredPerception>,
}

impl ArmSummary {
    /// Whether the arm ran and every one of its runs failed in a module: its metrics describe
    /// no navigation, and the reports show it as failed.
    pub fn all_failed(&self) -> bool {
        self.runs > 0 && self.failed == self.runs
    }

    /// Whether at least one run finished without failing (the arm has metrics to show).
    pub fn has_results(&self) -> bool {
        self.runs > self.failed
    }
}

/// An arm's perception audit ([`vlnbound_agent::episode::audit`]) over its finished runs: where a
/// real detector sits on the simulated studies' axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredPerception {
    /// Measured retention: ideal objects matched at IoU >= 0.25 over ideal objects.
    pub retention: f64,
    /// Matched detections over detections (what retention does not model: false positives).
    pub precision: f64,
    /// Measured IoU: the instance IoU (best same-label IoU per ideal object) averaged.
    pub iou: f64,
    /// Ideal objects summed over time nodes.
    pub ideal: u64,
    /// Mapped detections summed over time nodes.
    pub detections: u64,
    /// Detections the vocabulary mapper dropped (no navigation term for the label), summed over
    /// time nodes; `detections + unmapped` is what perception returned.
    #[serde(default)]
    pub unmapped: u64,
    /// The same by label as perception gave it.
    #[serde(default)]
    pub unmapped_labels: BTreeMap<String, u64>,
    /// Ideal objects matched at IoU >= 0.25, summed over time nodes.
    #[serde(default)]
    pub matched: u64,
    /// Audited time nodes (one viewpoint each).
    #[serde(default)]
    pub time_nodes: u64,
    /// Unmatched detections (false positives) per time node.
    #[serde(default)]
    pub fp_per_viewpoint: f64,
    /// Mean IoU of the matched objects (`iou_sum / matched`): localisation apart from misses,
    /// which [`MeasuredPerception::iou`] counts as 0.
    #[serde(default)]
    pub matched_iou: f64,
    /// The aspect error of the matched boxes as a one-axis stretch at fixed volume
    /// ([`vlnbound_agent::episode::audit::aspect_factor`]); 1 for true proportions.
    #[serde(default = "one")]
    pub aspect_factor: f64,
}

fn one() -> f64 {
    1.0
}

impl MeasuredPerception {
    /// The audit of `recs` that carry one (failed runs left out), `None` when none does.
    fn of(recs: &[&ResultRecord]) -> Option<Self> {
        let audited: Vec<_> = recs
            .iter()
            .filter(|r| !r.failed())
            .filter_map(|r| r.perception.as_ref().map(|a| (a, r.time_nodes)))
            .collect();
        if audited.is_empty() {
            return None;
        }
        let time_nodes: u64 = audited.iter().map(|(_, t)| u64::from(*t)).sum();
        let audits: Vec<_> = audited.into_iter().map(|(a, _)| a).collect();
        let aspect_log_sum: f64 = audits.iter().map(|a| a.aspect_log_sum).sum();
        let ideal: u64 = audits.iter().map(|a| a.ideal as u64).sum();
        let detections: u64 = audits.iter().map(|a| a.detections as u64).sum();
        let matched: u64 = audits.iter().map(|a| a.matched_25 as u64).sum();
        let iou_sum: f64 = audits.iter().map(|a| a.iou_sum).sum();
        let ratio = |a: f64, b: u64| if b == 0 { 0.0 } else { a / b as f64 };
        let mut unmapped_labels: BTreeMap<String, u64> = BTreeMap::new();
        for (label, n) in audits.iter().flat_map(|a| &a.unmapped) {
            *unmapped_labels.entry(label.clone()).or_default() += u64::from(*n);
        }
        Some(Self {
            retention: ratio(matched as f64, ideal),
            precision: ratio(matched as f64, detections),
            iou: ratio(iou_sum, ideal),
            ideal,
            detections,
            unmapped: unmapped_labels.values().sum(),
            unmapped_labels,
            matched,
            time_nodes,
            fp_per_viewpoint: ratio(detections.saturating_sub(matched) as f64, time_nodes),
            matched_iou: ratio(iou_sum, matched),
            aspect_factor: vlnbound_agent::episode::audit::aspect_factor(ratio(aspect_log_sum, matched)),
        })
    }
}

/// The analyses of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// Experiment name.
    pub experiment: String,
    /// Episodes per arm and seed.
    pub episodes: usize,
    /// Hash of the episode list.
    pub episode_hash: String,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// Per arm, in config order.
    pub arms: Vec<ArmSummary>,
    /// Curves over retention ([`RETENTION`]), one per arm base name.
    pub retention: Vec<Curve>,
    /// Curves over box IoU ([`DRIFT`]), one per arm base name.
    pub drift: Vec<Curve>,
    /// S_match -> SR buckets pooled over the bound retention arms.
    pub smatch_buckets: Vec<Bucket>,
    /// The planners of the arms pooled in [`Analysis::smatch_buckets`], in arm order.
    #[serde(default)]
    pub bucket_planners: Vec<String>,
    /// With more than one planner in [`Analysis::bucket_planners`]: each planner's own buckets.
    #[serde(default)]
    pub smatch_buckets_by_planner: Vec<PlannerBuckets>,
    /// SR vs one swept key, per bound arm base not on a retention or drift curve.
    #[serde(default)]
    pub sweeps: Vec<SweepCurve>,
    /// SR per cell, per bound arm base with two swept keys.
    #[serde(default)]
    pub grids: Vec<SweepGrid>,
    /// The real arms' SR predicted from an audited bound grid, when the run has both.
    #[serde(default)]
    pub gap: Option<ExplainedGap>,
    /// Replicate worlds the run pooled (empty for one world or R2R).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub worlds: Vec<u64>,
    /// Paired comparisons of arms on identical episodes and the verdicts resting on them.
    #[serde(default)]
    pub paired: verdicts::PairedAnalysis,
}

impl Analysis {
    /// The distinct planner labels of the arms, in arm order.
    pub fn planner_labels(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for a in &self.arms {
            if !out.contains(&a.planner_label.as_str()) {
                out.push(&a.planner_label);
            }
        }
        out
    }
}

/// Analyses `records` (any order) of `exp`, with the control variables its plugins declare
/// ([`Declarations::discover`]). Episodes that failed in a module count as failures in the
/// rates but are left out of the S_match means, fits and buckets (they have no graph).
pub fn analyse(exp: &Experiment, records: &[&ResultRecord], episodes: usize, episode_hash: &str) -> Analysis {
    analyse_with(exp, &Declarations::discover(exp), records, episodes, episode_hash)
}

/// [`analyse`] with the plugins' control declarations given.
pub fn analyse_with(
    exp: &Experiment,
    declarations: &Declarations,
    records: &[&ResultRecord],
    episodes: usize,
    episode_hash: &str,
) -> Analysis {
    // Replicates are worth a per-world breakdown only when there are several.
    let worlds = match exp.dataset.worlds() {
        w if w.len() > 1 => w,
        _ => Vec::new(),
    };
    let mut by_arm: BTreeMap<&str, Vec<&ResultRecord>> = BTreeMap::new();
    for &r in records {
        by_arm.entry(r.arm.as_str()).or_default().push(r);
    }
    let arms: Vec<ArmSummary> = exp
        .arms
        .iter()
        .zip(planner::arm_planner_labels(exp))
        .map(|(a, label)| {
            let recs = by_arm.get(a.name.as_str()).map(Vec::as_slice).unwrap_or(&[]);
            let mut summary = arm_summary(a, label, declarations.arm_controls(a), recs, &exp.seeds, &worlds);
            summary.planner_mode = planner::planner_mode(planner::planner_of(exp, a));
            summary
        })
        .collect();
    let mut retention = curves::curves(&arms, Quantity::Retention);
    curves::fit_episodes(&mut retention, records);
    retention.extend(curves::measured(&arms, Quantity::Retention));
    let mut drift = curves::curves(&arms, Quantity::Iou);
    drift.extend(curves::measured(&arms, Quantity::Iou));
    // Only arms on a retention curve: a base that shares rho across its arms sweeps something
    // else (false positives) that moves SR at the same S_match.
    let on_retention = |a: &ArmSummary| retention.iter().any(|c| c.base == a.base);
    let pooled_arms: Vec<&ArmSummary> = arms
        .iter()
        .filter(|a| a.role == Role::Bound && a.has_results() && curves::is_pure(a, RETENTION) && on_retention(a))
        .collect();
    let pooled_of = |keep: &dyn Fn(&ArmSummary) -> bool| -> Vec<&ResultRecord> {
        records
            .iter()
            .copied()
            .filter(|r| !r.failed() && r.scores.scored && pooled_arms.iter().any(|a| a.name == r.arm && keep(a)))
            .collect()
    };
    let smatch_buckets = curves::buckets(&pooled_of(&|_| true), &exp.smatch_buckets);
    // The swept keys each base's plugins declare as controls, to lay a 2-D grid along them.
    let mut control_keys: BTreeMap<String, std::collections::BTreeSet<String>> = BTreeMap::new();
    for a in &exp.arms {
        let declared = a.stages.iter().filter_map(|s| declarations.get(&s.plugin)).map(|c| c.param.clone());
        control_keys.entry(a.base.clone()).or_default().extend(declared.filter(|p| a.swept.contains_key(p)));
    }
    let on_curves: Vec<&Curve> = retention.iter().chain(&drift).collect();
    let (sweeps, grids) = sweeps::sweeps(&arms, &on_curves, &control_keys);
    let gap = gap::explained_gap(&arms);
    let paired = verdicts::analyse(exp, &arms, &retention, &drift, records);
    let mut bucket_planners: Vec<String> = Vec::new();
    for a in &pooled_arms {
        if !bucket_planners.contains(&a.planner_label) {
            bucket_planners.push(a.planner_label.clone());
        }
    }
    // Buckets pooled over planners hide which planner a success is owed to: each planner's own
    // buckets go alongside.
    let smatch_buckets_by_planner = if bucket_planners.len() > 1 {
        bucket_planners
            .iter()
            .map(|p| PlannerBuckets {
                planner: p.clone(),
                buckets: curves::buckets(&pooled_of(&|a| a.planner_label == *p), &exp.smatch_buckets),
            })
            .collect()
    } else {
        Vec::new()
    };
    Analysis {
        experiment: exp.name.clone(),
        episodes,
        episode_hash: episode_hash.to_string(),
        seeds: exp.seeds.clone(),
        arms,
        retention,
        drift,
        smatch_buckets,
        bucket_planners,
        smatch_buckets_by_planner,
        sweeps,
        grids,
        gap,
        worlds,
        paired,
    }
}

fn arm_summary(
    spec: &ArmSpec,
    planner_label: String,
    controls: BTreeMap<String, f64>,
    recs: &[&ResultRecord],
    seeds: &[u64],
    worlds: &[u64],
) -> ArmSummary {
    let summary = Summary::of(recs.iter().map(|r| &r.metrics));
    let k = recs.iter().filter(|r| r.metrics.success).count();
    let ko = recs.iter().filter(|r| r.metrics.oracle_success).count();
    let sr_by_seed = seeds
        .iter()
        .map(|s| {
            let of_seed: Vec<_> = recs.iter().filter(|r| r.seed == *s).collect();
            let n = of_seed.len();
            if n == 0 { 0.0 } else { of_seed.iter().filter(|r| r.metrics.success).count() as f64 / n as f64 }
        })
        .collect();
    let mut failure_examples: Vec<String> = Vec::new();
    for r in recs.iter().filter(|r| r.failed()) {
        if let Some(f) = &r.failure
            && failure_examples.len() < 5
            && !failure_examples.contains(f)
        {
            failure_examples.push(f.clone());
        }
    }
    let time_nodes: u64 = recs.iter().map(|r| r.time_nodes as u64).sum();
    let calls: u64 = recs.iter().map(|r| r.planner_calls as u64).sum();
    let llm_calls: u64 = recs.iter().map(|r| r.usage.llm_calls as u64).sum();
    let prompt_tokens: u64 = recs.iter().map(|r| r.usage.prompt_tokens).sum();
    let planner = PlannerStats {
        calls_per_episode: if recs.is_empty() { 0.0 } else { calls as f64 / recs.len() as f64 },
        calls_per_step: if time_nodes == 0 { 0.0 } else { calls as f64 / time_nodes as f64 },
        llm_calls,
        cache_hits: recs.iter().map(|r| r.usage.cache_hits as u64).sum(),
        prompt_tokens,
        completion_tokens: recs.iter().map(|r| r.usage.completion_tokens).sum(),
        prompt_tokens_per_call: if llm_calls == 0 { 0.0 } else { prompt_tokens as f64 / llm_calls as f64 },
        fallbacks: recs.iter().map(|r| r.fallbacks as u64).sum(),
    };
    let mut scenes: BTreeMap<String, Vec<&ResultRecord>> = BTreeMap::new();
    for r in recs {
        scenes.entry(r.scan.clone()).or_default().push(r);
    }
    let by_scene = scenes
        .into_iter()
        .map(|(scan, rs)| {
            let k = rs.iter().filter(|r| r.metrics.success).count();
            let s = SceneSummary {
                episodes: rs.len(),
                sr: Rate::new(k, rs.len()),
                spl: mean(rs.iter().map(|r| r.metrics.spl)),
            };
            (scan, s)
        })
        .collect();
    let sr_by_world = worlds
        .iter()
        .map(|w| {
            let of_world: Vec<_> =
                recs.iter().filter(|r| crate::run::synthetic::world_of_scan(&r.scan) == Some(*w)).collect();
            (*w, Rate::new(of_world.iter().filter(|r| r.metrics.success).count(), of_world.len()))
        })
        .collect();
    // A run with nothing to perceive has no S_match (the ideal graph is empty): left out.
    let finished: Vec<&ResultRecord> = recs.iter().copied().filter(|r| !r.failed()).collect();
    let scored: Vec<&ResultRecord> = finished.iter().copied().filter(|r| r.scores.scored).collect();
    ArmSummary {
        name: spec.name.clone(),
        base: spec.base.clone(),
        role: spec.role,
        planner_label,
        planner_mode: String::new(),
        controls,
        swept: numeric_sweep(spec),
        runs: recs.len(),
        summary,
        sr: Rate::new(k, recs.len()),
        osr: Rate::new(ko, recs.len()),
        s_obj: mean(scored.iter().map(|r| r.scores.s_obj)),
        s_edge: mean(scored.iter().map(|r| r.scores.s_edge)),
        s_match: mean(scored.iter().map(|r| r.scores.s_match)),
        sr_by_seed,
        sr_by_world,
        card: spec.card.clone(),
        miss_order: spec.stages.iter().find_map(|st| {
            match st.params.get("order").and_then(serde_json::Value::as_str) {
                Some(order) => Some(order.to_string()),
                // The masking plugin's declared default.
                None => (st.plugin == "ideal-masking").then(|| "instruction-first".to_string()),
            }
        }),
        unscored: finished.len() - scored.len(),
        empty_time_nodes: scored.iter().map(|r| u64::from(r.scores.empty_time_nodes)).sum(),
        failed: recs.iter().filter(|r| r.failed()).count(),
        failure_examples,
        planner,
        by_scene,
        perception: MeasuredPerception::of(recs),
    }
}

/// The swept values of `spec` as numbers, empty when one is neither a number nor a boolean.
fn numeric_sweep(spec: &ArmSpec) -> BTreeMap<String, f64> {
    spec.swept
        .iter()
        .map(|(k, v)| sweeps::swept_number(v).map(|x| (k.clone(), x)))
        .collect::<Option<_>>()
        .unwrap_or_default()
}

#[cfg(test)]
mod tests;
