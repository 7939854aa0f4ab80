//! One episode run on a worker: instantiate (or reuse) the arm's modules, run the loop, score.

use std::sync::{Arc, Mutex};

use vlnbound_agent::episode::StepRecord;
use vlnbound_agent::{LoopConfig, LoopWorkspace, Modules};
use vlnbound_core::metrics::{score_episode, validate_trajectory};
use vlnbound_core::modules::PlanUsage;
use vlnbound_core::{MatchScores, TrajectoryPoint};

use super::modules::{ArmModules, ModuleFactory};
use super::record::failed_outcome;
use super::{ExperimentEpisodes, ResultRecord, TimingRecord};
use crate::config::{Experiment, Role};

/// One unit of work: episode `episode` of arm `arm` under seed `seed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkItem {
    /// Episode index in the world.
    pub episode: usize,
    /// Arm index in the experiment.
    pub arm: usize,
    /// The seed value.
    pub seed: u64,
}

/// What a finished job hands back.
pub struct JobOutput {
    /// The deterministic result.
    pub result: ResultRecord,
    /// Latencies.
    pub timing: TimingRecord,
    /// Per-step records, when the experiment records them.
    pub steps: Option<Vec<StepRecord>>,
}

/// Reusable per-worker state: the loop workspace and the instantiated modules of each arm.
#[derive(Default)]
struct WorkerState {
    workspace: LoopWorkspace,
    arms: Vec<Option<ArmModules>>,
}

/// Everything the jobs share.
pub struct JobContext {
    /// The experiment.
    pub exp: Arc<Experiment>,
    /// Episodes and scenes.
    pub world: Arc<ExperimentEpisodes>,
    /// What every arm's modules are instantiated from.
    pub factory: Arc<ModuleFactory>,
    /// The episode loop's parameters.
    pub loop_config: LoopConfig,
    states: Mutex<Vec<WorkerState>>,
}

impl JobContext {
    /// A context for a run.
    pub fn new(
        exp: Arc<Experiment>,
        world: Arc<ExperimentEpisodes>,
        factory: Arc<ModuleFactory>,
        loop_config: LoopConfig,
    ) -> Self {
        Self { exp, world, factory, loop_config, states: Mutex::new(Vec::new()) }
    }

    /// Runs one item. Module errors end the episode as failed inside the record; this never
    /// panics on module output.
    pub fn run(&self, item: WorkItem) -> JobOutput {
        let mut state = self.states.lock().unwrap_or_else(|p| p.into_inner()).pop().unwrap_or_default();
        let out = self.run_with(&mut state, item);
        self.states.lock().unwrap_or_else(|p| p.into_inner()).push(state);
        out
    }

    fn run_with(&self, state: &mut WorkerState, item: WorkItem) -> JobOutput {
        let ep = &self.world.episodes[item.episode];
        let arm = &self.exp.arms[item.arm];
        if state.arms.len() < self.exp.arms.len() {
            state.arms.resize_with(self.exp.arms.len(), || None);
        }
        let slot = &mut state.arms[item.arm];
        if slot.is_none() {
            match self.factory.instantiate(item.arm, ep) {
                Ok(m) => *slot = Some(m),
                Err(e) => return self.failed(item, &format!("cannot instantiate modules: {e}")),
            }
        }
        let Some(modules) = slot.as_mut() else { return self.failed(item, "modules missing") };
        if self.factory.per_episode_planner(item.arm) {
            match self.factory.planner(item.arm, ep) {
                Ok(p) => modules.planner = p,
                Err(e) => return self.failed(item, &format!("cannot build the planner: {e}")),
            }
        }
        let ctx = ep.context(item.seed);
        let scene = self.world.scene_of(ep);
        let mapper = self.factory.mapper_of(item.arm).as_ref();
        let loop_config =
            LoopConfig { audit_perception: arm.role == Role::Real || self.exp.audit_perception, ..self.loop_config };
        let rec = state.workspace.run_episode(
            &ctx,
            scene,
            Modules {
                perception: &mut modules.perception,
                mapper,
                planner: modules.planner.as_mut(),
                navigator: modules.navigator.as_mut(),
            },
            &loop_config,
        );
        if rec.failed() {
            // A module that failed may hold a broken state: rebuild it for the next episode.
            state.arms[item.arm] = None;
        }
        let graph = scene.graph();
        let reference = &self.world.references[item.episode];
        let nodes = rec
            .trajectory_nodes(graph)
            .and_then(|n| validate_trajectory(graph, &ep.instr_id, reference, &n).map(|()| n));
        let nodes = match nodes {
            Ok(n) => n,
            Err(e) => return self.failed(item, &format!("loop: invalid trajectory: {e}")),
        };
        let metrics = score_episode(graph, reference, &nodes);
        let scores = rec.graph.match_against(&rec.ideal_graph, self.exp.lambda);
        let result = ResultRecord::from_episode(&arm.name, item.seed, &rec, metrics, scores);
        let timing = TimingRecord::from_episode(&arm.name, item.seed, &rec);
        let steps = self.exp.record_steps.then(|| rec.steps.clone());
        JobOutput { result, timing, steps }
    }

    /// The record of an episode that produced no trajectory: the agent stays at the start.
    pub fn failed(&self, item: WorkItem, reason: &str) -> JobOutput {
        let ep = &self.world.episodes[item.episode];
        let arm = &self.exp.arms[item.arm];
        let graph = self.world.scene_of(ep).graph();
        let reference = &self.world.references[item.episode];
        let metrics = score_episode(graph, reference, &reference[..1]);
        let result = ResultRecord {
            arm: arm.name.clone(),
            seed: item.seed,
            instr_id: ep.instr_id.clone(),
            scan: ep.scan.clone(),
            outcome: failed_outcome(reason),
            failure: Some(reason.to_string()),
            trajectory: vec![TrajectoryPoint {
                viewpoint: ep.path[0].clone(),
                heading_rad: ep.heading_rad,
                elevation_rad: 0.0,
            }],
            metrics,
            scores: MatchScores { s_obj: 0.0, s_edge: 0.0, s_match: 0.0, scored: false, empty_time_nodes: 0 },
            time_nodes: 0,
            detections: 0,
            ideal_objects: 0,
            planner_calls: 0,
            usage: PlanUsage::default(),
            fallbacks: 0,
            perception: None,
        };
        let timing = TimingRecord {
            arm: arm.name.clone(),
            seed: item.seed,
            instr_id: ep.instr_id.clone(),
            wall_ms: 0.0,
            perception_ms: 0.0,
            planner_ms: 0.0,
            navigator_ms: 0.0,
        };
        JobOutput { result, timing, steps: None }
    }
}
