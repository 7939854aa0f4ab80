//! The temporal-object bipartite graph `G = (T, V_obj, E)` of the slow planner and the
//! matching scores of the paper's Algorithm 1.
//!
//! Time node `t` is the `t`-th perception step of a trajectory; an edge `(t, name)` says that an
//! object called `name` was observed at time `t`. Objects are identified by name, as in the
//! paper, so two chairs seen at one time node give one edge.
//!
//! **Weighting.** Algorithm 1 computes `S_match = lambda * S_obj + (1 - lambda) * S_edge`,
//! while the paper's text writes `lambda * S_edge + (1 - lambda) * S_obj`. We follow
//! Algorithm 1 (the "precise calculation"); the two agree at the paper's `lambda = 0.5`.
//!
//! **Empty ideal graph.** When the ideal graph has no object names (or no edges), nothing can
//! be lost, so the corresponding recall is defined as 1. Scores are recalls: degraded names
//! that the ideal graph lacks (false positives) do not lower them.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

/// One time node: where the agent was and the object names it observed there.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TimeNode {
    /// Time index.
    pub t: u32,
    /// Viewpoint of this time node.
    pub viewpoint: String,
    /// Distinct object names observed at `t`.
    pub names: BTreeSet<String>,
}

/// The temporal-object bipartite graph built along one trajectory.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TemporalObjectGraph {
    nodes: Vec<TimeNode>,
}

/// The matching scores of a degraded graph against the ideal graph.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MatchScores {
    /// Object recall: distinct names kept / distinct ideal names.
    pub s_obj: f64,
    /// Edge recall: `(t, name)` pairs kept / ideal pairs.
    pub s_edge: f64,
    /// `lambda * s_obj + (1 - lambda) * s_edge`.
    pub s_match: f64,
}

impl TemporalObjectGraph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds time node `t = len()` at `viewpoint` with the observed names; returns `t`.
    pub fn push<I, S>(&mut self, viewpoint: impl Into<String>, names: I) -> u32
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let t = self.nodes.len() as u32;
        let names = names.into_iter().map(Into::into).collect();
        self.nodes.push(TimeNode { t, viewpoint: viewpoint.into(), names });
        t
    }

    /// The time nodes in order.
    pub fn nodes(&self) -> &[TimeNode] {
        &self.nodes
    }

    /// Number of time nodes `|T|`.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there are no time nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The distinct object names `V_obj`.
    pub fn object_names(&self) -> BTreeSet<&str> {
        self.nodes.iter().flat_map(|n| n.names.iter().map(String::as_str)).collect()
    }

    /// Number of edges `|E|`.
    pub fn edge_count(&self) -> usize {
        self.nodes.iter().map(|n| n.names.len()).sum()
    }

    /// Time nodes at which `name` was observed, most recent last.
    pub fn times_of<'a>(&'a self, name: &'a str) -> impl Iterator<Item = u32> + 'a {
        self.nodes.iter().filter(move |n| n.names.contains(name)).map(|n| n.t)
    }

    /// Algorithm 1: scores of `self` (the degraded graph) against `ideal`.
    ///
    /// Edges are compared by `(t, name)`: the two graphs must share their time axis (the
    /// harness builds the ideal graph from ideal observations at the same time nodes).
    pub fn match_against(&self, ideal: &TemporalObjectGraph, lambda: f64) -> MatchScores {
        let ideal_names = ideal.object_names();
        let deg_names = self.object_names();
        let s_obj = if ideal_names.is_empty() {
            1.0
        } else {
            ideal_names.intersection(&deg_names).count() as f64 / ideal_names.len() as f64
        };
        let ideal_edges = ideal.edge_count();
        let s_edge = if ideal_edges == 0 {
            1.0
        } else {
            let kept: usize = ideal
                .nodes
                .iter()
                .map(|node| self.nodes.get(node.t as usize).map_or(0, |d| d.names.intersection(&node.names).count()))
                .sum();
            kept as f64 / ideal_edges as f64
        };
        MatchScores { s_obj, s_edge, s_match: lambda * s_obj + (1.0 - lambda) * s_edge }
    }

    /// A compact text form for prompts: one line per time node, `t3@<vp8>: chair, door`.
    pub fn to_prompt_text(&self) -> String {
        let mut out = String::new();
        for n in &self.nodes {
            let vp: String = n.viewpoint.chars().take(6).collect();
            out.push_str(&format!("t{}@{}: ", n.t, vp));
            let names: Vec<&str> = n.names.iter().map(String::as_str).collect();
            out.push_str(&names.join(", "));
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(nodes: &[&[&str]]) -> TemporalObjectGraph {
        let mut g = TemporalObjectGraph::new();
        for (i, names) in nodes.iter().enumerate() {
            g.push(format!("v{i}"), names.iter().copied());
        }
        g
    }

    #[test]
    fn algorithm_one_by_hand() {
        let ideal = graph(&[&["chair", "table", "door"], &["door", "sofa"], &["sofa"]]);
        let deg = graph(&[&["chair"], &["door"], &[]]);
        let s = deg.match_against(&ideal, 0.5);
        // names: {chair, door} of {chair, table, door, sofa}; edges: 2 of 6.
        assert!((s.s_obj - 0.5).abs() < 1e-12);
        assert!((s.s_edge - 2.0 / 6.0).abs() < 1e-12);
        assert!((s.s_match - (0.25 + 1.0 / 6.0)).abs() < 1e-12);
        // lambda weights S_obj as in Algorithm 1.
        assert!((deg.match_against(&ideal, 1.0).s_match - 0.5).abs() < 1e-12);
    }

    #[test]
    fn empty_ideal_scores_one_and_false_positives_do_not_count() {
        let ideal = graph(&[&[], &[]]);
        let deg = graph(&[&["ghost"], &[]]);
        let s = deg.match_against(&ideal, 0.5);
        assert_eq!((s.s_obj, s.s_edge, s.s_match), (1.0, 1.0, 1.0));
        let ideal = graph(&[&["chair"]]);
        let deg = graph(&[&["chair", "ghost"]]);
        assert_eq!(deg.match_against(&ideal, 0.5).s_match, 1.0);
    }

    #[test]
    fn edges_need_the_same_time() {
        let ideal = graph(&[&["chair"], &[]]);
        let deg = graph(&[&[], &["chair"]]);
        let s = deg.match_against(&ideal, 0.5);
        assert_eq!(s.s_obj, 1.0);
        assert_eq!(s.s_edge, 0.0);
    }
}
