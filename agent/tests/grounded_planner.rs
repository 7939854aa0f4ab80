//! The landmark planner's paper-faithful `grounded` mode on real R2R val_unseen: every move it
//! asks for targets an object observed at that time node (a box skill on it, or a MoveTo to the
//! neighbour it lies towards, naming it), a property over every decision of a few hundred
//! episodes with ideal and half-masked perception; and without perception it never leaves the
//! start (the paper's SR 0 at rho = 0).
//!
//! Reads `VLNBOUND_DATA`; without it the test prints a notice and returns, unless
//! `VLNBOUND_REQUIRE_DATA=1`.

mod support;

use std::sync::Arc;

use vlnbound_agent::planner::{LandmarkConfig, LandmarkPlanner};
use vlnbound_agent::{IdealPerception, LoopConfig, NormalizingMapper};
use vlnbound_core::modules::PlanOutput;
use vlnbound_core::{
    Decision, EpisodeContext, ModuleError, Observation, Perception, PerceptionInput, Planner, PlannerInput, Skill,
    Split,
};

/// Wraps a planner, checking every decision against what was observed when it was made.
struct Checked {
    inner: LandmarkPlanner,
    decisions: usize,
    moves: usize,
    violations: Vec<String>,
}

impl Planner for Checked {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.inner.reset(ctx)
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let out = self.inner.plan(input)?;
        self.decisions += 1;
        if let Decision::Go(g) = &out.decision {
            self.moves += 1;
            let observed = g.target_label.as_ref().is_some_and(|l| input.detections.iter().any(|d| &d.label == l));
            // A MoveTo names an observed object and goes to the neighbour it lies towards.
            let towards = || {
                let (Some(l), Some(v)) = (&g.target_label, &g.target_viewpoint) else { return false };
                input.candidates.iter().any(|c| &c.viewpoint == v && c.objects.contains(l))
            };
            let grounded = observed
                && match g.skill {
                    Skill::Approach | Skill::Through => true,
                    Skill::MoveTo => towards(),
                };
            if !grounded {
                self.violations.push(format!("t={} at {}: {g:?}", input.t, input.viewpoint));
            }
        }
        Ok(out)
    }
}

/// Ideal perception keeping every second object (by a stable order), so some directions show
/// nothing and the planner must choose among fewer objects.
struct HalfMasked(IdealPerception);

impl Perception for HalfMasked {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let mut obs = self.0.observe(input)?;
        obs.detections.sort_by(|a, b| a.object_id.cmp(&b.object_id));
        obs.detections = obs.detections.into_iter().step_by(2).collect();
        Ok(obs)
    }
}

fn grounded() -> Checked {
    let config = LandmarkConfig { grounded: true, ..LandmarkConfig::default() };
    let inner = LandmarkPlanner::new(config, Arc::new(NormalizingMapper)).expect("config");
    Checked { inner, decisions: 0, moves: 0, violations: Vec::new() }
}

#[test]
fn grounded_mode_never_moves_without_an_observed_target() {
    let Some(dir) = support::data_dir() else { return };
    let world = support::World::load(&dir, Split::ValUnseen);
    let contexts: Vec<_> = world.contexts(0).into_iter().step_by(8).collect();
    let config = LoopConfig { measure_latency: false, ..LoopConfig::default() };
    let perceptions: [(&str, Box<dyn Perception>); 2] =
        [("ideal", Box::new(IdealPerception::default())), ("half", Box::new(HalfMasked(IdealPerception::default())))];
    for (name, mut perception) in perceptions {
        let mut planner = grounded();
        let records =
            support::run_all_with(&world, &contexts, &mut planner, perception.as_mut(), &NormalizingMapper, &config);
        assert!(records.iter().all(|r| !r.failed()), "{name}: a module failed");
        assert!(
            planner.violations.is_empty(),
            "{name}: ungrounded moves: {:?}",
            &planner.violations[..3.min(planner.violations.len())]
        );
        // The property is not vacuous: the planner moves, and reaches goals.
        let metrics = support::score_all(&world, &records);
        let sr = metrics.iter().filter(|m| m.success).count() as f64 / metrics.len() as f64;
        eprintln!("grounded, {name}: {} decisions, {} moves, SR {:.1}%", planner.decisions, planner.moves, 100.0 * sr);
        assert!(planner.moves > contexts.len(), "{name}: {} moves over {} episodes", planner.moves, contexts.len());
        assert!(sr > 0.0, "{name}: SR {sr}");
    }
    // Blind, it cannot move at all.
    let mut planner = grounded();
    let records =
        support::run_all_with(&world, &contexts, &mut planner, &mut support::Blind, &NormalizingMapper, &config);
    assert_eq!(planner.moves, 0, "a move without any observation");
    assert!(records.iter().all(|r| r.trajectory.len() == 1), "every blind episode stays at its start");
}
