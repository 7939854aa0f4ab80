//! Per-worker scratch state of the episode loop, reused across episodes so the hot path does
//! not rebuild per-scan data or reallocate its buffers.

use std::collections::VecDeque;

use nalgebra::Point3;
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::{NavigableViewpoint, PlanReason};
use vlnbound_core::{
    Detection, Navigator, NavigatorInput, OrientedBox, Perception, PerceptionInput, Planner, PlannerInput, SceneObject,
    TemporalObjectGraph, VocabularyMapper,
};

use super::audit::PerceptionAudit;
use super::candidates::FurtherCache;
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
    pub(super) bfs_mark: Vec<u32>,
    pub(super) bfs_stamp: u32,
    pub(super) bfs_queue: VecDeque<(NodeIdx, u32)>,
    /// Nodes in the order the last breadth-first search reached them, with their hops.
    pub(super) bfs_order: Vec<(NodeIdx, u32)>,
    /// Breadth-first parents (valid where `bfs_mark` holds the current stamp).
    pub(super) bfs_parent: Vec<NodeIdx>,
    /// Breadth-first hop counts (valid where `bfs_mark` holds the current stamp).
    pub(super) bfs_hops: Vec<u32>,
    /// Viewpoints visited so far, as node indices (`plan.visited` in the graph's terms).
    pub(super) visited_nodes: Vec<NodeIdx>,
    /// The candidates' paths further that way, per viewpoint of the current scan.
    pub(super) further: FurtherCache,
    /// Those of the scenes seen before (most recent last), kept across scene switches: a worker
    /// alternates between scans (one chunk per scan and arm), and the paths depend on the scan only.
    further_parked: Vec<((String, usize), FurtherCache)>,
}

/// Scenes whose candidate paths a workspace keeps besides the current one.
const PARKED_SCENES: usize = 16;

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
            bfs_order: Vec::new(),
            bfs_parent: Vec::new(),
            bfs_hops: Vec::new(),
            visited_nodes: Vec::new(),
            further: FurtherCache::default(),
            further_parked: Vec::new(),
        }
    }

    /// Forgets every cache.
    pub fn clear(&mut self) {
        self.scene_key = (String::new(), 0);
        self.further = FurtherCache::default();
        self.further_parked.clear();
        self.inputs.clear();
        self.ideal_names.clear();
        self.labels.clear();
    }

    /// Makes the caches valid for `scene` and `mapper`.
    pub(crate) fn prepare(&mut self, scene: &Scene, mapper: &dyn VocabularyMapper) {
        let key_addr = scene as *const Scene as usize;
        if self.scene_key.0 != scene.scan() || self.scene_key.1 != key_addr {
            let new_key = (scene.scan().to_string(), key_addr);
            let old_key = std::mem::replace(&mut self.scene_key, new_key);
            let n = scene.graph().len();
            let parked = match self.further_parked.iter().position(|(k, _)| *k == self.scene_key) {
                Some(i) => self.further_parked.remove(i).1,
                None => FurtherCache::fresh(n),
            };
            let old = std::mem::replace(&mut self.further, parked);
            if !old_key.0.is_empty() {
                if self.further_parked.len() == PARKED_SCENES {
                    self.further_parked.remove(0);
                }
                self.further_parked.push((old_key, old));
            }
            self.inputs.clear();
            self.inputs.resize_with(n, || None);
            self.ideal_names.clear();
            self.ideal_names.resize_with(n, || None);
            self.bfs_mark.clear();
            self.bfs_mark.resize(n, 0);
            self.bfs_parent.clear();
            self.bfs_parent.resize(n, 0);
            self.bfs_hops.clear();
            self.bfs_hops.resize(n, 0);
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
            frames: vlnbound_core::Frames::default(),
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

    /// The perception audit of `detections` (labels mapped) against the ideal objects of `node`,
    /// their labels mapped the same way (objects the mapper drops are left out, as in `G_ideal`).
    pub(crate) fn audit_step(
        &mut self,
        scene: &Scene,
        mapper: &dyn VocabularyMapper,
        node: NodeIdx,
        detections: &[Detection],
    ) -> PerceptionAudit {
        let labels = &mut self.labels;
        let mapped: Vec<(String, &OrientedBox)> = scene
            .visible(node)
            .filter_map(|o| labels.map(mapper, scene.ideal_vocabulary(), &o.raw_name).map(|l| (l.to_string(), &o.bbox)))
            .collect();
        let ideal: Vec<(&str, &OrientedBox)> = mapped.iter().map(|(l, b)| (l.as_str(), *b)).collect();
        PerceptionAudit::of(&ideal, detections)
    }

    /// Fills `self.nav.navigable` with `V_nav`: `node` first, then every viewpoint within
    /// `hops` graph hops in breadth-first order (neighbours by index).
    pub(crate) fn fill_navigable(&mut self, scene: &Scene, node: NodeIdx, hops: u32) {
        let graph = scene.graph();
        if hops > 1 {
            self.bfs_from(scene, node, hops);
        }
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
                nav.push(NavigableViewpoint {
                    viewpoint: graph.id(v).to_string(),
                    position_in_world: graph.position(v),
                    hops: h,
                });
            }
            len += 1;
        };
        put(node, 0);
        if hops == 1 {
            for &(v, _) in graph.neighbors(node) {
                put(v, 1);
            }
        } else {
            for &(v, h) in &self.bfs_order[1..] {
                put(v, h);
            }
        }
        nav.truncate(len);
    }
}

/// A fresh breadth-first stamp (marks from earlier searches no longer match).
pub(super) fn next_stamp(stamp: &mut u32, marks: &mut [u32]) -> u32 {
    *stamp = stamp.wrapping_add(1);
    if *stamp == 0 {
        marks.iter_mut().for_each(|m| *m = 0);
        *stamp = 1;
    }
    *stamp
}
