//! A scan as the episode loop sees it: its navigation graph, its object table, and per-viewpoint
//! data precomputed once per scan so the loop does no string lookups per step.

use vlnbound_core::graph::NodeIdx;
use vlnbound_core::{NavGraph, ObjectTable, SceneObject};

use crate::AgentError;

/// The vocabulary of ideal object labels (`SceneObject::raw_name`) of real scans.
pub const MATTERPORT_RAW: &str = "matterport-raw";

/// One scan: navigation graph, object table and the precomputed visibility index.
///
/// A `Scene` is immutable and `Sync`: build it once per scan and share it between threads.
#[derive(Debug)]
pub struct Scene {
    graph: NavGraph,
    objects: ObjectTable,
    ideal_vocabulary: String,
    visible_by_node: Vec<Vec<u32>>,
}

impl Scene {
    /// Builds a scene; the graph and the table must belong to the same scan. Ideal labels are
    /// taken to be in the [`MATTERPORT_RAW`] vocabulary (see [`Scene::with_ideal_vocabulary`]).
    pub fn new(graph: NavGraph, objects: ObjectTable) -> Result<Self, AgentError> {
        if graph.scan() != objects.scan() {
            return Err(AgentError::SceneMismatch {
                graph_scan: graph.scan().to_string(),
                objects_scan: objects.scan().to_string(),
            });
        }
        let visible_by_node = graph.ids().iter().map(|id| objects.visible_indices(id).to_vec()).collect();
        Ok(Self { graph, objects, ideal_vocabulary: MATTERPORT_RAW.to_string(), visible_by_node })
    }

    /// A scene whose objects are all invisible (an empty table): for planners that ignore
    /// perception and for tests.
    pub fn without_objects(graph: NavGraph) -> Self {
        let objects = ObjectTable::new(graph.scan().to_string(), Vec::new());
        let visible_by_node = vec![Vec::new(); graph.len()];
        Self { graph, objects, ideal_vocabulary: MATTERPORT_RAW.to_string(), visible_by_node }
    }

    /// Sets the vocabulary that ideal labels (`raw_name`) are in (the synthetic world uses its own).
    pub fn with_ideal_vocabulary(mut self, vocabulary: impl Into<String>) -> Self {
        self.ideal_vocabulary = vocabulary.into();
        self
    }

    /// The scan id.
    pub fn scan(&self) -> &str {
        self.graph.scan()
    }

    /// The navigation graph.
    pub fn graph(&self) -> &NavGraph {
        &self.graph
    }

    /// The object table.
    pub fn objects(&self) -> &ObjectTable {
        &self.objects
    }

    /// The vocabulary of the ideal labels.
    pub fn ideal_vocabulary(&self) -> &str {
        &self.ideal_vocabulary
    }

    /// The objects viewpoint `node` sees, in table order (the fixed ideal ordering).
    pub fn visible(&self, node: NodeIdx) -> impl Iterator<Item = &SceneObject> {
        let objects = self.objects.objects();
        self.visible_by_node
            .get(node as usize)
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .map(move |&i| &objects[i as usize])
    }

    /// Number of objects viewpoint `node` sees.
    pub fn visible_count(&self, node: NodeIdx) -> usize {
        self.visible_by_node.get(node as usize).map_or(0, Vec::len)
    }
}
