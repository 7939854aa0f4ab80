//! R2R navigation metrics, defined exactly as the official evaluation (Anderson et al. 2018)
//! and, for the path-fidelity metrics, as VLN-DUET's evaluation code.
//!
//! All distances are shortest-path distances on the scan's [`NavGraph`].
//! - `NE`: distance from the final viewpoint to the goal.
//! - `SR`: `NE < 3.0 m` (strict).
//! - `OSR`: the oracle error (distance to the goal of the visited viewpoint closest to it;
//!   the first such viewpoint on ties) is `< 3.0 m`.
//! - `TL`: sum of the shortest-path distances between consecutive trajectory points.
//! - `SPL` (official): `S * d(start, goal) / max(TL, d(start, goal))`.
//! - `SPL_ref` (NavGPT, VLN-DUET): `S * L_ref / max(TL, L_ref, 0.01)` with `L_ref` the length of
//!   the reference path; it differs where the reference path is not a shortest path.
//! - `nDTW = exp(-DTW(P, R) / (|R| * 3.0))`, `SDTW = S * nDTW`, `CLS = PC * LS` (Jain et al.,
//!   Ilharco et al.), computed on the trajectory with consecutive repeats collapsed (a turn in
//!   place is not a move).
//! - `steps`: `len(trajectory) - 1`, repeats included, as the official evaluation counts them.

mod fidelity;
mod summary;

pub use fidelity::{cls, dtw, ndtw};
pub use summary::{Summary, wilson_interval};

use serde::{Deserialize, Serialize};

use crate::CoreError;
use crate::graph::{NavGraph, NodeIdx};

/// The success threshold of R2R, metres.
pub const SUCCESS_DISTANCE_M: f64 = 3.0;

/// Metrics of one episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Navigation error `NE`, metres.
    pub nav_error_m: f64,
    /// Oracle navigation error, metres.
    pub oracle_error_m: f64,
    /// `NE < 3 m`.
    pub success: bool,
    /// Oracle success.
    pub oracle_success: bool,
    /// Trajectory length `TL`, metres.
    pub trajectory_length_m: f64,
    /// Shortest-path distance start to goal, metres.
    pub shortest_path_m: f64,
    /// Length of the reference path, metres.
    pub reference_length_m: f64,
    /// Official SPL.
    pub spl: f64,
    /// SPL over the reference path length (NavGPT / VLN-DUET).
    pub spl_ref: f64,
    /// Normalised dynamic time warping.
    pub ndtw: f64,
    /// Success-weighted nDTW.
    pub sdtw: f64,
    /// Coverage weighted by length score.
    pub cls: f64,
    /// Number of steps, `len(trajectory) - 1`.
    pub steps: u32,
}

/// Checks a trajectory the way the official evaluation does: non-empty, starting at the
/// reference start, and moving only along graph edges between consecutive distinct viewpoints.
pub fn validate_trajectory(
    graph: &NavGraph,
    instr_id: &str,
    reference: &[NodeIdx],
    trajectory: &[NodeIdx],
) -> Result<(), CoreError> {
    let Some(&first) = trajectory.first() else {
        return Err(CoreError::EmptyTrajectory { instr_id: instr_id.to_string() });
    };
    if first != reference[0] {
        return Err(CoreError::WrongStart {
            instr_id: instr_id.to_string(),
            expected: graph.id(reference[0]).to_string(),
            found: graph.id(first).to_string(),
        });
    }
    for w in trajectory.windows(2) {
        if w[0] != w[1] && !graph.has_edge(w[0], w[1]) {
            return Err(CoreError::NoEdge {
                instr_id: instr_id.to_string(),
                scan: graph.scan().to_string(),
                from: graph.id(w[0]).to_string(),
                to: graph.id(w[1]).to_string(),
            });
        }
    }
    Ok(())
}

/// Scores one validated trajectory against its reference path (viewpoint indices of `graph`).
pub fn score_episode(graph: &NavGraph, reference: &[NodeIdx], trajectory: &[NodeIdx]) -> EpisodeMetrics {
    let start = reference[0];
    let goal = reference[reference.len() - 1];
    let to_goal = &graph.shortest_paths(goal).dist_m;
    let final_vp = trajectory[trajectory.len() - 1];
    let nav_error_m = to_goal[final_vp as usize];
    // The official evaluation keeps the first visited viewpoint of minimal distance.
    let mut oracle_error_m = to_goal[trajectory[0] as usize];
    for &v in trajectory {
        oracle_error_m = oracle_error_m.min(to_goal[v as usize]);
    }
    let mut trajectory_length_m = 0.0;
    for w in trajectory.windows(2) {
        trajectory_length_m += fidelity::step_length(graph, w[0], w[1]);
    }
    let shortest_path_m = to_goal[start as usize];
    let reference_length_m: f64 = reference.windows(2).map(|w| fidelity::step_length(graph, w[0], w[1])).sum();
    let success = nav_error_m < SUCCESS_DISTANCE_M;
    let oracle_success = oracle_error_m < SUCCESS_DISTANCE_M;
    let s = if success { 1.0 } else { 0.0 };
    let spl = s * shortest_path_m / trajectory_length_m.max(shortest_path_m);
    let spl = if spl.is_nan() { s } else { spl };
    let spl_ref = s * reference_length_m / trajectory_length_m.max(reference_length_m).max(0.01);
    let mut collapsed: Vec<NodeIdx> = trajectory.to_vec();
    collapsed.dedup();
    let ndtw = fidelity::ndtw(graph, &collapsed, reference);
    EpisodeMetrics {
        nav_error_m,
        oracle_error_m,
        success,
        oracle_success,
        trajectory_length_m,
        shortest_path_m,
        reference_length_m,
        spl,
        spl_ref,
        ndtw,
        sdtw: s * ndtw,
        cls: fidelity::cls(graph, &collapsed, reference),
        steps: (trajectory.len() - 1) as u32,
    }
}

#[cfg(test)]
mod tests;
