//! The per-episode result of a run, as one JSON line of `results.jsonl`.
//!
//! Architecture Invariant: a result line holds deterministic data only; latencies go to
//! `timing.jsonl`. Two runs of one config and seed give byte-identical `results.jsonl`.

use serde::{Deserialize, Serialize};
use vlnbound_agent::episode::StopBy;
use vlnbound_agent::episode::audit::PerceptionAudit;
use vlnbound_agent::{EpisodeOutcome, EpisodeRecord};
use vlnbound_core::metrics::EpisodeMetrics;
use vlnbound_core::modules::PlanUsage;
use vlnbound_core::{MatchScores, Prediction, Trajectory};

/// Identifies one episode run: arm, seed and instruction.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RunKey {
    /// Arm name (sweep values included).
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
}

/// One line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultRecord {
    /// Arm name.
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
    /// Scan id.
    pub scan: String,
    /// `stopped`, `max_steps`, `stuck` or `failed`.
    pub outcome: String,
    /// Why the episode failed (module and message), when it did.
    pub failure: Option<String>,
    /// Every viewpoint passed.
    pub trajectory: Trajectory,
    /// R2R metrics of the trajectory.
    pub metrics: EpisodeMetrics,
    /// Matching scores of the degraded graph against the ideal graph.
    pub scores: MatchScores,
    /// Time nodes (perception steps).
    pub time_nodes: u32,
    /// Detections summed over time nodes (after vocabulary mapping).
    pub detections: u32,
    /// Ideal objects summed over time nodes.
    pub ideal_objects: u32,
    /// Planner calls.
    pub planner_calls: u32,
    /// Planner usage (LLM calls, tokens, cache hits, fallback).
    pub usage: PlanUsage,
    /// Planner calls that were logged fallbacks.
    pub fallbacks: u32,
    /// The perception audit summed over the time nodes (real-perception arms, or every arm
    /// with `audit_perception`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionAudit>,
}

/// One line of `timing.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRecord {
    /// Arm name.
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
    /// Wall time of the episode, milliseconds.
    pub wall_ms: f64,
    /// Perception time, milliseconds.
    pub perception_ms: f64,
    /// Planner time, milliseconds.
    pub planner_ms: f64,
    /// Navigator time, milliseconds.
    pub navigator_ms: f64,
}

impl ResultRecord {
    /// The key of this record.
    pub fn key(&self) -> RunKey {
        RunKey { arm: self.arm.clone(), seed: self.seed, instr_id: self.instr_id.clone() }
    }

    /// The trajectory as an R2R prediction.
    pub fn prediction(&self) -> Prediction {
        Prediction { instr_id: self.instr_id.clone(), trajectory: self.trajectory.clone() }
    }

    /// Builds the record of an episode from the loop's record and its scores.
    pub fn from_episode(
        arm: &str,
        seed: u64,
        rec: &EpisodeRecord,
        metrics: EpisodeMetrics,
        scores: MatchScores,
    ) -> Self {
        let (outcome, failure) = match &rec.outcome {
            EpisodeOutcome::Stopped(by) => (
                match by {
                    StopBy::Planner => "stopped:planner",
                    StopBy::Navigator => "stopped:navigator",
                    StopBy::Subgoal => "stopped:subgoal",
                },
                None,
            ),
            EpisodeOutcome::MaxSteps => ("max_steps", None),
            EpisodeOutcome::Stuck => ("stuck", None),
            EpisodeOutcome::Failed { role, error } => {
                ("failed", Some(format!("{}: {}", role_name(*role), error.message)))
            }
        };
        Self {
            arm: arm.to_string(),
            seed,
            instr_id: rec.instr_id.clone(),
            scan: rec.scan.clone(),
            outcome: outcome.to_string(),
            failure,
            trajectory: rec.trajectory.clone(),
            metrics,
            scores,
            time_nodes: rec.steps.len() as u32,
            detections: rec.steps.iter().map(|s| s.mapped).sum(),
            ideal_objects: rec.steps.iter().map(|s| s.ideal).sum(),
            planner_calls: rec.planner_calls,
            usage: rec.usage,
            fallbacks: rec.steps.iter().flat_map(|s| &s.plans).filter(|p| p.usage.fallback).count() as u32,
            perception: rec.audit,
        }
    }

    /// Whether the episode failed because a module failed.
    pub fn failed(&self) -> bool {
        self.outcome == "failed"
    }
}

impl TimingRecord {
    /// The timing of an episode record.
    pub fn from_episode(arm: &str, seed: u64, rec: &EpisodeRecord) -> Self {
        let ms = |ns: u64| ns as f64 / 1e6;
        let sum = |f: fn(&vlnbound_agent::episode::StepTiming) -> u64| ms(rec.timing.steps.iter().map(f).sum());
        Self {
            arm: arm.to_string(),
            seed,
            instr_id: rec.instr_id.clone(),
            wall_ms: ms(rec.timing.total_ns),
            perception_ms: sum(|s| s.perception_ns),
            planner_ms: sum(|s| s.planner_ns),
            navigator_ms: sum(|s| s.navigator_ns),
        }
    }
}

fn role_name(role: vlnbound_agent::episode::ModuleRole) -> &'static str {
    use vlnbound_agent::episode::ModuleRole;
    match role {
        ModuleRole::Perception => "perception",
        ModuleRole::Planner => "planner",
        ModuleRole::Navigator => "navigator",
        ModuleRole::Loop => "loop",
    }
}
