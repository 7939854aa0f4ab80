//! Per-worker scratch state of the episode loop, reused across episodes so the hot path does
//! not rebuild per-scan data or reallocate its buffers.

use std::collections::VecDeque;

use nalgebra::Point3;
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::{NavigableViewpoint, PlanReason};
use vlnbound_core::{
    Navigator, NavigatorInput, Perception, PerceptionInput, Planner, PlannerInput, SceneObject, Skill, TemporalObjectGraph, VocabularyMapper,
};

use crate::mapper::LabelCache;
use crate::scene::Scene;

/// The four modules of one episode.
pub struct Modules<'a> {
    /// Perception.
    pub perception: &'a mut dyn Perception,
    /// Vocabulary mapper (shared, read-only).
    pub mapper: &'a dyn VocabularyMapper,
    /// Slow planner.
    pub planner: &'a mut dyn Planner,
    /// Fast navigator.
    pub navigator: &'a mut dyn Navigator,
}

/// Reusable state of the episode loop: one per worker thread.
///
/// It caches, per scan, the perception input of every viewpoint (its ideal objects) and the
/// mapped ideal names, and, per mapper, the label mappings. Caches follow the scene (by scan id
/// and address) and the mapper (by address) automatically; call [`LoopWorkspace::clear`] if a
/// scene or mapper is rebuilt in place.
#[derive(Debug)]
pub struct LoopWorkspace {
    scene_key: (String, usize),
    inputs: Vec<Option<PerceptionInput>>,
    ideal_names: Vec<Option<Vec<String>>>,
    ideal_generation: u64,
    pub(crate) labels: LabelCache,
    pub(crate) nav: NavigatorInput,
    /// Node index of each entry of `nav.navigable`.
    pub(crate) nav_nodes: Vec<NodeIdx>,
    pub(crate) plan: PlannerInput,
    bfs_mark: Vec<u32>,
    bfs_stamp: u32,
    bfs_queue: VecDeque<(NodeIdx, u32)>,
    /// Breadth-first parents of the route search (valid where `bfs_mark` holds the stamp).
    bfs_parent: Vec<NodeIdx>,
}

impl Default for LoopWorkspace {
    fn default() -> Self {
        Self::new()
    }
}

impl LoopWorkspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            scene_key: (String::new(), 0),
            inputs: Vec::new(),
            ideal_names: Vec::new(),
            ideal_generation: 0,
            labels: LabelCache::new(),
            nav: NavigatorInput {
                t: 0,
                viewpoint: String::new(),
                position_in_world: Point3::origin(),
                heading_rad: 0.0,
                detections: Vec::new(),
                subgoal: None,
                navigable: Vec::new(),
                route: Vec::new(),
            },
            nav_nodes: Vec::new(),
            plan: PlannerInput {
                t: 0,
                viewpoint: String::new(),
                heading_rad: 0.0,
                graph: TemporalObjectGraph::new(),
                detections: Vec::new(),
                candidates: Vec::new(),
                visited: Vec::new(),
                reason: PlanReason::Start,
            },
            bfs_mark: Vec::new(),
            bfs_stamp: 0,
            bfs_queue: VecDeque::new(),
            bfs_parent: Vec::new(),
        }
    }

    /// Forgets every cache.
    pub fn clear(&mut self) {
        self.scene_key = (String::new(), 0);
        self.inputs.clear();
        self.ideal_names.clear();
        self.labels.clear();
    }

    /// Makes the caches valid for `scene` and `mapper`.
    pub(crate) fn prepare(&mut self, scene: &Scene, mapper: &dyn VocabularyMapper) {
        let key_addr = scene as *const Scene as usize;
        if self.scene_key.0 != scene.scan() || self.scene_key.1 != key_addr {
            self.scene_key = (scene.scan().to_string(), key_addr);
            let n = scene.graph().len();
            self.inputs.clear();
            self.inputs.resize_with(n, || None);
            self.ideal_names.clear();
            self.ideal_names.resize_with(n, || None);
            self.bfs_mark.clear();
            self.bfs_mark.resize(n, 0);
            self.bfs_parent.clear();
            self.bfs_parent.resize(n, 0);
            self.bfs_stamp = 0;
        }
        self.labels.bind(mapper);
        if self.labels.generation() != self.ideal_generation {
            self.ideal_generation = self.labels.generation();
            self.ideal_names.iter_mut().for_each(|n| *n = None);
        }
    }

    /// The perception input at `node` (built once per scan and viewpoint).
    pub(crate) fn input_for(&mut self, scene: &Scene, node: NodeIdx) -> &mut PerceptionInput {
        self.inputs[node as usize].get_or_insert_with(|| PerceptionInput {
            scan: scene.scan().to_string(),
            viewpoint: scene.graph().id(node).to_string(),
            t: 0,
            position_in_world: scene.graph().position(node),
            heading_rad: 0.0,
            // Modules see the objects, not which other viewpoints see them: leaving
            // `visible_from` out keeps the input (and what crosses a plugin boundary) small.
            ideal: scene.visible(node).map(|o| SceneObject { visible_from: Vec::new(), ..o.clone() }).collect(),
            frames: Vec::new(),
        })
    }

    /// The distinct mapped ideal names at `node`, sorted.
    pub(crate) fn ideal_names_for(&mut self, scene: &Scene, mapper: &dyn VocabularyMapper, node: NodeIdx) -> &[String] {
        let labels = &mut self.labels;
        self.ideal_names[node as usize].get_or_insert_with(|| {
            let mut names: Vec<String> = scene
                .visible(node)
                .filter_map(|o| labels.map(mapper, scene.ideal_vocabulary(), &o.raw_name).map(str::to_string))
                .collect();
            names.sort_unstable();
            names.dedup();
            names
        })
    }

    /// Fills `self.nav.navigable` with `V_nav`: `node` first, then every viewpoint within
    /// `hops` graph hops in breadth-first order (neighbours by index).
    pub(crate) fn fill_navigable(&mut self, scene: &Scene, node: NodeIdx, hops: u32) {
        let graph = scene.graph();
        let nav = &mut self.nav.navigable;
        let nodes = &mut self.nav_nodes;
        nodes.clear();
        let mut len = 0usize;
        let mut put = |v: NodeIdx, h: u32| {
            nodes.push(v);
            if len < nav.len() {
                let slot = &mut nav[len];
                slot.viewpoint.clear();
                slot.viewpoint.push_str(graph.id(v));
                slot.position_in_world = graph.position(v);
                slot.hops = h;
            } else {
                nav.push(NavigableViewpoint { viewpoint: graph.id(v).to_string(), position_in_world: graph.position(v), hops: h });
            }
            len += 1;
        };
        put(node, 0);
        if hops == 1 {
            for &(v, _) in graph.neighbors(node) {
                put(v, 1);
            }
        } else {
            let stamp = next_stamp(&mut self.bfs_stamp, &mut self.bfs_mark);
            self.bfs_mark[node as usize] = stamp;
            self.bfs_queue.clear();
            self.bfs_queue.push_back((node, 0));
            while let Some((u, h)) = self.bfs_queue.pop_front() {
                if h == hops {
                    continue;
                }
                for &(v, _) in graph.neighbors(u) {
                    if self.bfs_mark[v as usize] != stamp {
                        self.bfs_mark[v as usize] = stamp;
                        put(v, h + 1);
                        self.bfs_queue.push_back((v, h + 1));
                    }
                }
            }
        }
        nav.truncate(len);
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
        let stamp = next_stamp(&mut self.bfs_stamp, &mut self.bfs_mark);
        self.bfs_mark[node as usize] = stamp;
        self.bfs_queue.clear();
        self.bfs_queue.push_back((node, 0));
        let mut found = false;
        while let Some((u, h)) = self.bfs_queue.pop_front() {
            if u == target {
                found = true;
                break;
            }
            if h == max_hops {
                continue;
            }
            for &(v, _) in graph.neighbors(u) {
                if self.bfs_mark[v as usize] != stamp {
                    self.bfs_mark[v as usize] = stamp;
                    self.bfs_parent[v as usize] = u;
                    self.bfs_queue.push_back((v, h + 1));
                }
            }
        }
        if !found {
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

/// A fresh breadth-first stamp (marks from earlier searches no longer match).
fn next_stamp(stamp: &mut u32, marks: &mut [u32]) -> u32 {
    *stamp = stamp.wrapping_add(1);
    if *stamp == 0 {
        marks.iter_mut().for_each(|m| *m = 0);
        *stamp = 1;
    }
    *stamp
}
