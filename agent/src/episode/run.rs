//! The loop itself.
//!
//! One episode is [`LoopWorkspace::begin`] (checks and resets), then per time node three
//! phases: [`perceive`](LoopWorkspace::perceive) (observation, mapping, both graphs),
//! [`decide`](LoopWorkspace::decide) (navigator, and the planner when the navigator asks), and
//! [`take_move`](LoopWorkspace::take_move) (walk the graph path, record it). Every step that
//! gets past perception is closed by [`OpenStep::finish`], whichever way it ends.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::Point3;
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::{NavigatorOutput, PlanReason};
use vlnbound_core::{
    Decision, EpisodeContext, ModuleError, Navigator, Observation, Perception, Planner, Skill, TrajectoryPoint,
    VocabularyMapper, heading_of,
};

use super::record::add_usage;
use super::{
    EpisodeOutcome, EpisodeRecord, EpisodeTiming, LoopConfig, LoopWorkspace, ModuleRole, Modules, PlanRecord,
    StepAction, StepRecord, StepTiming, StopBy,
};
use crate::scene::Scene;

/// Runs one episode with a fresh workspace. For many episodes, keep a [`LoopWorkspace`] per
/// worker and call [`LoopWorkspace::run_episode`] instead (it reuses per-scan caches).
pub fn run_episode(
    ctx: &EpisodeContext,
    scene: &Scene,
    perception: &mut dyn Perception,
    mapper: &dyn VocabularyMapper,
    planner: &mut dyn Planner,
    navigator: &mut dyn Navigator,
    config: &LoopConfig,
) -> EpisodeRecord {
    LoopWorkspace::new().run_episode(ctx, scene, Modules { perception, mapper, planner, navigator }, config)
}

/// Now, when the loop measures latencies (`None` keeps `Instant::now` off the hot path).
fn start_timer(config: &LoopConfig) -> Option<Instant> {
    config.measure_latency.then(Instant::now)
}

fn elapsed_ns(start: Option<Instant>) -> u64 {
    start.map_or(0, |s| s.elapsed().as_nanos() as u64)
}

fn failed(role: ModuleRole, error: ModuleError) -> EpisodeOutcome {
    EpisodeOutcome::Failed { role, error }
}

/// Where the agent stands at one time node: what every phase of a step reads.
struct Here<'s> {
    scene: &'s Scene,
    config: &'s LoopConfig,
    /// The current viewpoint.
    node: NodeIdx,
    /// Heading of arrival, radians.
    heading_rad: f64,
    /// The time node; also the number of moves made, since each move opens the next node.
    t: u32,
}

/// A step being recorded: its record, its latencies, and when it began.
struct OpenStep {
    record: StepRecord,
    timing: StepTiming,
    started: Option<Instant>,
}

impl OpenStep {
    /// Closes the step: its total latency, then the record and the timing appended to the
    /// episode (kept aligned, one entry each per step).
    fn finish(mut self, rec: &mut EpisodeRecord) {
        self.timing.step_ns = elapsed_ns(self.started);
        rec.steps.push(self.record);
        rec.timing.steps.push(self.timing);
    }
}

/// A move the navigator chose.
struct Move {
    to: String,
    skill: Skill,
    target_point: Option<Point3<f64>>,
    subgoal_done: bool,
}

/// What the decision phase of a step ended with.
enum Decided {
    Move(Move),
    End(EpisodeOutcome),
}

impl LoopWorkspace {
    /// Runs one episode (see the [module docs](super) for the lifecycle). Never panics on module
    /// output: errors end the episode as [`EpisodeOutcome::Failed`].
    pub fn run_episode(
        &mut self,
        ctx: &EpisodeContext,
        scene: &Scene,
        m: Modules<'_>,
        config: &LoopConfig,
    ) -> EpisodeRecord {
        let episode_start = start_timer(config);
        let mut rec = EpisodeRecord {
            instr_id: ctx.instr_id.clone(),
            scan: ctx.scan.clone(),
            trajectory: Vec::new(),
            steps: Vec::new(),
            graph: Default::default(),
            ideal_graph: Default::default(),
            outcome: EpisodeOutcome::MaxSteps,
            planner_calls: 0,
            usage: Default::default(),
            audit: None,
            timing: EpisodeTiming::default(),
        };
        if let Err(outcome) = self.run_steps(ctx, scene, m, config, &mut rec) {
            rec.outcome = outcome;
        }
        rec.graph = std::mem::take(&mut self.plan.graph);
        rec.timing.total_ns = elapsed_ns(episode_start);
        rec
    }

    /// The episode's time nodes, until one ends it; `Err` holds how it ended.
    fn run_steps(
        &mut self,
        ctx: &EpisodeContext,
        scene: &Scene,
        mut m: Modules<'_>,
        config: &LoopConfig,
        rec: &mut EpisodeRecord,
    ) -> Result<(), EpisodeOutcome> {
        let start = self.begin(ctx, scene, &mut m, config, rec)?;
        let mut here = Here { scene, config, node: start, heading_rad: ctx.heading_rad, t: 0 };
        let mut pending_stop: Option<StopBy> = None;
        loop {
            // A failed perception ends the episode before the step has anything to record.
            let mut step = self.perceive(&here, &mut m, rec)?;
            let decided = match pending_stop {
                // The agent perceives once more where a completed stop-after subgoal left it.
                Some(by) => Decided::End(EpisodeOutcome::Stopped(by)),
                None if here.t >= config.max_steps => Decided::End(EpisodeOutcome::MaxSteps),
                None => self.decide(&here, &mut m, rec, &mut step),
            };
            let next = match decided {
                Decided::End(outcome) => ControlFlow::Break(outcome),
                Decided::Move(mv) => self.take_move(ctx, &mut here, mv, rec, &mut step.record),
            };
            step.finish(rec);
            match next {
                ControlFlow::Continue(stop) => pending_stop = stop,
                ControlFlow::Break(outcome) => return Err(outcome),
            }
        }
    }

    /// Checks the episode against the scene, records the start and resets every module;
    /// returns the start viewpoint.
    fn begin(
        &mut self,
        ctx: &EpisodeContext,
        scene: &Scene,
        m: &mut Modules<'_>,
        config: &LoopConfig,
        rec: &mut EpisodeRecord,
    ) -> Result<NodeIdx, EpisodeOutcome> {
        self.plan.graph = Default::default();
        self.nav.subgoal = None;
        config.validate().map_err(|e| failed(ModuleRole::Loop, e.into()))?;
        if ctx.scan != scene.scan() {
            let msg =
                format!("{}: episode is on scan `{}` but the scene is scan `{}`", ctx.instr_id, ctx.scan, scene.scan());
            return Err(failed(ModuleRole::Loop, ModuleError::incompatible(msg)));
        }
        let Some(start) = scene.graph().index_of(&ctx.start_viewpoint) else {
            let msg =
                format!("{}: start viewpoint `{}` is not in scan `{}`", ctx.instr_id, ctx.start_viewpoint, ctx.scan);
            return Err(failed(ModuleRole::Loop, ModuleError::incompatible(msg)));
        };
        rec.trajectory.push(TrajectoryPoint {
            viewpoint: ctx.start_viewpoint.clone(),
            heading_rad: ctx.heading_rad,
            elevation_rad: 0.0,
        });
        self.prepare(scene, m.mapper);
        m.perception.reset(ctx).map_err(|e| failed(ModuleRole::Perception, e))?;
        m.planner.reset(ctx).map_err(|e| failed(ModuleRole::Planner, e))?;
        m.navigator.reset(ctx).map_err(|e| failed(ModuleRole::Navigator, e))?;
        self.plan.visited.clear();
        self.plan.visited.push(ctx.start_viewpoint.clone());
        self.visited_nodes.clear();
        self.visited_nodes.push(start);
        Ok(start)
    }

    /// The perception phase: observe, map the labels, add time node `t` to both graphs (and
    /// audit it, when the loop audits); opens the step.
    fn perceive(
        &mut self,
        here: &Here<'_>,
        m: &mut Modules<'_>,
        rec: &mut EpisodeRecord,
    ) -> Result<OpenStep, EpisodeOutcome> {
        let (scene, node) = (here.scene, here.node);
        let started = start_timer(here.config);
        let mut timing = StepTiming::default();
        let input = self.input_for(scene, node);
        input.t = here.t;
        input.heading_rad = here.heading_rad;
        let ts = start_timer(here.config);
        let obs = m.perception.observe(input);
        timing.perception_ns = elapsed_ns(ts);
        let Observation { vocabulary, mut detections } = obs.map_err(|e| failed(ModuleRole::Perception, e))?;
        let n_detections = detections.len() as u32;
        // Map labels to the navigation vocabulary; labels the mapper drops are removed, and
        // counted by label when the loop audits (a detector whose label set the mapper does not
        // cover must not lose its detections silently).
        let labels = &mut self.labels;
        let mut unmapped: BTreeMap<String, u32> = BTreeMap::new();
        let audit = here.config.audit_perception;
        detections.retain_mut(|d| match labels.map(m.mapper, &vocabulary, &d.label) {
            Some(mapped) => {
                if d.label != mapped {
                    d.label.clear();
                    d.label.push_str(mapped);
                }
                true
            }
            None => {
                if audit {
                    *unmapped.entry(std::mem::take(&mut d.label)).or_default() += 1;
                }
                false
            }
        });
        // One canonical order for everything downstream (audit, candidates, planner, navigator):
        // the order a perception module happens to return must not reach a tie-break, or two
        // arms observing the same objects would walk different paths.
        crate::order::canonicalize(&mut detections);
        // Time node t in both graphs.
        let viewpoint = scene.graph().id(node);
        let mut names: Vec<&str> = detections.iter().map(|d| d.label.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        self.plan.graph.push(viewpoint, names);
        let ideal_names = self.ideal_names_for(scene, m.mapper, node);
        rec.ideal_graph.push(viewpoint, ideal_names.iter());
        let mut record = StepRecord {
            t: here.t,
            viewpoint: viewpoint.to_string(),
            ideal: scene.visible_count(node) as u32,
            detections: n_detections,
            mapped: detections.len() as u32,
            plans: Vec::new(),
            subgoal: None,
            action: StepAction::End,
            audit: None,
        };
        if audit {
            let mut audit = self.audit_step(scene, m.mapper, node, &detections);
            audit.unmapped = unmapped;
            rec.audit.get_or_insert_with(Default::default).add(&audit);
            record.audit = Some(audit);
        }
        self.nav.detections = detections;
        Ok(OpenStep { record, timing, started })
    }

    /// The decision phase: the navigator's input for this time node, then navigator and
    /// planner until a move or the end; records the subgoal executed last.
    fn decide(
        &mut self,
        here: &Here<'_>,
        m: &mut Modules<'_>,
        rec: &mut EpisodeRecord,
        step: &mut OpenStep,
    ) -> Decided {
        let graph = here.scene.graph();
        self.nav.t = here.t;
        self.nav.viewpoint.clear();
        self.nav.viewpoint.push_str(graph.id(here.node));
        self.nav.position_in_world = graph.position(here.node);
        self.nav.heading_rad = here.heading_rad;
        self.fill_navigable(here.scene, here.node, here.config.navigable_hops);
        let decided = self.navigate(here, m, rec, step);
        step.record.subgoal = self.nav.subgoal.clone();
        decided
    }

    /// Asks the navigator, and the planner whenever the navigator asks, at most
    /// `max_plans_per_step` times.
    fn navigate(
        &mut self,
        here: &Here<'_>,
        m: &mut Modules<'_>,
        rec: &mut EpisodeRecord,
        step: &mut OpenStep,
    ) -> Decided {
        let mut plans_here = 0u32;
        loop {
            // The route of a multi-hop MoveTo follows the subgoal (which a plan may just have set).
            self.fill_route(here.scene, here.node, here.config.route_hops);
            let ts = start_timer(here.config);
            let out = m.navigator.step(&self.nav);
            step.timing.navigator_ns += elapsed_ns(ts);
            let reason = match out {
                Err(e) => return Decided::End(failed(ModuleRole::Navigator, e)),
                Ok(NavigatorOutput::Move { to, skill, target_point, subgoal_done }) => {
                    return Decided::Move(Move { to, skill, target_point, subgoal_done });
                }
                Ok(NavigatorOutput::Stop) => return Decided::End(EpisodeOutcome::Stopped(StopBy::Navigator)),
                Ok(NavigatorOutput::Arrived) => {
                    if self.nav.subgoal.as_ref().is_some_and(|s| s.stop_after) {
                        return Decided::End(EpisodeOutcome::Stopped(StopBy::Subgoal));
                    }
                    self.nav.subgoal = None;
                    PlanReason::SubgoalDone
                }
                Ok(NavigatorOutput::NeedPlan(r)) => r,
            };
            if plans_here >= here.config.max_plans_per_step {
                return Decided::End(EpisodeOutcome::Stuck);
            }
            plans_here += 1;
            if let ControlFlow::Break(outcome) = self.ask_planner(here, reason, m, rec, step) {
                return Decided::End(outcome);
            }
        }
    }

    /// One planner call: fills the planner's input, records the call, and sets the subgoal it
    /// decides; breaks with the outcome when it stops or fails.
    fn ask_planner(
        &mut self,
        here: &Here<'_>,
        reason: PlanReason,
        m: &mut Modules<'_>,
        rec: &mut EpisodeRecord,
        step: &mut OpenStep,
    ) -> ControlFlow<EpisodeOutcome> {
        self.plan.t = here.t;
        self.plan.viewpoint.clone_from(&self.nav.viewpoint);
        self.plan.heading_rad = here.heading_rad;
        self.plan.reason = reason;
        let sector_rad = here.config.candidate_sector_deg.to_radians();
        self.fill_candidates(here.scene, here.node, sector_rad, here.config.route_hops);
        // The planner borrows the detections the navigator holds, without a copy.
        std::mem::swap(&mut self.nav.detections, &mut self.plan.detections);
        let ts = start_timer(here.config);
        let res = m.planner.plan(&self.plan);
        step.timing.planner_ns += elapsed_ns(ts);
        std::mem::swap(&mut self.nav.detections, &mut self.plan.detections);
        rec.planner_calls += 1;
        let out = match res {
            Ok(o) => o,
            Err(e) => return ControlFlow::Break(failed(ModuleRole::Planner, e)),
        };
        add_usage(&mut rec.usage, &out.usage);
        step.record.plans.push(PlanRecord { reason, decision: out.decision.clone(), usage: out.usage });
        match out.decision {
            Decision::Stop => ControlFlow::Break(EpisodeOutcome::Stopped(StopBy::Planner)),
            Decision::Go(sg) => {
                self.nav.subgoal = Some(sg);
                ControlFlow::Continue(())
            }
        }
    }

    /// The move phase: walks to the navigator's target, records the move and opens the next
    /// time node there; continues with the stop a completed stop-after subgoal asks for.
    fn take_move(
        &mut self,
        ctx: &EpisodeContext,
        here: &mut Here<'_>,
        mv: Move,
        rec: &mut EpisodeRecord,
        step: &mut StepRecord,
    ) -> ControlFlow<EpisodeOutcome, Option<StopBy>> {
        let target = match self.target_of(ctx, here, &mv.to) {
            Ok(target) => target,
            Err(msg) => {
                let msg = format!("{} at t={}: {msg}", ctx.instr_id, here.t);
                return ControlFlow::Break(failed(ModuleRole::Loop, ModuleError::failed(msg)));
            }
        };
        let passed = self.walk(here, target, rec);
        let mut stop = None;
        if mv.subgoal_done {
            if self.nav.subgoal.as_ref().is_some_and(|s| s.stop_after) {
                stop = Some(StopBy::Subgoal);
            }
            self.nav.subgoal = None;
        }
        let Move { to, skill, target_point, subgoal_done } = mv;
        step.action = StepAction::Move { to, skill, target_point, subgoal_done, passed };
        here.node = target;
        here.t += 1;
        ControlFlow::Continue(stop)
    }

    /// The node of move target `to`, which must be in `V_nav` (which holds only viewpoints of
    /// the scan); otherwise why the loop cannot execute the move.
    fn target_of(&self, ctx: &EpisodeContext, here: &Here<'_>, to: &str) -> Result<NodeIdx, String> {
        match self.nav.navigable.iter().position(|v| v.viewpoint == to) {
            Some(k) => Ok(self.nav_nodes[k]),
            None => Err(match here.scene.graph().index_of(to) {
                None => format!("navigator moved to `{to}`, which is not a viewpoint of scan `{}`", ctx.scan),
                Some(_) => {
                    format!("navigator moved to `{to}`, which is outside V_nav ({} hops)", here.config.navigable_hops)
                }
            }),
        }
    }

    /// Moves along the shortest path to `target`, recording every viewpoint passed with the
    /// heading of arrival; returns how many viewpoints were entered.
    fn walk(&mut self, here: &mut Here<'_>, target: NodeIdx, rec: &mut EpisodeRecord) -> u32 {
        let (graph, cur) = (here.scene.graph(), here.node);
        let path: Vec<NodeIdx> = if graph.has_edge(cur, target) || cur == target {
            if cur == target { vec![cur] } else { vec![cur, target] }
        } else {
            // In V_nav, hence reachable.
            graph.path(cur, target).unwrap_or_else(|| vec![cur])
        };
        for w in path.windows(2) {
            let d = graph.position(w[1]) - graph.position(w[0]);
            if d.x.hypot(d.y) > 1e-9 {
                here.heading_rad = heading_of(d.x, d.y);
            }
            let id = graph.id(w[1]);
            rec.trajectory.push(TrajectoryPoint {
                viewpoint: id.to_string(),
                heading_rad: here.heading_rad,
                elevation_rad: 0.0,
            });
            self.plan.visited.push(id.to_string());
            self.visited_nodes.push(w[1]);
        }
        (path.len() - 1) as u32
    }
}
