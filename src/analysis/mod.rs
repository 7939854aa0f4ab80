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

pub mod controls;
mod curves;
pub mod stats;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use vlnbound_core::metrics::Summary;
use vlnbound_plugin_host::Quantity;

pub use controls::{DRIFT, Declarations, RETENTION, curve_key};
pub use curves::{Bucket, Curve, CurvePoint};
use stats::{Rate, mean};

use crate::config::{Experiment, Role};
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
    /// Control values of this arm by curve key ([`RETENTION`], [`DRIFT`]).
    pub controls: BTreeMap<String, f64>,
    /// Episode runs (episodes x seeds).
    pub runs: usize,
    /// R2R metrics.
    pub summary: Summary,
    /// Success rate with its Wilson interval.
    pub sr: Rate,
    /// Oracle success rate with its Wilson interval.
    pub osr: Rate,
    /// Mean S_obj.
    pub s_obj: f64,
    /// Mean S_edge.
    pub s_edge: f64,
    /// Mean S_match.
    pub s_match: f64,
    /// SR of each seed, in seed order.
    pub sr_by_seed: Vec<f64>,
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

/// An arm's perception audit ([`vlnbound_agent::episode::audit`]) over its finished runs: where a
/// real detector sits on the simulated studies' axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
}

impl MeasuredPerception {
    /// The audit of `recs` that carry one (failed runs left out), `None` when none does.
    fn of(recs: &[&ResultRecord]) -> Option<Self> {
        let audits: Vec<_> = recs.iter().filter(|r| !r.failed()).filter_map(|r| r.perception).collect();
        if audits.is_empty() {
            return None;
        }
        let ideal: u64 = audits.iter().map(|a| a.ideal as u64).sum();
        let detections: u64 = audits.iter().map(|a| a.detections as u64).sum();
        let matched: u64 = audits.iter().map(|a| a.matched_25 as u64).sum();
        let iou_sum: f64 = audits.iter().map(|a| a.iou_sum).sum();
        let ratio = |a: f64, b: u64| if b == 0 { 0.0 } else { a / b as f64 };
        Some(Self {
            retention: ratio(matched as f64, ideal),
            precision: ratio(matched as f64, detections),
            iou: ratio(iou_sum, ideal),
            ideal,
            detections,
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
}

/// Analyses `records` (any order) of `exp`, with the control variables its plugins declare
/// ([`Declarations::discover`]). Episodes that failed in a module count as failures in the
/// rates but are left out of the S_match fits and buckets (they have no graph).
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
    let mut by_arm: BTreeMap<&str, Vec<&ResultRecord>> = BTreeMap::new();
    for &r in records {
        by_arm.entry(r.arm.as_str()).or_default().push(r);
    }
    let arms: Vec<ArmSummary> = exp
        .arms
        .iter()
        .map(|a| {
            let recs = by_arm.get(a.name.as_str()).map(Vec::as_slice).unwrap_or(&[]);
            arm_summary(&a.name, &a.base, a.role, declarations.arm_controls(a), recs, &exp.seeds)
        })
        .collect();
    let mut retention = curves::curves(&arms, Quantity::Retention);
    curves::fit_episodes(&mut retention, records);
    retention.extend(curves::measured(&arms, Quantity::Retention));
    let mut drift = curves::curves(&arms, Quantity::Iou);
    drift.extend(curves::measured(&arms, Quantity::Iou));
    let pooled: Vec<&ResultRecord> = records
        .iter()
        .copied()
        .filter(|r| {
            !r.failed()
                && arms.iter().any(|a| a.name == r.arm && a.role == Role::Bound && curves::is_pure(a, RETENTION))
        })
        .collect();
    let smatch_buckets = curves::buckets(&pooled, &exp.smatch_buckets);
    Analysis {
        experiment: exp.name.clone(),
        episodes,
        episode_hash: episode_hash.to_string(),
        seeds: exp.seeds.clone(),
        arms,
        retention,
        drift,
        smatch_buckets,
    }
}

fn arm_summary(
    name: &str,
    base: &str,
    role: Role,
    controls: BTreeMap<String, f64>,
    recs: &[&ResultRecord],
    seeds: &[u64],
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
    ArmSummary {
        name: name.to_string(),
        base: base.to_string(),
        role,
        controls,
        runs: recs.len(),
        summary,
        sr: Rate::new(k, recs.len()),
        osr: Rate::new(ko, recs.len()),
        s_obj: mean(recs.iter().map(|r| r.scores.s_obj)),
        s_edge: mean(recs.iter().map(|r| r.scores.s_edge)),
        s_match: mean(recs.iter().map(|r| r.scores.s_match)),
        sr_by_seed,
        failed: recs.iter().filter(|r| r.failed()).count(),
        failure_examples,
        planner,
        by_scene,
        perception: MeasuredPerception::of(recs),
    }
}

#[cfg(test)]
mod tests;
