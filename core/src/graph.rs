//! The navigation graph of one scan.
//!
//! Viewpoints are nodes with a world position; edges are undirected and weighted by the
//! Euclidean distance between the two positions, exactly as the official R2R evaluation builds
//! its graph. Shortest paths are computed by Dijkstra on demand and cached per source, so a
//! graph can be shared between threads and queried from any of them.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::sync::OnceLock;

use nalgebra::Point3;

use crate::CoreError;

/// Index of a viewpoint inside one [`NavGraph`].
pub type NodeIdx = u32;

/// Single-source shortest paths: distance (metres, `f64::INFINITY` if unreachable) and the
/// predecessor of every node (`u32::MAX` for the source and unreachable nodes).
#[derive(Debug, Clone)]
pub struct ShortestPaths {
    /// Distance from the source to each node.
    pub dist_m: Vec<f64>,
    /// Predecessor of each node on one shortest path from the source.
    pub prev: Vec<NodeIdx>,
}

/// The navigation graph of a scan.
#[derive(Debug)]
pub struct NavGraph {
    scan: String,
    ids: Vec<String>,
    index: HashMap<String, NodeIdx>,
    positions: Vec<Point3<f64>>,
    adjacency: Vec<Vec<(NodeIdx, f64)>>,
    cache: Vec<OnceLock<ShortestPaths>>,
}

impl Clone for NavGraph {
    /// Copies the graph's structure; the shortest-path cache starts empty.
    fn clone(&self) -> Self {
        Self {
            scan: self.scan.clone(),
            ids: self.ids.clone(),
            index: self.index.clone(),
            positions: self.positions.clone(),
            adjacency: self.adjacency.clone(),
            cache: (0..self.ids.len()).map(|_| OnceLock::new()).collect(),
        }
    }
}

impl NavGraph {
    /// Builds a graph from viewpoints `(id, position_in_world)` and undirected edges between
    /// viewpoint indices. Duplicate edges and self loops are ignored.
    pub fn new(
        scan: impl Into<String>,
        viewpoints: Vec<(String, Point3<f64>)>,
        edges: impl IntoIterator<Item = (NodeIdx, NodeIdx)>,
    ) -> Result<Self, CoreError> {
        let scan = scan.into();
        let n = viewpoints.len();
        let mut ids = Vec::with_capacity(n);
        let mut positions = Vec::with_capacity(n);
        let mut index = HashMap::with_capacity(n);
        for (i, (id, p)) in viewpoints.into_iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(CoreError::Invalid {
                    what: format!("position of viewpoint `{id}` in scan `{scan}`"),
                    detail: format!("non-finite coordinate {p:?}"),
                });
            }
            if index.insert(id.clone(), i as NodeIdx).is_some() {
                return Err(CoreError::Invalid {
                    what: format!("viewpoint `{id}` in scan `{scan}`"),
                    detail: "listed twice".into(),
                });
            }
            ids.push(id);
            positions.push(p);
        }
        let mut adjacency: Vec<Vec<(NodeIdx, f64)>> = vec![Vec::new(); n];
        for (a, b) in edges {
            if a == b || a as usize >= n || b as usize >= n {
                continue;
            }
            let w = (positions[a as usize] - positions[b as usize]).norm();
            adjacency[a as usize].push((b, w));
            adjacency[b as usize].push((a, w));
        }
        for list in &mut adjacency {
            list.sort_by_key(|e| e.0);
            list.dedup_by_key(|e| e.0);
        }
        let cache = (0..n).map(|_| OnceLock::new()).collect();
        Ok(Self { scan, ids, index, positions, adjacency, cache })
    }

    /// The scan this graph belongs to.
    pub fn scan(&self) -> &str {
        &self.scan
    }

    /// Number of viewpoints.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether the graph has no viewpoints.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.adjacency.iter().map(Vec::len).sum::<usize>() / 2
    }

    /// Index of viewpoint `id`, if present.
    pub fn index_of(&self, id: &str) -> Option<NodeIdx> {
        self.index.get(id).copied()
    }

    /// Index of viewpoint `id`, or an error naming the scan and the viewpoint.
    pub fn require(&self, id: &str) -> Result<NodeIdx, CoreError> {
        self.index_of(id)
            .ok_or_else(|| CoreError::UnknownViewpoint { scan: self.scan.clone(), viewpoint: id.to_string() })
    }

    /// The id of viewpoint `i`.
    pub fn id(&self, i: NodeIdx) -> &str {
        &self.ids[i as usize]
    }

    /// All viewpoint ids in index order.
    pub fn ids(&self) -> &[String] {
        &self.ids
    }

    /// Position of viewpoint `i` in the world frame.
    pub fn position(&self, i: NodeIdx) -> Point3<f64> {
        self.positions[i as usize]
    }

    /// Neighbours of `i` with edge lengths in metres, sorted by index.
    pub fn neighbors(&self, i: NodeIdx) -> &[(NodeIdx, f64)] {
        &self.adjacency[i as usize]
    }

    /// Whether `a` and `b` share an edge.
    pub fn has_edge(&self, a: NodeIdx, b: NodeIdx) -> bool {
        self.adjacency[a as usize].binary_search_by_key(&b, |e| e.0).is_ok()
    }

    /// Length of the edge `a`-`b`, if it exists.
    pub fn edge_length(&self, a: NodeIdx, b: NodeIdx) -> Option<f64> {
        let list = &self.adjacency[a as usize];
        list.binary_search_by_key(&b, |e| e.0).ok().map(|k| list[k].1)
    }

    /// Shortest paths from `source`, computed once and cached.
    pub fn shortest_paths(&self, source: NodeIdx) -> &ShortestPaths {
        self.cache[source as usize].get_or_init(|| self.dijkstra(source))
    }

    /// Shortest-path distance in metres (`f64::INFINITY` if unreachable).
    pub fn distance(&self, a: NodeIdx, b: NodeIdx) -> f64 {
        // The graph is undirected: reuse whichever source is already cached.
        if self.cache[b as usize].get().is_some() && self.cache[a as usize].get().is_none() {
            return self.shortest_paths(b).dist_m[a as usize];
        }
        self.shortest_paths(a).dist_m[b as usize]
    }

    /// One shortest path from `a` to `b`, both ends included, or `None` if unreachable.
    pub fn path(&self, a: NodeIdx, b: NodeIdx) -> Option<Vec<NodeIdx>> {
        let sp = self.shortest_paths(a);
        if !sp.dist_m[b as usize].is_finite() {
            return None;
        }
        let mut out = vec![b];
        let mut cur = b;
        while cur != a {
            cur = sp.prev[cur as usize];
            out.push(cur);
        }
        out.reverse();
        Some(out)
    }

    /// Number of edges on the fewest-hop path from `a` to every node (`u32::MAX` if unreachable).
    pub fn hops_from(&self, a: NodeIdx) -> Vec<u32> {
        let mut hops = vec![u32::MAX; self.len()];
        let mut queue = std::collections::VecDeque::new();
        hops[a as usize] = 0;
        queue.push_back(a);
        while let Some(u) = queue.pop_front() {
            for &(v, _) in self.neighbors(u) {
                if hops[v as usize] == u32::MAX {
                    hops[v as usize] = hops[u as usize] + 1;
                    queue.push_back(v);
                }
            }
        }
        hops
    }

    /// The viewpoint among `candidates` closest (Euclidean) to `point_in_world`; ties go to
    /// the first candidate.
    pub fn nearest_among(&self, point_in_world: &Point3<f64>, candidates: &[NodeIdx]) -> Option<NodeIdx> {
        let mut best: Option<(NodeIdx, f64)> = None;
        for &c in candidates {
            let d = (self.positions[c as usize] - point_in_world).norm_squared();
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((c, d));
            }
        }
        best.map(|b| b.0)
    }

    /// The viewpoint of the whole graph closest to `point_in_world`.
    pub fn nearest(&self, point_in_world: &Point3<f64>) -> Option<NodeIdx> {
        let all: Vec<NodeIdx> = (0..self.len() as NodeIdx).collect();
        self.nearest_among(point_in_world, &all)
    }

    /// Number of connected components (isolated viewpoints count as one each).
    pub fn component_count(&self) -> usize {
        let mut seen = vec![false; self.len()];
        let mut count = 0;
        for s in 0..self.len() {
            if seen[s] {
                continue;
            }
            count += 1;
            let mut stack = vec![s as NodeIdx];
            seen[s] = true;
            while let Some(u) = stack.pop() {
                for &(v, _) in self.neighbors(u) {
                    if !seen[v as usize] {
                        seen[v as usize] = true;
                        stack.push(v);
                    }
                }
            }
        }
        count
    }

    fn dijkstra(&self, source: NodeIdx) -> ShortestPaths {
        let n = self.len();
        let mut dist_m = vec![f64::INFINITY; n];
        let mut prev = vec![NodeIdx::MAX; n];
        // Keys are the bit patterns of the distances: for non-negative finite floats they order
        // exactly as the values, and integer comparisons keep the heap cheap. Ties pop the
        // lower node index first.
        let mut heap: BinaryHeap<Reverse<(u64, NodeIdx)>> = BinaryHeap::with_capacity(n);
        dist_m[source as usize] = 0.0;
        heap.push(Reverse((0.0f64.to_bits(), source)));
        while let Some(Reverse((bits, node))) = heap.pop() {
            let dist = f64::from_bits(bits);
            if dist > dist_m[node as usize] {
                continue;
            }
            for &(v, w) in self.neighbors(node) {
                let nd = dist + w;
                if nd < dist_m[v as usize] {
                    dist_m[v as usize] = nd;
                    prev[v as usize] = node;
                    heap.push(Reverse((nd.to_bits(), v)));
                }
            }
        }
        ShortestPaths { dist_m, prev }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-4-5 triangle plus a detour node and one isolated node.
    fn sample() -> NavGraph {
        let vps = vec![
            ("a".to_string(), Point3::new(0.0, 0.0, 0.0)),
            ("b".to_string(), Point3::new(3.0, 0.0, 0.0)),
            ("c".to_string(), Point3::new(3.0, 4.0, 0.0)),
            ("d".to_string(), Point3::new(0.0, 4.0, 0.0)),
            ("e".to_string(), Point3::new(9.0, 9.0, 0.0)),
        ];
        NavGraph::new("s", vps, [(0, 1), (1, 2), (2, 3), (0, 3), (0, 1)]).unwrap()
    }

    #[test]
    fn distances_follow_edges() {
        let g = sample();
        assert_eq!(g.edge_count(), 4);
        assert!((g.distance(0, 2) - 7.0).abs() < 1e-12);
        assert!((g.distance(2, 0) - 7.0).abs() < 1e-12);
        assert!(g.distance(0, 4).is_infinite());
        assert_eq!(g.path(0, 4), None);
        let p = g.path(1, 3).unwrap();
        assert_eq!(p.len(), 3);
        assert_eq!(g.hops_from(1), vec![1, 0, 1, 2, u32::MAX]);
        assert_eq!(g.component_count(), 2);
    }

    #[test]
    fn nearest_prefers_first_on_tie() {
        let g = sample();
        assert_eq!(g.nearest(&Point3::new(1.5, 0.0, 0.0)), Some(0));
        assert_eq!(g.nearest_among(&Point3::new(8.0, 8.0, 0.0), &[0, 1]), Some(1));
    }

    #[test]
    fn rejects_duplicate_and_nan() {
        let dup = vec![("a".to_string(), Point3::origin()), ("a".to_string(), Point3::origin())];
        assert!(NavGraph::new("s", dup, []).unwrap_err().to_string().contains("`a`"));
        let nan = vec![("x".to_string(), Point3::new(f64::NAN, 0.0, 0.0))];
        assert!(NavGraph::new("s", nan, []).unwrap_err().to_string().contains("`x`"));
    }
}
