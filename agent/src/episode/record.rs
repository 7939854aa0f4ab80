//! What one episode leaves behind: trajectory, per-step records, both graphs, outcome, timing.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::{PlanReason, PlanUsage};
use vlnbound_core::{
    CoreError, Decision, ModuleError, NavGraph, Prediction, Skill, Subgoal, TemporalObjectGraph, Trajectory,
};

/// The part of the system a failure came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleRole {
    /// The perception module.
    Perception,
    /// The slow planner.
    Planner,
    /// The fast navigator.
    Navigator,
    /// The loop itself (bad episode, or module output it cannot execute).
    Loop,
}

/// Who ended an episode that stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopBy {
    /// The planner decided `Stop`.
    Planner,
    /// The navigator answered `Stop`.
    Navigator,
    /// A subgoal with `stop_after` was completed.
    Subgoal,
}

/// How an episode ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeOutcome {
    /// The agent stopped.
    Stopped(StopBy),
    /// `max_steps` moves were made.
    MaxSteps,
    /// The planner and the navigator did not produce a move within `max_plans_per_step` calls.
    Stuck,
    /// A module returned an error, or output the loop cannot execute.
    Failed {
        /// Which module.
        role: ModuleRole,
        /// The error.
        error: ModuleError,
    },
}

/// One planner call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Why the planner was asked.
    pub reason: PlanReason,
    /// What it decided.
    pub decision: Decision,
    /// What the call cost.
    pub usage: PlanUsage,
}

/// What a step did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepAction {
    /// The agent moved to `to`.
    Move {
        /// Target viewpoint `v*`.
        to: String,
        /// The skill that chose it.
        skill: Skill,
        /// `p_target` of a box skill.
        target_point: Option<Point3<f64>>,
        /// Whether the subgoal was completed by this move.
        subgoal_done: bool,
        /// Viewpoints entered on the way (1 for a neighbour).
        passed: u32,
    },
    /// The episode ended at this step (see [`EpisodeRecord::outcome`]).
    End,
}

/// One time node of the loop. Deterministic: no timing in here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Time node.
    pub t: u32,
    /// Where the agent stood.
    pub viewpoint: String,
    /// Ideal objects of the viewpoint.
    pub ideal: u32,
    /// Detections returned by perception.
    pub detections: u32,
    /// Detections left after vocabulary mapping (labels the mapper drops are removed).
    pub mapped: u32,
    /// Planner calls of this step, in order (empty: the fast navigator acted alone).
    pub plans: Vec<PlanRecord>,
    /// The subgoal the navigator executed last in this step.
    pub subgoal: Option<Subgoal>,
    /// What the step did.
    pub action: StepAction,
    /// The perception audit of this time node, when the loop audits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub audit: Option<super::audit::PerceptionAudit>,
}

/// Latencies of one step, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StepTiming {
    /// Perception call.
    pub perception_ns: u64,
    /// Planner calls, summed.
    pub planner_ns: u64,
    /// Navigator calls, summed.
    pub navigator_ns: u64,
    /// The whole step.
    pub step_ns: u64,
}

/// Latencies of one episode (all zero when `measure_latency` is off).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EpisodeTiming {
    /// One entry per step, aligned with [`EpisodeRecord::steps`].
    pub steps: Vec<StepTiming>,
    /// The whole episode, resets included.
    pub total_ns: u64,
}

/// Everything one episode produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Instruction id.
    pub instr_id: String,
    /// Scan id.
    pub scan: String,
    /// Every viewpoint passed, the start included, with the heading of arrival.
    pub trajectory: Trajectory,
    /// One record per time node.
    pub steps: Vec<StepRecord>,
    /// The temporal-object graph of the mapped detections (`G_deg`).
    pub graph: TemporalObjectGraph,
    /// The graph of the ideal observations at the same time nodes (`G_ideal`).
    pub ideal_graph: TemporalObjectGraph,
    /// How the episode ended.
    pub outcome: EpisodeOutcome,
    /// Planner calls over the episode.
    pub planner_calls: u32,
    /// Planner usage summed over the episode (`fallback` set if any call fell back).
    pub usage: PlanUsage,
    /// The perception audit summed over the time nodes, when the loop audits.
    pub audit: Option<super::audit::PerceptionAudit>,
    /// Latencies; the only non-deterministic field.
    pub timing: EpisodeTiming,
}

impl EpisodeRecord {
    /// Whether a module failed.
    pub fn failed(&self) -> bool {
        matches!(self.outcome, EpisodeOutcome::Failed { .. })
    }

    /// The record without its latencies, for byte-for-byte comparisons.
    pub fn without_timing(mut self) -> Self {
        self.timing = EpisodeTiming::default();
        self
    }

    /// The trajectory in the R2R submission format.
    pub fn prediction(&self) -> Prediction {
        Prediction { instr_id: self.instr_id.clone(), trajectory: self.trajectory.clone() }
    }

    /// The trajectory as viewpoint indices of `graph` (for [`vlnbound_core::metrics::score_episode`]).
    pub fn trajectory_nodes(&self, graph: &NavGraph) -> Result<Vec<NodeIdx>, CoreError> {
        self.trajectory.iter().map(|p| graph.require(&p.viewpoint)).collect()
    }
}

pub(crate) fn add_usage(total: &mut PlanUsage, u: &PlanUsage) {
    total.llm_calls += u.llm_calls;
    total.cache_hits += u.cache_hits;
    total.prompt_tokens += u.prompt_tokens;
    total.completion_tokens += u.completion_tokens;
    total.fallback |= u.fallback;
}
