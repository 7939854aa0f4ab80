//! Path-fidelity metrics: DTW, nDTW and CLS over graph distances.

use crate::graph::{NavGraph, NodeIdx};

use super::SUCCESS_DISTANCE_M;

/// Dynamic time warping cost between a predicted and a reference path, with shortest-path
/// distances as the local cost.
pub fn dtw(graph: &NavGraph, prediction: &[NodeIdx], reference: &[NodeIdx]) -> f64 {
    // Distances are symmetric: rows from the reference points serve every prediction, so the
    // only shortest-path sources needed are the reference's (shared by a path's instructions).
    let rows: Vec<&[f64]> = reference.iter().map(|&r| graph.shortest_paths(r).dist_m.as_slice()).collect();
    let m = reference.len();
    let mut prev = vec![f64::INFINITY; m + 1];
    let mut cur = vec![f64::INFINITY; m + 1];
    prev[0] = 0.0;
    for &p in prediction {
        cur[0] = f64::INFINITY;
        for j in 1..=m {
            let best = prev[j].min(cur[j - 1]).min(prev[j - 1]);
            cur[j] = rows[j - 1][p as usize] + best;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[m]
}

/// The shortest-path distance between consecutive points: the edge length when they share an
/// edge (a straight segment is the shortest path), without a shortest-path search.
pub(super) fn step_length(graph: &NavGraph, a: NodeIdx, b: NodeIdx) -> f64 {
    if a == b {
        return 0.0;
    }
    graph.edge_length(a, b).unwrap_or_else(|| graph.distance(a, b))
}

/// `exp(-DTW / (|R| * 3 m))`.
pub fn ndtw(graph: &NavGraph, prediction: &[NodeIdx], reference: &[NodeIdx]) -> f64 {
    (-dtw(graph, prediction, reference) / (reference.len() as f64 * SUCCESS_DISTANCE_M)).exp()
}

/// Coverage weighted by length score: `PC * EPL / (EPL + |EPL - PL|)` with
/// `PC = mean_r exp(-min_p d(r, p) / 3 m)` and `EPL = PC * L(R)`. When both `EPL` and the
/// predicted length are zero the length score is 1.
pub fn cls(graph: &NavGraph, prediction: &[NodeIdx], reference: &[NodeIdx]) -> f64 {
    let coverage = reference
        .iter()
        .map(|&r| {
            let from_r = &graph.shortest_paths(r).dist_m;
            let d = prediction.iter().map(|&p| from_r[p as usize]).fold(f64::INFINITY, f64::min);
            (-d / SUCCESS_DISTANCE_M).exp()
        })
        .sum::<f64>()
        / reference.len() as f64;
    let length = |nodes: &[NodeIdx]| -> f64 { nodes.windows(2).map(|w| step_length(graph, w[0], w[1])).sum() };
    let expected = coverage * length(reference);
    let predicted = length(prediction);
    let denom = expected + (expected - predicted).abs();
    let score = if denom == 0.0 { 1.0 } else { expected / denom };
    coverage * score
}
