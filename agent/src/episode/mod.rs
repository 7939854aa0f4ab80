//! The episode loop: perception -> vocabulary mapping -> temporal-object graph -> (planner when
//! the navigator asks) -> navigator -> move, until STOP or `max_steps`.
//!
//! One loop iteration is one time node `t`: the agent perceives at its viewpoint, the labels are
//! mapped to the navigation vocabulary (memoised per label), node `t` is added to the degraded
//! graph (mapped detections) and to the ideal graph (the viewpoint's ideal objects, mapped the
//! same way), and the navigator executes the current subgoal. Only when the navigator answers
//! `NeedPlan` (or `Arrived` at a subgoal that does not stop) is the slow planner called: that is
//! the slow/fast trigger, counted per step. A move follows the shortest graph path to `v*` and
//! records every viewpoint passed, so the trajectory is valid for the official evaluation.
//!
//! - **Multi-hop MoveTo.** Each candidate carries the viewpoints beyond it in its direction
//!   (`Candidate::further`, up to `route_hops - 1`: from the candidate, repeatedly the unvisited
//!   neighbour whose heading is closest to the candidate's, within `candidate_sector_deg`, not
//!   changing floor unless the first hop does, in the same direction). While the subgoal is a
//!   MoveTo to a viewpoint beyond `V_nav` but within `route_hops`, the navigator input carries a
//!   shortest path to it (`NavigatorInput::route`); the navigator moves one hop per time node, so
//!   every viewpoint on the way is perceived and added to the graphs, and the planner is not
//!   asked until the navigator answers `NeedPlan` (target reached, or no route).
//! - `max_steps` bounds the number of moves; the agent perceives once more where it ends, so an
//!   episode has at most `max_steps + 1` time nodes.
//! - A subgoal with `stop_after` that completes ends the episode at the viewpoint it reached.
//! - More than `max_plans_per_step` planner calls in one step without a move ends the episode
//!   as [`EpisodeOutcome::Stuck`].
//! - A module error ends the episode as [`EpisodeOutcome::Failed`] with the module and reason;
//!   the trajectory so far is kept. The loop never panics on module output.
//! - **Canonical order.** The mapped detections of each time node are sorted into
//!   [`crate::order`]'s canonical order before the audit, the candidates, the planner and the
//!   navigator see them, so the order a perception module returns them in changes nothing:
//!   two arms that observe the same objects give identical episodes.
//! - With `audit_perception`, each time node also compares the mapped detections with the
//!   viewpoint's ideal objects ([`audit`]), summed in [`EpisodeRecord::audit`].
//! - Latencies live in [`EpisodeRecord::timing`] only, so records compare byte for byte without it.

pub mod audit;
mod candidates;
mod record;
mod run;
mod workspace;

pub use record::{
    EpisodeOutcome, EpisodeRecord, EpisodeTiming, ModuleRole, PlanRecord, StepAction, StepRecord, StepTiming, StopBy,
};
pub use run::run_episode;
pub use workspace::{LoopWorkspace, Modules};

use serde::{Deserialize, Serialize};

use crate::AgentError;

/// Parameters of the episode loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopConfig {
    /// Maximum number of moves (navigator decisions that move).
    pub max_steps: u32,
    /// `V_nav`: the current viewpoint and every viewpoint within this many graph hops.
    pub navigable_hops: u32,
    /// How far a MoveTo may reach, graph hops: each candidate offers up to `route_hops - 1`
    /// viewpoints beyond it in its direction ([`Candidate::further`](vlnbound_core::Candidate::further)),
    /// and a MoveTo target beyond `V_nav` but within this many hops is walked to one hop per
    /// time node along [`NavigatorInput::route`](vlnbound_core::NavigatorInput::route). 1 turns
    /// both off.
    pub route_hops: u32,
    /// Planner calls allowed in one step before the episode ends as stuck.
    pub max_plans_per_step: u32,
    /// A detection is listed among a candidate's objects when its heading from the agent is
    /// within this angle of the candidate's heading (and closest to that candidate), degrees.
    pub candidate_sector_deg: f64,
    /// Whether to measure latencies (`Instant::now` around each module call).
    pub measure_latency: bool,
    /// Whether to audit perception against the ideal observation at every time node
    /// ([`audit::PerceptionAudit`]; the harness turns it on for real-perception arms).
    pub audit_perception: bool,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            max_steps: 15,
            navigable_hops: 1,
            route_hops: 3,
            max_plans_per_step: 4,
            candidate_sector_deg: 45.0,
            measure_latency: true,
            audit_perception: false,
        }
    }
}

impl LoopConfig {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), AgentError> {
        if self.navigable_hops == 0 {
            return Err(AgentError::bad("loop", "navigable_hops", "must be at least 1 (0 would never move)"));
        }
        if self.route_hops == 0 {
            return Err(AgentError::bad(
                "loop",
                "route_hops",
                "must be at least 1 (1: MoveTo reaches neighbours only)",
            ));
        }
        if self.max_plans_per_step == 0 {
            return Err(AgentError::bad("loop", "max_plans_per_step", "must be at least 1"));
        }
        if !(self.candidate_sector_deg > 0.0 && self.candidate_sector_deg <= 180.0) {
            return Err(AgentError::bad(
                "loop",
                "candidate_sector_deg",
                format!("{} is not in (0, 180]", self.candidate_sector_deg),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
