//! Shared by the agent's real-data tests, example and bench: load a split with its scenes, run
//! one planner over every episode, score the trajectories.
#![allow(dead_code)]

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use vlnbound_agent::planner::{LandmarkConfig, LandmarkPlanner, OraclePlanner, RandomWalkConfig, RandomWalkPlanner};
use vlnbound_agent::{
    EpisodeRecord, IdealPerception, LoopConfig, LoopWorkspace, Modules, NormalizingMapper, Scene, SkillNavigator,
};
use vlnbound_core::metrics::{EpisodeMetrics, Summary, score_episode, validate_trajectory};
use vlnbound_core::{
    EpisodeContext, ModuleError, Observation, Perception, PerceptionInput, Planner, Split, VocabularyMapper,
};
use vlnbound_r2r::Dataset;
use vlnbound_r2r::objects::{ObjectSources, TableOptions};

#[allow(unused_imports)]
pub use vlnbound_testkit::data_dir;

/// A split with one scene per scan.
pub struct World {
    pub dataset: Dataset,
    pub scenes: BTreeMap<String, Scene>,
}

impl World {
    pub fn load(data_dir: &std::path::Path, split: Split) -> World {
        Self::load_with(data_dir, split, &TableOptions::default())
    }

    /// With table options (e.g. the annotated doors of 5q7pvUzZiYa).
    pub fn load_with(data_dir: &std::path::Path, split: Split, options: &TableOptions) -> World {
        let dataset = Dataset::load(data_dir, split).expect("split loads");
        let sources = ObjectSources::load(data_dir).expect("label tables load");
        let mut scenes = BTreeMap::new();
        for (scan, graph) in dataset.graphs() {
            let (table, _) = sources.table(data_dir, scan, options).expect("object table loads");
            scenes.insert(scan.clone(), Scene::new(graph.clone(), table).expect("scene"));
        }
        World { dataset, scenes }
    }

    pub fn contexts(&self, seed: u64) -> Vec<EpisodeContext> {
        self.dataset.episodes().iter().map(|e| e.context(seed)).collect()
    }
}

/// The planners compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Landmark,
    RandomWalk,
    Oracle,
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Landmark, Kind::RandomWalk, Kind::Oracle];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Landmark => "landmark",
            Kind::RandomWalk => "random-walk",
            Kind::Oracle => "oracle",
        }
    }

    pub fn build(self, world: &World, landmark: LandmarkConfig) -> Box<dyn Planner> {
        self.build_with(world, landmark, Arc::new(NormalizingMapper))
    }

    pub fn build_with(
        self,
        world: &World,
        landmark: LandmarkConfig,
        mapper: Arc<dyn VocabularyMapper>,
    ) -> Box<dyn Planner> {
        match self {
            Kind::Landmark => Box::new(LandmarkPlanner::new(landmark, mapper).expect("config")),
            Kind::RandomWalk => Box::new(RandomWalkPlanner::new(RandomWalkConfig::default())),
            Kind::Oracle => {
                let paths: HashMap<String, Vec<String>> =
                    world.dataset.episodes().iter().map(|e| (e.instr_id.clone(), e.path.clone())).collect();
                Box::new(OraclePlanner::with_paths(paths))
            }
        }
    }
}

/// Sees nothing: the planner's fallbacks alone.
pub struct Blind;
impl Perception for Blind {
    fn observe(&mut self, _: &PerceptionInput) -> Result<Observation, ModuleError> {
        Ok(Observation { vocabulary: "matterport-raw".into(), detections: Vec::new() })
    }
}

/// Runs `planner` over `contexts` with ideal perception; returns the records.
pub fn run_all(
    world: &World,
    contexts: &[EpisodeContext],
    planner: &mut dyn Planner,
    config: &LoopConfig,
) -> Vec<EpisodeRecord> {
    run_all_with(world, contexts, planner, &mut IdealPerception::default(), &NormalizingMapper, config)
}

/// Runs `planner` over `contexts` with `perception` and `mapper`; returns the records.
pub fn run_all_with(
    world: &World,
    contexts: &[EpisodeContext],
    planner: &mut dyn Planner,
    perception: &mut dyn Perception,
    mapper: &dyn VocabularyMapper,
    config: &LoopConfig,
) -> Vec<EpisodeRecord> {
    let mut ws = LoopWorkspace::new();
    let mut navigator = SkillNavigator::default();
    contexts
        .iter()
        .map(|ctx| {
            let scene = &world.scenes[&ctx.scan];
            ws.run_episode(
                ctx,
                scene,
                Modules { perception: &mut *perception, mapper, planner: &mut *planner, navigator: &mut navigator },
                config,
            )
        })
        .collect()
}

/// Validates and scores every record against its reference path.
pub fn score_all(world: &World, records: &[EpisodeRecord]) -> Vec<EpisodeMetrics> {
    records
        .iter()
        .map(|rec| {
            let i = world.dataset.episode_index(&rec.instr_id).expect("known instr_id");
            let graph = &world.scenes[&rec.scan].graph();
            let nodes = rec.trajectory_nodes(graph).expect("trajectory of known viewpoints");
            let reference = world.dataset.reference(i);
            validate_trajectory(graph, &rec.instr_id, reference, &nodes).expect("valid trajectory");
            score_episode(graph, reference, &nodes)
        })
        .collect()
}

pub fn summary_line(name: &str, s: &Summary) -> String {
    format!(
        "{name:<12} n={:<5} SR={:>5.1}% [{:>4.1},{:>4.1}] OSR={:>5.1}% SPL={:>5.1}% NE={:>5.2} m TL={:>5.2} m steps={:>4.2}",
        s.episodes,
        100.0 * s.sr,
        100.0 * s.sr_ci95.0,
        100.0 * s.sr_ci95.1,
        100.0 * s.osr,
        100.0 * s.spl,
        s.nav_error_m,
        s.trajectory_length_m,
        s.steps
    )
}
