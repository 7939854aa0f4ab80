//! What the loop adds to the modules' inputs beyond the graph neighbours: the planner's
//! candidates (objects in each direction, viewpoints further that way) and the navigator's route
//! to a MoveTo target beyond `V_nav`.
//!
//! **Further that way.** For candidate `a` (a neighbour of the current viewpoint `c`, heading
//! `h` from `c`), `Candidate::further` is the deepest path `a -> w1 -> w2 ...` of at most
//! `route_hops - 1` more viewpoints where every hop goes one graph hop farther from `c` (a
//! fewest-hop path from `c`: walking it takes one move per viewpoint and skips none), every `w`
//! lies within the candidate sector of `h` as seen from `c` and is unvisited (unless `a` itself
//! was visited: going back may retrace the way), and a hop changes floor only when the first hop
//! does, in the same direction. Among the deepest paths, the one whose end lies farthest along
//! `h` wins (the first found on ties, neighbours by index).
//!
//! Everything but the visited check depends on the scan alone, so the paths of every candidate
//! of a viewpoint are enumerated once per scan (on the first plan there; at most
//! [`MAX_PATHS`] per candidate, in order of preference) and each plan only picks the first
//! path without a visited viewpoint.

use nalgebra::Point3;
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::Candidate;
use vlnbound_core::{Skill, heading_of};

use super::LoopWorkspace;
use super::workspace::next_stamp;
use crate::scene::Scene;
use vlnbound_core::heading::angle_between;

/// A rise above this is a floor change (stairs), metres.
const FLOOR_CHANGE_M: f64 = 0.5;

/// Longest `further` path, viewpoints.
const MAX_FURTHER: usize = 7;

/// Paths kept per candidate (the most preferred).
pub const MAX_PATHS: usize = 64;

fn climb_of(dz_m: f64) -> i8 {
    if dz_m > FLOOR_CHANGE_M {
        1
    } else if dz_m < -FLOOR_CHANGE_M {
        -1
    } else {
        0
    }
}

/// One path beyond a candidate.
#[derive(Debug, Clone, Copy)]
pub(super) struct FurtherPath {
    nodes: [NodeIdx; MAX_FURTHER],
    len: u8,
}

impl FurtherPath {
    fn nodes(&self) -> &[NodeIdx] {
        &self.nodes[..self.len as usize]
    }
}

/// The paths of every candidate of every viewpoint of one scan, filled on demand.
#[derive(Debug, Default)]
pub(super) struct FurtherCache {
    /// `(route_hops, sector bits)` the paths were made for.
    key: (u32, u64),
    /// Per viewpoint, per neighbour (graph order): its paths, most preferred first.
    per_node: Vec<Option<Vec<Vec<FurtherPath>>>>,
}

impl FurtherCache {
    /// An empty cache for a scan of `nodes` viewpoints.
    pub(super) fn fresh(nodes: usize) -> Self {
        let mut c = Self::default();
        c.reset(nodes);
        c
    }

    /// Forgets everything; `nodes` viewpoints.
    fn reset(&mut self, nodes: usize) {
        self.per_node.clear();
        self.per_node.resize_with(nodes, || None);
    }
}

/// The enumeration of one candidate's paths, over the breadth-first hop counts from `origin`.
/// The breadth-first search stops one hop short of the route range: an unmarked node next to a
/// node `route_hops - 1` hops away is `route_hops` hops away (the last layer, the largest, is
/// never enumerated).
struct Search<'a> {
    scene: &'a Scene,
    stamp: u32,
    marks: &'a [u32],
    hops: &'a [u32],
    origin: Point3<f64>,
    heading_rad: f64,
    /// Unit vector of `heading_rad` (x, y).
    dir: (f64, f64),
    sector_rad: f64,
    climb: i8,
    /// `route_hops`: the hop count of unmarked nodes next to the searched layers.
    last_layer: u32,
    max_len: usize,
    path: [NodeIdx; MAX_FURTHER],
    /// Every path found with its (length, distance along the heading).
    found: Vec<(FurtherPath, f64)>,
}

impl Search<'_> {
    fn hops_of(&self, u: NodeIdx) -> u32 {
        let k = u as usize;
        if self.marks[k] == self.stamp { self.hops[k] } else { self.last_layer }
    }

    /// Extends the path, which holds `len` viewpoints beyond the candidate and ends at `u`.
    fn extend(&mut self, u: NodeIdx, len: usize) {
        let graph = self.scene.graph();
        if len > 0 {
            let d = graph.position(u) - self.origin;
            self.found.push((FurtherPath { nodes: self.path, len: len as u8 }, d.x * self.dir.0 + d.y * self.dir.1));
        }
        // The enumeration is bounded (a dense graph and a long range could explode).
        if len == self.max_len || self.found.len() >= 16 * MAX_PATHS {
            return;
        }
        let here = graph.position(u);
        let next_hops = self.hops_of(u) + 1;
        for &(w, _) in graph.neighbors(u) {
            if self.hops_of(w) != next_hops {
                continue;
            }
            let climb = climb_of(graph.position(w).z - here.z);
            if climb != 0 && climb != self.climb {
                continue;
            }
            let d = graph.position(w) - self.origin;
            if d.x.hypot(d.y) < 1e-9 || angle_between(heading_of(d.x, d.y), self.heading_rad) > self.sector_rad {
                continue;
            }
            self.path[len] = w;
            self.extend(w, len + 1);
        }
    }
}

impl LoopWorkspace {
    /// Fills `self.plan.candidates` for the viewpoint `cur`: its neighbours, each with the labels
    /// of the current detections whose heading from the agent is closest to that candidate's
    /// heading and within `sector_rad` (in the detections' canonical order, so by label), and the
    /// viewpoints further that way (module docs).
    pub(crate) fn fill_candidates(&mut self, scene: &Scene, cur: NodeIdx, sector_rad: f64, route_hops: u32) {
        let graph = scene.graph();
        let here = graph.position(cur);
        let neighbors = graph.neighbors(cur);
        let out = &mut self.plan.candidates;
        // Reuse the previous call's strings and vectors.
        out.truncate(neighbors.len());
        for (k, &(v, dist)) in neighbors.iter().enumerate() {
            let d = graph.position(v) - here;
            if k == out.len() {
                out.push(Candidate {
                    viewpoint: String::new(),
                    heading_rad: 0.0,
                    distance_m: 0.0,
                    rise_m: 0.0,
                    objects: Vec::new(),
                    further: Vec::new(),
                });
            }
            let c = &mut out[k];
            c.viewpoint.clear();
            c.viewpoint.push_str(graph.id(v));
            c.heading_rad = heading_of(d.x, d.y);
            c.distance_m = dist;
            c.rise_m = d.z;
            c.objects.clear();
            if route_hops <= 1 {
                c.further.clear();
            }
        }
        for det in &self.nav.detections {
            let c = det.bbox.center - here;
            if c.x.hypot(c.y) < 1e-9 {
                continue;
            }
            let h = heading_of(c.x, c.y);
            let best = out
                .iter()
                .enumerate()
                .map(|(k, cand)| (k, angle_between(h, cand.heading_rad)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            if let Some((k, angle)) = best
                && angle <= sector_rad
                && !out[k].objects.contains(&det.label)
            {
                out[k].objects.push(det.label.clone());
            }
        }
        if route_hops > 1 {
            self.fill_further(scene, cur, sector_rad, route_hops);
        }
    }

    /// `Candidate::further` of every candidate: the first cached path free of visited
    /// viewpoints (any path when the candidate itself was visited).
    fn fill_further(&mut self, scene: &Scene, cur: NodeIdx, sector_rad: f64, route_hops: u32) {
        let key = (route_hops, sector_rad.to_bits());
        if self.further.key != key || self.further.per_node.len() != scene.graph().len() {
            self.further.key = key;
            self.further.reset(scene.graph().len());
        }
        if self.further.per_node[cur as usize].is_none() {
            let paths = self.enumerate_paths(scene, cur, sector_rad, route_hops);
            self.further.per_node[cur as usize] = Some(paths);
        }
        let graph = scene.graph();
        let visited = &self.visited_nodes;
        let Some(per_candidate) = &self.further.per_node[cur as usize] else { return };
        for (k, (&(v, _), paths)) in graph.neighbors(cur).iter().zip(per_candidate).enumerate() {
            let retrace = visited.contains(&v);
            let path = paths.iter().find(|p| retrace || !p.nodes().iter().any(|w| visited.contains(w)));
            let nodes = path.map_or(&[][..], |p| p.nodes());
            // Reuse the previous call's strings.
            let further = &mut self.plan.candidates[k].further;
            further.truncate(nodes.len());
            for (j, &w) in nodes.iter().enumerate() {
                match further.get_mut(j) {
                    Some(s) => {
                        s.clear();
                        s.push_str(graph.id(w));
                    }
                    None => further.push(graph.id(w).to_string()),
                }
            }
        }
    }

    /// Every candidate's paths from `cur`, most preferred first (module docs).
    fn enumerate_paths(
        &mut self,
        scene: &Scene,
        cur: NodeIdx,
        sector_rad: f64,
        route_hops: u32,
    ) -> Vec<Vec<FurtherPath>> {
        let graph = scene.graph();
        let stamp = self.bfs_from(scene, cur, route_hops - 1);
        let origin = graph.position(cur);
        let max_len = ((route_hops - 1) as usize).min(MAX_FURTHER);
        let mut out = Vec::with_capacity(graph.neighbors(cur).len());
        for &(v, _) in graph.neighbors(cur) {
            let d = graph.position(v) - origin;
            if d.x.hypot(d.y) < 1e-9 {
                out.push(Vec::new());
                continue;
            }
            let heading_rad = heading_of(d.x, d.y);
            let mut search = Search {
                scene,
                stamp,
                marks: &self.bfs_mark,
                hops: &self.bfs_hops,
                origin,
                heading_rad,
                dir: (heading_rad.sin(), heading_rad.cos()),
                sector_rad,
                climb: climb_of(d.z),
                last_layer: route_hops,
                max_len,
                path: [v; MAX_FURTHER],
                found: Vec::new(),
            };
            search.extend(v, 0);
            // Deepest first, then farthest along the heading; discovery order on ties.
            let mut found = search.found;
            found.sort_by(|a, b| b.0.len.cmp(&a.0.len).then(b.1.total_cmp(&a.1)));
            out.push(found.into_iter().take(MAX_PATHS).map(|(p, _)| p).collect());
        }
        out
    }

    /// Breadth-first search from `node` up to `max_hops`: marks (the returned stamp), hop
    /// counts, parents (neighbours by index; the first parent found is kept) and the order of
    /// discovery (`bfs_order`, `node` first).
    pub(super) fn bfs_from(&mut self, scene: &Scene, node: NodeIdx, max_hops: u32) -> u32 {
        let graph = scene.graph();
        let stamp = next_stamp(&mut self.bfs_stamp, &mut self.bfs_mark);
        self.bfs_mark[node as usize] = stamp;
        self.bfs_hops[node as usize] = 0;
        self.bfs_order.clear();
        self.bfs_order.push((node, 0));
        self.bfs_queue.clear();
        self.bfs_queue.push_back((node, 0));
        while let Some((u, h)) = self.bfs_queue.pop_front() {
            if h == max_hops {
                continue;
            }
            for &(v, _) in graph.neighbors(u) {
                if self.bfs_mark[v as usize] != stamp {
                    self.bfs_mark[v as usize] = stamp;
                    self.bfs_parent[v as usize] = u;
                    self.bfs_hops[v as usize] = h + 1;
                    self.bfs_order.push((v, h + 1));
                    self.bfs_queue.push_back((v, h + 1));
                }
            }
        }
        stamp
    }

    /// Fills `self.nav.route`: when the subgoal is a MoveTo whose target is a viewpoint of the
    /// scan outside `V_nav` (already filled) and within `max_hops` graph hops of `node`, a
    /// fewest-hop path to it (neighbours by index on ties), `node` excluded; empty otherwise.
    pub(crate) fn fill_route(&mut self, scene: &Scene, node: NodeIdx, max_hops: u32) {
        self.nav.route.clear();
        let target = match &self.nav.subgoal {
            Some(sg) if sg.skill == Skill::MoveTo => match sg.target_viewpoint.as_deref() {
                Some(t) if !self.nav.navigable.iter().any(|v| v.viewpoint == t) => t,
                _ => return,
            },
            _ => return,
        };
        let graph = scene.graph();
        let Some(target) = graph.index_of(target) else { return };
        let stamp = self.bfs_from(scene, node, max_hops);
        if self.bfs_mark[target as usize] != stamp {
            return;
        }
        let mut at = target;
        while at != node {
            self.nav.route.push(graph.id(at).to_string());
            at = self.bfs_parent[at as usize];
        }
        self.nav.route.reverse();
    }
}
