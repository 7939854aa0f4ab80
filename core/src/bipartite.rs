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
//! **Time nodes with nothing to perceive.** A time node whose ideal set is empty (the viewpoint
//! shows no object the vocabulary keeps) is left out of the scores and counted instead
//! ([`MatchScores::empty_time_nodes`]): nothing can be lost there, and scoring it as perfect
//! made an agent that stops at once on such a start viewpoint look like perfect perception
//! (627 of 2349 R2R val_unseen start viewpoints have no ideal objects). Concretely:
//!
//! - `S_edge` is unchanged: an empty ideal node holds no ideal edge, so it adds nothing to
//!   either count.
//! - `S_obj` counts a degraded name as kept only when it was observed at a time node whose
//!   ideal set is not empty. A name seen only where the ideal observation holds nothing is a
//!   false positive there; under Algorithm 1 it would still "recover" the same name observed
//!   ideally elsewhere on the trajectory, crediting a hallucination with a real object. So
//!   the node is left out of both graphs: the scores are exactly those of the two graphs with
//!   their empty-ideal time nodes deleted, and both recalls range over the same time nodes.
//! - A graph with no empty time node scores exactly as Algorithm 1 says.
//! - When the ideal graph has no object at all (every time node empty, or none), the scores
//!   are undefined: [`MatchScores::scored`] is false, `S_obj`, `S_edge` and `S_match` are
//!   written as 0.0, and every mean or bucket must skip the record.
//!
//! Scores are recalls: degraded names that the ideal graph lacks (false positives) do not
//! lower them.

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

/// The matching scores of a degraded graph against the ideal graph (see the [module
/// docs](self) for time nodes with nothing to perceive).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MatchScores {
    /// Object recall: distinct ideal names kept / distinct ideal names, a name kept when it was
    /// observed at a time node whose ideal set is not empty. 0.0 when not [`scored`](Self::scored).
    pub s_obj: f64,
    /// Edge recall: `(t, name)` pairs kept / ideal pairs. 0.0 when not [`scored`](Self::scored).
    pub s_edge: f64,
    /// `lambda * s_obj + (1 - lambda) * s_edge`. 0.0 when not [`scored`](Self::scored).
    pub s_match: f64,
    /// Whether the scores are defined: false when the ideal graph has no object at any time
    /// node, and then the three scores are 0.0 and must be left out of every mean. Records
    /// written before the field existed read back as scored. Written only when false (and
    /// `empty_time_nodes` only when not 0), so the records of runs the rule does not touch keep
    /// their bytes.
    #[serde(default = "scored_by_default", skip_serializing_if = "is_true")]
    pub scored: bool,
    /// Time nodes whose ideal set is empty ("nothing to perceive"), left out of the scores.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub empty_time_nodes: u32,
}

fn scored_by_default() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl MatchScores {
    /// The scores of an ideal graph with no object: undefined (`scored` false, scores 0.0),
    /// with `empty_time_nodes` time nodes that had nothing to perceive.
    pub fn unscored(empty_time_nodes: u32) -> Self {
        Self { s_obj: 0.0, s_edge: 0.0, s_match: 0.0, scored: false, empty_time_nodes }
    }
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

    /// Algorithm 1: scores of `self` (the degraded graph) against `ideal`, time nodes whose ideal
    /// set is empty left out (module docs).
    ///
    /// Edges are compared by `(t, name)`: the two graphs must share their time axis (the
    /// harness builds the ideal graph from ideal observations at the same time nodes).
    pub fn match_against(&self, ideal: &TemporalObjectGraph, lambda: f64) -> MatchScores {
        let empty_time_nodes = ideal.nodes.iter().filter(|n| n.names.is_empty()).count() as u32;
        let ideal_names = ideal.object_names();
        if ideal_names.is_empty() {
            return MatchScores::unscored(empty_time_nodes);
        }
        // Degraded names count where the ideal observation has something to perceive (a degraded
        // node beyond the ideal time axis counts, as in Algorithm 1).
        let has_ideal = |t: u32| ideal.nodes.get(t as usize).is_none_or(|n| !n.names.is_empty());
        let deg_names: BTreeSet<&str> =
            self.nodes.iter().filter(|n| has_ideal(n.t)).flat_map(|n| n.names.iter().map(String::as_str)).collect();
        let s_obj = ideal_names.intersection(&deg_names).count() as f64 / ideal_names.len() as f64;
        // Not zero: some ideal node holds a name. Empty ideal nodes add no edge to either count.
        let ideal_edges = ideal.edge_count();
        let kept: usize = ideal
            .nodes
            .iter()
            .map(|node| self.nodes.get(node.t as usize).map_or(0, |d| d.names.intersection(&node.names).count()))
            .sum();
        let s_edge = kept as f64 / ideal_edges as f64;
        MatchScores { s_obj, s_edge, s_match: lambda * s_obj + (1.0 - lambda) * s_edge, scored: true, empty_time_nodes }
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
    fn an_ideal_graph_with_nothing_to_perceive_is_not_scored() {
        let ideal = graph(&[&[], &[]]);
        let deg = graph(&[&["ghost"], &[]]);
        let s = deg.match_against(&ideal, 0.5);
        assert_eq!(s, MatchScores::unscored(2));
        assert_eq!((s.s_obj, s.s_edge, s.s_match, s.scored, s.empty_time_nodes), (0.0, 0.0, 0.0, false, 2));
        // No time node at all: nothing to score either.
        let s = TemporalObjectGraph::new().match_against(&TemporalObjectGraph::new(), 0.5);
        assert_eq!(s, MatchScores::unscored(0));
    }

    #[test]
    fn false_positives_do_not_count() {
        let ideal = graph(&[&["chair"]]);
        let deg = graph(&[&["chair", "ghost"]]);
        let s = deg.match_against(&ideal, 0.5);
        assert_eq!((s.s_match, s.scored, s.empty_time_nodes), (1.0, true, 0));
    }

    #[test]
    fn empty_time_nodes_are_left_out_and_counted() {
        // t0 and t2 show nothing; t1 and t3 hold chair, door and sofa.
        let ideal = graph(&[&[], &["chair", "door"], &[], &["sofa"]]);
        // The same degraded observations with and without the empty nodes score the same.
        let deg = graph(&[&["ghost"], &["chair"], &[], &["sofa"]]);
        let s = deg.match_against(&ideal, 0.5);
        let without = graph(&[&["chair"], &["sofa"]]).match_against(&graph(&[&["chair", "door"], &["sofa"]]), 0.5);
        assert_eq!((s.s_obj, s.s_edge, s.s_match), (without.s_obj, without.s_edge, without.s_match));
        assert!((s.s_obj - 2.0 / 3.0).abs() < 1e-12 && (s.s_edge - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!((s.scored, s.empty_time_nodes), (true, 2));
        assert_eq!(without.empty_time_nodes, 0);
        // A name observed only where the ideal set is empty recovers nothing, even though the
        // ideal graph holds it elsewhere (Algorithm 1 alone would count the door as kept).
        let deg = graph(&[&["door"], &["chair"], &["door"], &["sofa"]]);
        let s = deg.match_against(&ideal, 0.5);
        assert!((s.s_obj - 2.0 / 3.0).abs() < 1e-12, "{s:?}");
        assert!((s.s_edge - 2.0 / 3.0).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn records_without_the_new_fields_read_back_as_scored_and_keep_their_bytes() {
        let old: MatchScores = serde_json::from_str(r#"{"s_obj":1.0,"s_edge":0.5,"s_match":0.75}"#).unwrap();
        assert_eq!(old, MatchScores { s_obj: 1.0, s_edge: 0.5, s_match: 0.75, scored: true, empty_time_nodes: 0 });
        // The defaults are left out, so such a record writes the same bytes again.
        assert_eq!(serde_json::to_string(&old).unwrap(), r#"{"s_obj":1.0,"s_edge":0.5,"s_match":0.75}"#);
        let s = MatchScores::unscored(3);
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(text, r#"{"s_obj":0.0,"s_edge":0.0,"s_match":0.0,"scored":false,"empty_time_nodes":3}"#);
        assert_eq!(serde_json::from_str::<MatchScores>(&text).unwrap(), s);
    }

    #[test]
    fn edges_need_the_same_time() {
        // Every name is kept, but each at the other time node.
        let ideal = graph(&[&["chair"], &["table"]]);
        let deg = graph(&[&["table"], &["chair"]]);
        let s = deg.match_against(&ideal, 0.5);
        assert_eq!(s.s_obj, 1.0);
        assert_eq!(s.s_edge, 0.0);
    }
}
