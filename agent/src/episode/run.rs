//! The loop itself.

use std::time::Instant;

use vlnbound_core::graph::NodeIdx;
use vlnbound_core::modules::{NavigatorOutput, PlanReason};
use vlnbound_core::{
    Decision, EpisodeContext, ModuleError, Navigator, Observation, Perception, Planner, TrajectoryPoint,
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

fn elapsed_ns(start: Option<Instant>) -> u64 {
    start.map_or(0, |s| s.elapsed().as_nanos() as u64)
}

/// What the decision phase of a step ended with.
enum Decided {
    Move { to: String, skill: vlnbound_core::Skill, target_point: Option<nalgebra::Point3<f64>>, subgoal_done: bool },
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
        let timer = || config.measure_latency.then(Instant::now);
        let episode_start = timer();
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
        self.run_inner(ctx, scene, m, config, &mut rec);
        rec.graph = std::mem::take(&mut self.plan.graph);
        rec.timing.total_ns = elapsed_ns(episode_start);
        rec
    }

    fn run_inner(
        &mut self,
        ctx: &EpisodeContext,
        scene: &Scene,
        mut m: Modules<'_>,
        config: &LoopConfig,
        rec: &mut EpisodeRecord,
    ) {
        let timer = || config.measure_latency.then(Instant::now);
        let fail = |role, error: ModuleError| EpisodeOutcome::Failed { role, error };
        self.plan.graph = Default::default();
        self.nav.subgoal = None;
        if let Err(e) = config.validate() {
            rec.outcome = fail(ModuleRole::Loop, e.into());
            return;
        }
        let graph = scene.graph();
        if ctx.scan != scene.scan() {
            let msg =
                format!("{}: episode is on scan `{}` but the scene is scan `{}`", ctx.instr_id, ctx.scan, scene.scan());
            rec.outcome = fail(ModuleRole::Loop, ModuleError::incompatible(msg));
            return;
        }
        let Some(start) = graph.index_of(&ctx.start_viewpoint) else {
            let msg =
                format!("{}: start viewpoint `{}` is not in scan `{}`", ctx.instr_id, ctx.start_viewpoint, ctx.scan);
            rec.outcome = fail(ModuleRole::Loop, ModuleError::incompatible(msg));
            return;
        };
        rec.trajectory.push(TrajectoryPoint {
            viewpoint: ctx.start_viewpoint.clone(),
            heading_rad: ctx.heading_rad,
            elevation_rad: 0.0,
        });
        self.prepare(scene, m.mapper);
        for (role, r) in [
            (ModuleRole::Perception, m.perception.reset(ctx)),
            (ModuleRole::Planner, m.planner.reset(ctx)),
            (ModuleRole::Navigator, m.navigator.reset(ctx)),
        ] {
            if let Err(e) = r {
                rec.outcome = fail(role, e);
                return;
            }
        }
        self.plan.visited.clear();
        self.plan.visited.push(ctx.start_viewpoint.clone());
        self.visited_nodes.clear();
        self.visited_nodes.push(start);
        let sector_rad = config.candidate_sector_deg.to_radians();
        let mut cur: NodeIdx = start;
        let mut heading = ctx.heading_rad;
        let mut pending_stop: Option<StopBy> = None;
        let mut moves = 0u32;
        let mut t = 0u32;
        loop {
            let step_start = timer();
            let mut timing = StepTiming::default();
            // Perceive.
            let input = self.input_for(scene, cur);
            input.t = t;
            input.heading_rad = heading;
            let ts = timer();
            let obs = m.perception.observe(input);
            timing.perception_ns = elapsed_ns(ts);
            let Observation { vocabulary, mut detections } = match obs {
                Ok(o) => o,
                Err(e) => {
                    rec.outcome = fail(ModuleRole::Perception, e);
                    return;
                }
            };
            let n_detections = detections.len() as u32;
            // Map labels to the navigation vocabulary; labels the mapper drops are removed.
            let labels = &mut self.labels;
            detections.retain_mut(|d| match labels.map(m.mapper, &vocabulary, &d.label) {
                Some(mapped) => {
                    if d.label != mapped {
                        d.label.clear();
                        d.label.push_str(mapped);
                    }
                    true
                }
                None => false,
            });
            // Time node t in both graphs.
            let viewpoint = graph.id(cur);
            let mut names: Vec<&str> = detections.iter().map(|d| d.label.as_str()).collect();
            names.sort_unstable();
            names.dedup();
            self.plan.graph.push(viewpoint, names);
            let ideal_names = self.ideal_names_for(scene, m.mapper, cur);
            rec.ideal_graph.push(viewpoint, ideal_names.iter());
            let mut step = StepRecord {
                t,
                viewpoint: viewpoint.to_string(),
                ideal: scene.visible_count(cur) as u32,
                detections: n_detections,
                mapped: detections.len() as u32,
                plans: Vec::new(),
                subgoal: None,
                action: StepAction::End,
                audit: None,
            };
            if config.audit_perception {
                let audit = self.audit_step(scene, m.mapper, cur, &detections);
                rec.audit.get_or_insert_with(Default::default).add(&audit);
                step.audit = Some(audit);
            }
            self.nav.detections = detections;
            let decided = if let Some(by) = pending_stop {
                Decided::End(EpisodeOutcome::Stopped(by))
            } else if moves >= config.max_steps {
                Decided::End(EpisodeOutcome::MaxSteps)
            } else {
                self.nav.t = t;
                self.nav.viewpoint.clear();
                self.nav.viewpoint.push_str(viewpoint);
                self.nav.position_in_world = graph.position(cur);
                self.nav.heading_rad = heading;
                self.fill_navigable(scene, cur, config.navigable_hops);
                let d = self.decide(scene, cur, t, heading, sector_rad, &mut m, config, rec, &mut step, &mut timing);
                step.subgoal = self.nav.subgoal.clone();
                d
            };
            let (to, skill, target_point, subgoal_done) = match decided {
                Decided::End(outcome) => {
                    rec.outcome = outcome;
                    timing.step_ns = elapsed_ns(step_start);
                    rec.steps.push(step);
                    rec.timing.steps.push(timing);
                    return;
                }
                Decided::Move { to, skill, target_point, subgoal_done } => (to, skill, target_point, subgoal_done),
            };
            // Move along the shortest path, recording every viewpoint passed.
            // `to` must be in V_nav (which holds only viewpoints of the scan).
            let target = match self.nav.navigable.iter().position(|v| v.viewpoint == to) {
                Some(k) => self.nav_nodes[k],
                None => {
                    let msg = match graph.index_of(&to) {
                        None => format!("navigator moved to `{to}`, which is not a viewpoint of scan `{}`", ctx.scan),
                        Some(_) => format!(
                            "navigator moved to `{to}`, which is outside V_nav ({} hops)",
                            config.navigable_hops
                        ),
                    };
                    rec.outcome =
                        fail(ModuleRole::Loop, ModuleError::failed(format!("{} at t={t}: {msg}", ctx.instr_id)));
                    timing.step_ns = elapsed_ns(step_start);
                    rec.steps.push(step);
                    rec.timing.steps.push(timing);
                    return;
                }
            };
            let path: Vec<NodeIdx> = if graph.has_edge(cur, target) || cur == target {
                if cur == target { vec![cur] } else { vec![cur, target] }
            } else {
                // In V_nav, hence reachable.
                graph.path(cur, target).unwrap_or_else(|| vec![cur])
            };
            for w in path.windows(2) {
                let d = graph.position(w[1]) - graph.position(w[0]);
                if d.x.hypot(d.y) > 1e-9 {
                    heading = heading_of(d.x, d.y);
                }
                let id = graph.id(w[1]);
                rec.trajectory.push(TrajectoryPoint {
                    viewpoint: id.to_string(),
                    heading_rad: heading,
                    elevation_rad: 0.0,
                });
                self.plan.visited.push(id.to_string());
                self.visited_nodes.push(w[1]);
            }
            if subgoal_done {
                if self.nav.subgoal.as_ref().is_some_and(|s| s.stop_after) {
                    pending_stop = Some(StopBy::Subgoal);
                }
                self.nav.subgoal = None;
            }
            step.action = StepAction::Move { to, skill, target_point, subgoal_done, passed: (path.len() - 1) as u32 };
            cur = target;
            moves += 1;
            t += 1;
            timing.step_ns = elapsed_ns(step_start);
            rec.steps.push(step);
            rec.timing.steps.push(timing);
        }
    }

    /// The decision phase: navigator, and the planner whenever the navigator asks.
    #[allow(clippy::too_many_arguments)]
    fn decide(
        &mut self,
        scene: &Scene,
        cur: NodeIdx,
        t: u32,
        heading: f64,
        sector_rad: f64,
        m: &mut Modules<'_>,
        config: &LoopConfig,
        rec: &mut EpisodeRecord,
        step: &mut StepRecord,
        timing: &mut StepTiming,
    ) -> Decided {
        let timer = || config.measure_latency.then(Instant::now);
        let fail = |role, error: ModuleError| Decided::End(EpisodeOutcome::Failed { role, error });
        let mut plans_here = 0u32;
        loop {
            // The route of a multi-hop MoveTo follows the subgoal (which a plan may just have set).
            self.fill_route(scene, cur, config.route_hops);
            let ts = timer();
            let out = m.navigator.step(&self.nav);
            timing.navigator_ns += elapsed_ns(ts);
            let reason = match out {
                Err(e) => return fail(ModuleRole::Navigator, e),
                Ok(NavigatorOutput::Move { to, skill, target_point, subgoal_done }) => {
                    return Decided::Move { to, skill, target_point, subgoal_done };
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
            if plans_here >= config.max_plans_per_step {
                return Decided::End(EpisodeOutcome::Stuck);
            }
            self.plan.t = t;
            self.plan.viewpoint.clone_from(&self.nav.viewpoint);
            self.plan.heading_rad = heading;
            self.plan.reason = reason;
            self.fill_candidates(scene, cur, sector_rad, config.route_hops);
            std::mem::swap(&mut self.nav.detections, &mut self.plan.detections);
            let ts = timer();
            let res = m.planner.plan(&self.plan);
            timing.planner_ns += elapsed_ns(ts);
            std::mem::swap(&mut self.nav.detections, &mut self.plan.detections);
            plans_here += 1;
            rec.planner_calls += 1;
            let out = match res {
                Ok(o) => o,
                Err(e) => return fail(ModuleRole::Planner, e),
            };
            add_usage(&mut rec.usage, &out.usage);
            step.plans.push(PlanRecord { reason, decision: out.decision.clone(), usage: out.usage });
            match out.decision {
                Decision::Stop => return Decided::End(EpisodeOutcome::Stopped(StopBy::Planner)),
                Decision::Go(sg) => self.nav.subgoal = Some(sg),
            }
        }
    }
}
