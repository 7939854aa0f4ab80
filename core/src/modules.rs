//! The traits the system turns on, and the data they exchange.
//!
//! An episode runs like this (the harness drives it; see `ARCHITECTURE.md`):
//!
//! 1. `reset(&EpisodeContext)` on every module: scan, instruction, start viewpoint, heading.
//! 2. Each step `t`: the harness calls [`Perception::observe`] at the current viewpoint, maps
//!    labels to the navigation vocabulary with the [`VocabularyMapper`], adds time node `t`
//!    to the temporal-object graph, then calls [`Navigator::step`] with the current subgoal.
//! 3. Only when the navigator answers [`NavigatorOutput::NeedPlan`] (no valid subgoal, or its
//!    target is no longer observed) does the harness call the slow [`Planner::plan`], and then
//!    the navigator once more with the new subgoal.
//! 4. The navigator's move is executed along graph edges; the episode ends on `Stop` or after
//!    `max_steps`.
//!
//! Modules are `Send` (one instance per worker thread) and deterministic given the
//! episode's seed. They may be implemented in-process or in a plugin (see the plugin SDK).

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::bipartite::TemporalObjectGraph;
use crate::perception::{Detection, Observation, PerceptionInput};

/// What every module learns when an episode starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeContext {
    /// Instruction id (`"<path_id>_<k>"`).
    pub instr_id: String,
    /// Scan id.
    pub scan: String,
    /// The instruction text.
    pub instruction: String,
    /// Start viewpoint id.
    pub start_viewpoint: String,
    /// Start heading in radians.
    pub heading_rad: f64,
    /// The run's seed for this arm; modules derive their randomness from it.
    pub seed: u64,
}

/// Why a module call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModuleErrorKind {
    /// The parameters are invalid (unknown key, out-of-range value).
    BadParameters,
    /// The module cannot work with this input (e.g. needs frames, got none).
    Incompatible,
    /// Any other failure.
    Failed,
}

/// An error returned by a module; crosses the plugin boundary as data.
#[derive(Debug, Clone, PartialEq, Eq, Error, Serialize, Deserialize)]
#[error("{message}")]
pub struct ModuleError {
    /// The kind of failure.
    pub kind: ModuleErrorKind,
    /// Human-readable message naming the key or item at fault.
    pub message: String,
}

impl ModuleError {
    /// A bad-parameters error.
    pub fn bad_parameters(message: impl Into<String>) -> Self {
        Self { kind: ModuleErrorKind::BadParameters, message: message.into() }
    }
    /// An incompatible-input error.
    pub fn incompatible(message: impl Into<String>) -> Self {
        Self { kind: ModuleErrorKind::Incompatible, message: message.into() }
    }
    /// A general failure.
    pub fn failed(message: impl Into<String>) -> Self {
        Self { kind: ModuleErrorKind::Failed, message: message.into() }
    }
}

/// A perception module: ideal observations degraded on purpose, or a real detector.
pub trait Perception: Send {
    /// Starts an episode. The default does nothing.
    fn reset(&mut self, _ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }
    /// Observes the scene at one viewpoint.
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError>;
}

/// Where sensor frames come from: a simulated sensor rendering a viewpoint's turn, or recorded
/// frames. Shared by every worker (it caches); called only for arms whose perception needs
/// frames.
pub trait FrameSource: Send + Sync {
    /// The frames of a full turn at `viewpoint` of `scan`, the camera at `position_in_world`.
    fn frames(
        &self,
        scan: &str,
        viewpoint: &str,
        position_in_world: &nalgebra::Point3<f64>,
    ) -> Result<crate::Frames, ModuleError>;
}

/// A skill of the fast navigator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    /// Stop next to an object: `p = c - u (r_coll + delta_safe)`.
    Approach,
    /// Pass through a traversable object along its thinnest axis.
    Through,
    /// Move to a given viewpoint (a candidate-direction decision): a neighbour in one move, or
    /// a viewpoint farther along a candidate's direction ([`Candidate::further`]) hop by hop,
    /// following [`NavigatorInput::route`].
    MoveTo,
}

/// A subgoal decided by the planner and executed by the navigator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Subgoal {
    /// The skill to execute.
    pub skill: Skill,
    /// Target object label in the navigation vocabulary (Approach, Through).
    pub target_label: Option<String>,
    /// Target viewpoint (MoveTo).
    pub target_viewpoint: Option<String>,
    /// Whether the agent should stop once this subgoal is reached.
    pub stop_after: bool,
}

/// The planner's decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Decision {
    /// Pursue a subgoal.
    Go(Subgoal),
    /// End the episode here.
    Stop,
}

/// A neighbouring viewpoint offered to the planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Viewpoint id.
    pub viewpoint: String,
    /// Absolute heading from the current viewpoint, radians.
    pub heading_rad: f64,
    /// Euclidean distance, metres.
    pub distance_m: f64,
    /// Height of the candidate above the current viewpoint, metres (negative: below); how
    /// planners tell "up the stairs" from "down the stairs".
    #[serde(default)]
    pub rise_m: f64,
    /// Observed object names (navigation vocabulary) in that direction.
    pub objects: Vec<String>,
    /// Viewpoints beyond this one that continue in its direction, nearest first: a chain along
    /// graph edges of unvisited viewpoints, each hop within the loop's sector of this
    /// candidate's heading (empty when the loop offers none). A planner may target any of them
    /// with MoveTo ("go that way"): the navigator then walks there one hop per time node.
    #[serde(default)]
    pub further: Vec<String>,
}

/// Why the planner is being asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanReason {
    /// First step of the episode.
    Start,
    /// The previous subgoal was reached.
    SubgoalDone,
    /// The target of the current subgoal is no longer observed.
    TargetLost,
    /// The navigator could not execute the subgoal.
    Infeasible,
}

/// What the planner sees when it is asked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerInput {
    /// Time step.
    pub t: u32,
    /// Current viewpoint.
    pub viewpoint: String,
    /// Current heading, radians.
    pub heading_rad: f64,
    /// The temporal-object graph so far (names in the navigation vocabulary).
    pub graph: TemporalObjectGraph,
    /// Current detections with labels mapped to the navigation vocabulary.
    pub detections: Vec<Detection>,
    /// Neighbouring viewpoints.
    pub candidates: Vec<Candidate>,
    /// Viewpoints visited so far, in order.
    pub visited: Vec<String>,
    /// Why the planner is asked.
    pub reason: PlanReason,
}

/// Cost accounting of one planner call.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanUsage {
    /// LLM requests sent (0 for offline planners; cache hits not counted).
    pub llm_calls: u32,
    /// Answers served from the cache.
    pub cache_hits: u32,
    /// Prompt tokens reported by the server.
    pub prompt_tokens: u64,
    /// Completion tokens reported by the server.
    pub completion_tokens: u64,
    /// Whether the decision is a logged fallback rather than the planner's own answer.
    pub fallback: bool,
}

/// A decision plus its cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanOutput {
    /// The decision.
    pub decision: Decision,
    /// What it cost.
    pub usage: PlanUsage,
}

/// The slow planner.
pub trait Planner: Send {
    /// Starts an episode.
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError>;
    /// Decides the next subgoal.
    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError>;
}

/// A viewpoint the navigator may move to in one decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavigableViewpoint {
    /// Viewpoint id.
    pub viewpoint: String,
    /// Position in the world frame.
    pub position_in_world: Point3<f64>,
    /// Graph hops from the current viewpoint (0 for the current viewpoint itself).
    pub hops: u32,
}

/// What the navigator sees each step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavigatorInput {
    /// Time step.
    pub t: u32,
    /// Current viewpoint.
    pub viewpoint: String,
    /// Current position in the world frame.
    pub position_in_world: Point3<f64>,
    /// Current heading, radians.
    pub heading_rad: f64,
    /// Current detections, labels in the navigation vocabulary.
    pub detections: Vec<Detection>,
    /// The subgoal being executed, if any.
    pub subgoal: Option<Subgoal>,
    /// The navigable set `V_nav`, the current viewpoint included.
    pub navigable: Vec<NavigableViewpoint>,
    /// When the subgoal is a MoveTo whose target lies beyond `navigable` but within the loop's
    /// route range: a shortest graph path to it, the current viewpoint excluded (the first
    /// entry is in `navigable`, the last is the target). Empty otherwise.
    #[serde(default)]
    pub route: Vec<String>,
}

/// The navigator's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum NavigatorOutput {
    /// Move to viewpoint `to` (the harness follows the shortest path and records every
    /// viewpoint passed).
    Move {
        /// Target viewpoint `v*`.
        to: String,
        /// Skill used.
        skill: Skill,
        /// The continuous target point `p_target`, when a box skill computed one.
        target_point: Option<Point3<f64>>,
        /// Whether the subgoal is complete once `to` is reached.
        subgoal_done: bool,
    },
    /// The subgoal is complete here without moving.
    Arrived,
    /// No valid subgoal, or its target is not observed: the slow planner must decide.
    NeedPlan(PlanReason),
    /// Stop the episode.
    Stop,
}

/// The fast reactive navigator.
pub trait Navigator: Send {
    /// Starts an episode.
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError>;
    /// Executes (or refuses) the current subgoal.
    fn step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, ModuleError>;
}

/// Maps labels of a detector vocabulary onto the navigation vocabulary that instructions use.
pub trait VocabularyMapper: Send + Sync {
    /// Maps `label` of `vocabulary` (`"scannet20"`, `"matterport-raw"`, `"instruction"`, ...);
    /// `None` drops the label.
    fn map(&self, vocabulary: &str, label: &str) -> Option<String>;
}
