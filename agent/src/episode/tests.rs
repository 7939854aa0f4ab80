//! The loop on a hand-made corridor: lifecycle, multi-hop moves, failures, determinism.

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Point3, Vector3};
use vlnbound_core::modules::{NavigatorOutput, PlanOutput, PlanReason, PlanUsage};
use vlnbound_core::{
    BoxProvenance, Decision, EpisodeContext, ModuleError, NavGraph, Navigator, NavigatorInput, ObjectTable,
    Observation, OrientedBox, Perception, PerceptionInput, Planner, PlannerInput, SceneObject, Skill, Subgoal,
    VocabularyMapper,
};

use super::*;
use crate::mapper::NormalizingMapper;
use crate::navigator::SkillNavigator;
use crate::perception::IdealPerception;
use crate::planner::{OraclePlanner, RandomWalkConfig, RandomWalkPlanner};
use crate::scene::Scene;

/// Viewpoints a..f every 2 m along +y (heading 0), each joined to the next; a chair seen from
/// b and c, a table from c and d, a lamp from e.
fn corridor() -> Scene {
    let ids = ["a", "b", "c", "d", "e", "f"];
    let vps = ids.iter().enumerate().map(|(i, id)| (id.to_string(), Point3::new(0.0, 2.0 * i as f64, 1.5))).collect();
    let graph = NavGraph::new("corridor", vps, (0..5).map(|i| (i, i + 1))).unwrap();
    let obj = |id: &str, name: &str, y: f64, seen: &[&str]| SceneObject {
        id: id.into(),
        raw_name: name.into(),
        category: name.into(),
        nyu40: None,
        bbox: OrientedBox::axis_aligned(Point3::new(1.0, y, 0.5), Vector3::new(0.6, 0.6, 1.0)),
        provenance: BoxProvenance::Synthetic,
        visible_from: seen.iter().map(|s| s.to_string()).collect(),
    };
    let objects = ObjectTable::new(
        "corridor",
        vec![obj("1", "Chairs", 3.0, &["b", "c"]), obj("2", "table", 5.0, &["c", "d"]), obj("3", "lamp", 8.0, &["e"])],
    );
    Scene::new(graph, objects).unwrap()
}

fn ctx(start: &str) -> EpisodeContext {
    EpisodeContext {
        instr_id: "7_0".into(),
        scan: "corridor".into(),
        instruction: "Walk down the corridor and stop at the table.".into(),
        start_viewpoint: start.into(),
        heading_rad: 0.0,
        seed: 42,
    }
}

fn path(ids: &[&str]) -> Vec<String> {
    ids.iter().map(|s| s.to_string()).collect()
}

fn visited(rec: &EpisodeRecord) -> Vec<&str> {
    rec.trajectory.iter().map(|p| p.viewpoint.as_str()).collect()
}

#[test]
fn oracle_follows_the_reference_and_the_planner_is_asked_per_subgoal() {
    let scene = corridor();
    let mut planner = OraclePlanner::new(path(&["a", "b", "c", "d"]));
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut planner,
        &mut SkillNavigator::default(),
        &LoopConfig::default(),
    );
    assert_eq!(visited(&rec), ["a", "b", "c", "d"]);
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Subgoal));
    // One time node per viewpoint where the agent decided, the final one included.
    assert_eq!(rec.steps.len(), 4);
    assert_eq!(rec.graph.len(), 4);
    assert_eq!(rec.ideal_graph.len(), 4);
    assert_eq!(rec.planner_calls, 3);
    assert_eq!(rec.steps[0].plans[0].reason, PlanReason::Start);
    assert_eq!(rec.steps[1].plans[0].reason, PlanReason::SubgoalDone);
    assert!(rec.steps[3].plans.is_empty());
    assert_eq!(rec.steps[3].action, StepAction::End);
    // Labels were mapped: "Chairs" -> "chair"; the ideal graph holds the same names.
    let names: Vec<&str> = rec.graph.nodes()[2].names.iter().map(String::as_str).collect();
    assert_eq!(names, ["chair", "table"]);
    assert_eq!(rec.graph, rec.ideal_graph);
    let m = rec.graph.match_against(&rec.ideal_graph, 0.5);
    assert_eq!(m.s_match, 1.0);
    // Headings of arrival follow the corridor (+y, heading 0).
    assert!(rec.trajectory.iter().all(|p| p.heading_rad.abs() < 1e-12));
    assert_eq!(rec.timing.steps.len(), rec.steps.len());
    let nodes = rec.trajectory_nodes(scene.graph()).unwrap();
    assert_eq!(nodes, [0, 1, 2, 3]);
}

/// Plans one MoveTo to a fixed viewpoint, then stops.
struct GoOnce(&'static str, bool);
impl Planner for GoOnce {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        self.1 = false;
        Ok(())
    }
    fn plan(&mut self, _: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let d = if self.1 {
            Decision::Stop
        } else {
            self.1 = true;
            Decision::Go(Subgoal {
                skill: Skill::MoveTo,
                target_label: None,
                target_viewpoint: Some(self.0.into()),
                stop_after: false,
            })
        };
        Ok(PlanOutput { decision: d, usage: PlanUsage::default() })
    }
}

#[test]
fn multi_hop_moves_record_every_viewpoint_passed() {
    let scene = corridor();
    let cfg = LoopConfig { navigable_hops: 3, ..LoopConfig::default() };
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut GoOnce("d", false),
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert_eq!(visited(&rec), ["a", "b", "c", "d"]);
    assert!(matches!(rec.steps[0].action, StepAction::Move { passed: 3, ref to, .. } if to == "d"));
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Planner));
    assert_eq!(rec.steps.len(), 2);
    // With one hop and no routes, d is outside V_nav: the navigator refuses (Infeasible) and
    // the planner stops.
    let no_routes = LoopConfig { route_hops: 1, ..LoopConfig::default() };
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut GoOnce("d", false),
        &mut SkillNavigator::default(),
        &no_routes,
    );
    assert_eq!(visited(&rec), ["a"]);
    assert_eq!(rec.steps[0].plans.len(), 2);
    assert_eq!(rec.steps[0].plans[1].reason, PlanReason::Infeasible);
    // Five hops is beyond the default route range (3): refused as well.
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut GoOnce("f", false),
        &mut SkillNavigator::default(),
        &LoopConfig::default(),
    );
    assert_eq!(visited(&rec), ["a"]);
    assert_eq!(rec.steps[0].plans[1].reason, PlanReason::Infeasible);
}

#[test]
fn a_far_move_to_is_walked_hop_by_hop_without_asking_the_planner() {
    let scene = corridor();
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut GoOnce("d", false),
        &mut SkillNavigator::default(),
        &LoopConfig::default(),
    );
    assert_eq!(visited(&rec), ["a", "b", "c", "d"]);
    // One time node per viewpoint: each one perceived and in both graphs.
    let at: Vec<&str> = rec.steps.iter().map(|s| s.viewpoint.as_str()).collect();
    assert_eq!(at, ["a", "b", "c", "d"]);
    assert_eq!(rec.graph.len(), 4);
    assert!(rec.graph.nodes()[1].names.iter().eq(["chair"]), "{:?}", rec.graph.nodes()[1].names);
    // The planner was asked at a (the MoveTo) and at d (done: it stops), not on the way.
    assert_eq!(rec.planner_calls, 2);
    let reasons: Vec<Vec<PlanReason>> = rec.steps.iter().map(|s| s.plans.iter().map(|p| p.reason).collect()).collect();
    assert_eq!(reasons, [vec![PlanReason::Start], vec![], vec![], vec![PlanReason::SubgoalDone]]);
    let moves: Vec<(String, bool, u32)> = rec
        .steps
        .iter()
        .filter_map(|s| match &s.action {
            StepAction::Move { to, subgoal_done, passed, .. } => Some((to.clone(), *subgoal_done, *passed)),
            StepAction::End => None,
        })
        .collect();
    assert_eq!(moves, [("b".into(), false, 1), ("c".into(), false, 1), ("d".into(), true, 1)]);
    // The subgoal stays the one the planner set until it is done.
    assert!(rec.steps[..3].iter().all(|s| s.subgoal.as_ref().and_then(|g| g.target_viewpoint.as_deref()) == Some("d")));
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Planner));
}

/// Records the candidates of every call, then MoveTo the farthest viewpoint of candidate 0's
/// direction; stops after `calls` plans.
struct FarthestAhead {
    seen: Vec<Vec<(String, Vec<String>)>>,
    calls: usize,
}
impl Planner for FarthestAhead {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        self.seen.clear();
        Ok(())
    }
    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        self.seen.push(input.candidates.iter().map(|c| (c.viewpoint.clone(), c.further.clone())).collect());
        let ahead = input.candidates.iter().find(|c| c.heading_rad.abs() < 0.1);
        let d = match ahead {
            Some(c) if self.seen.len() <= self.calls => {
                let to = c.further.last().unwrap_or(&c.viewpoint).clone();
                Decision::Go(Subgoal {
                    skill: Skill::MoveTo,
                    target_label: None,
                    target_viewpoint: Some(to),
                    stop_after: false,
                })
            }
            _ => Decision::Stop,
        };
        Ok(PlanOutput { decision: d, usage: PlanUsage::default() })
    }
}

/// A 3 x 4 grid, 2 m apart, 4-connected: `gXY` at (2X, 2Y).
fn grid() -> Scene {
    let mut vps = Vec::new();
    for y in 0..4 {
        for x in 0..3 {
            vps.push((format!("g{x}{y}"), Point3::new(2.0 * x as f64, 2.0 * y as f64, 1.5)));
        }
    }
    let idx = |x: u32, y: u32| y * 3 + x;
    let mut edges = Vec::new();
    for y in 0..4 {
        for x in 0..3 {
            if x + 1 < 3 {
                edges.push((idx(x, y), idx(x + 1, y)));
            }
            if y + 1 < 4 {
                edges.push((idx(x, y), idx(x, y + 1)));
            }
        }
    }
    let graph = NavGraph::new("grid", vps, edges).unwrap();
    Scene::new(graph, ObjectTable::new("grid", vec![])).unwrap()
}

#[test]
fn candidates_offer_the_viewpoints_further_that_way() {
    let scene = grid();
    let mut c = ctx("g10");
    c.scan = "grid".into();
    let mut planner = FarthestAhead { seen: Vec::new(), calls: 1 };
    let rec = run_episode(
        &c,
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut planner,
        &mut SkillNavigator::default(),
        &LoopConfig::default(),
    );
    // From g10 (heading +y): ahead g11 then g12, g13 straight on. West, g00 then g01, which lies
    // exactly 45 degrees off west as seen from g10 (inside the sector) and two hops away; g02
    // would be three hops but 63 degrees off. East likewise.
    let first: Vec<(&str, Vec<&str>)> =
        planner.seen[0].iter().map(|(v, f)| (v.as_str(), f.iter().map(String::as_str).collect())).collect();
    let expect: Vec<(&str, Vec<&str>)> = vec![("g00", vec!["g01"]), ("g20", vec!["g21"]), ("g11", vec!["g12", "g13"])];
    let mut sorted = first.clone();
    sorted.sort();
    let mut expect_sorted = expect;
    expect_sorted.sort();
    assert_eq!(sorted, expect_sorted);
    assert_eq!(visited(&rec), ["g10", "g11", "g12", "g13"]);
    assert_eq!(rec.planner_calls, 2);
    // At g13 (visited g10..g12): going back south through the visited g12 retraces the way
    // (straight south is farthest along); the sides, unvisited, avoid visited viewpoints and
    // g13's neighbours: g03 then g02 (45 degrees off west, two hops).
    let last: Vec<(&str, Vec<&str>)> =
        planner.seen[1].iter().map(|(v, f)| (v.as_str(), f.iter().map(String::as_str).collect())).collect();
    let mut last_sorted = last.clone();
    last_sorted.sort();
    assert_eq!(last_sorted, [("g03", vec!["g02"]), ("g12", vec!["g11", "g10"]), ("g23", vec!["g22"])]);
    // Without routes the chains are empty.
    let mut planner = FarthestAhead { seen: Vec::new(), calls: 1 };
    let one = LoopConfig { route_hops: 1, ..LoopConfig::default() };
    let rec = run_episode(
        &c,
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut planner,
        &mut SkillNavigator::default(),
        &one,
    );
    assert!(planner.seen[0].iter().all(|(_, f)| f.is_empty()));
    assert_eq!(visited(&rec), ["g10", "g11"]);
}

/// A navigator that jumps anywhere.
struct Teleport(&'static str);
impl Navigator for Teleport {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }
    fn step(&mut self, _: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        Ok(NavigatorOutput::Move { to: self.0.into(), skill: Skill::MoveTo, target_point: None, subgoal_done: false })
    }
}

/// Fails at time step `at`.
struct FailAt(u32);
impl Perception for FailAt {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        if input.t == self.0 {
            Err(ModuleError::failed("sensor unplugged"))
        } else {
            IdealPerception::default().observe(input)
        }
    }
}

#[test]
fn failures_end_the_episode_with_the_module_and_reason() {
    let scene = corridor();
    let cfg = LoopConfig::default();
    let mut oracle = OraclePlanner::new(path(&["a", "b", "c", "d"]));
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut FailAt(2),
        &NormalizingMapper,
        &mut oracle,
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert!(rec.failed());
    match &rec.outcome {
        EpisodeOutcome::Failed { role, error } => {
            assert_eq!(*role, ModuleRole::Perception);
            assert_eq!(error.message, "sensor unplugged");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(visited(&rec), ["a", "b", "c"]);
    assert_eq!(rec.steps.len(), 2);
    assert_eq!(rec.graph.len(), 2);

    let mut oracle = OraclePlanner::new(path(&["a", "b"]));
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut oracle,
        &mut Teleport("f"),
        &cfg,
    );
    match &rec.outcome {
        EpisodeOutcome::Failed { role: ModuleRole::Loop, error } => {
            assert!(error.message.contains("outside V_nav"), "{}", error.message)
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(visited(&rec), ["a"]);
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut oracle,
        &mut Teleport("nowhere"),
        &cfg,
    );
    match &rec.outcome {
        EpisodeOutcome::Failed { role: ModuleRole::Loop, error } => {
            assert!(error.message.contains("`nowhere`, which is not a viewpoint"), "{}", error.message)
        }
        other => panic!("{other:?}"),
    }

    // A bad start viewpoint and a wrong scan are loop failures, not panics.
    let mut oracle = OraclePlanner::new(path(&["zz"]));
    let rec = run_episode(
        &ctx("zz"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut oracle,
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert!(
        matches!(&rec.outcome, EpisodeOutcome::Failed { role: ModuleRole::Loop, error } if error.message.contains("`zz`"))
    );
    let mut other = ctx("a");
    other.scan = "elsewhere".into();
    let rec = run_episode(
        &other,
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut oracle,
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert!(
        matches!(&rec.outcome, EpisodeOutcome::Failed { role: ModuleRole::Loop, error } if error.message.contains("elsewhere"))
    );
    // The oracle rejects an episode whose path does not start at the start viewpoint.
    let mut oracle = OraclePlanner::new(path(&["b", "c"]));
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut oracle,
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert!(matches!(&rec.outcome, EpisodeOutcome::Failed { role: ModuleRole::Planner, .. }));
}

/// Always asks to approach something never observed.
struct Ghost;
impl Planner for Ghost {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }
    fn plan(&mut self, _: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let sg = Subgoal {
            skill: Skill::Approach,
            target_label: Some("ghost".into()),
            target_viewpoint: None,
            stop_after: true,
        };
        Ok(PlanOutput { decision: Decision::Go(sg), usage: PlanUsage { llm_calls: 1, ..PlanUsage::default() } })
    }
}

#[test]
fn disagreement_ends_as_stuck_after_max_plans() {
    let scene = corridor();
    let cfg = LoopConfig { max_plans_per_step: 3, ..LoopConfig::default() };
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut Ghost,
        &mut SkillNavigator::default(),
        &cfg,
    );
    assert_eq!(rec.outcome, EpisodeOutcome::Stuck);
    assert_eq!(rec.planner_calls, 3);
    assert_eq!(rec.usage.llm_calls, 3);
    assert_eq!(rec.steps[0].plans.iter().filter(|p| p.reason == PlanReason::TargetLost).count(), 2);
}

#[test]
fn approach_with_stop_after_ends_next_to_the_table() {
    // Approach "table" from a: the table (1, 5) is seen only from c and d. Walk with MoveTo to c,
    // then Approach: p = c_table - u (r + 0.5) lies near c/d.
    struct Script(Vec<Vec<(String, Vec<String>)>>);
    impl Planner for Script {
        fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
            self.0.clear();
            Ok(())
        }
        fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
            self.0.push(input.candidates.iter().map(|c| (c.viewpoint.clone(), c.objects.clone())).collect());
            let sg = if input.detections.iter().any(|d| d.label == "table") {
                Subgoal {
                    skill: Skill::Approach,
                    target_label: Some("table".into()),
                    target_viewpoint: None,
                    stop_after: true,
                }
            } else {
                let next = &input.candidates.last().unwrap().viewpoint;
                Subgoal {
                    skill: Skill::MoveTo,
                    target_label: None,
                    target_viewpoint: Some(next.clone()),
                    stop_after: false,
                }
            };
            Ok(PlanOutput { decision: Decision::Go(sg), usage: PlanUsage::default() })
        }
    }
    let scene = corridor();
    let mut script = Script(Vec::new());
    let rec = run_episode(
        &ctx("a"),
        &scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut script,
        &mut SkillNavigator::default(),
        &LoopConfig::default(),
    );
    // At c (0, 4, 1.5): u = (1, 1, -1)/sqrt(3) towards (1, 5, 0.5); r = 0.5 sqrt(0.72) = 0.424,
    // p = c_table - 0.924 u = (0.467, 4.467, 1.033): c is 0.81 m, d (0, 6) 1.67 m away -> arrived.
    assert_eq!(visited(&rec), ["a", "b", "c"]);
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Subgoal));
    assert_eq!(
        rec.steps[2].plans[0].decision,
        Decision::Go(Subgoal {
            skill: Skill::Approach,
            target_label: Some("table".into()),
            target_viewpoint: None,
            stop_after: true
        })
    );
    // Candidates list the objects in their direction: from b (0, 2) the chair (1, 3) lies at
    // heading 45 deg, nearest to c's heading (0 deg) and within the 45 deg sector; a is behind.
    let at_b = &script.0[1];
    assert_eq!(at_b[0], ("a".to_string(), vec![]));
    assert_eq!(at_b[1], ("c".to_string(), vec!["chair".to_string()]));
}

#[test]
fn max_steps_bounds_the_moves_and_runs_are_deterministic() {
    let scene = corridor();
    let cfg = LoopConfig { max_steps: 3, ..LoopConfig::default() };
    let run = || {
        let mut p = RandomWalkPlanner::new(RandomWalkConfig { moves: 100, prefer_unvisited: false });
        run_episode(
            &ctx("c"),
            &scene,
            &mut IdealPerception::default(),
            &NormalizingMapper,
            &mut p,
            &mut SkillNavigator::default(),
            &cfg,
        )
    };
    let a = run();
    assert_eq!(a.outcome, EpisodeOutcome::MaxSteps);
    assert_eq!(a.trajectory.len(), 4);
    assert_eq!(a.steps.len(), 4);
    let b = run();
    assert_eq!(a.clone().without_timing(), b.clone().without_timing());
    let ja = serde_json::to_string(&a.without_timing()).unwrap();
    let jb = serde_json::to_string(&b.without_timing()).unwrap();
    assert_eq!(ja, jb);
    // Another seed walks elsewhere at least once over a few episodes.
    let differs = (0..8u64).any(|s| {
        let mut c = ctx("c");
        c.seed = s;
        let mut p = RandomWalkPlanner::new(RandomWalkConfig { moves: 100, prefer_unvisited: false });
        let r = run_episode(
            &c,
            &scene,
            &mut IdealPerception::default(),
            &NormalizingMapper,
            &mut p,
            &mut SkillNavigator::default(),
            &cfg,
        );
        visited(&r) != visited(&ja_traj(&ja))
    });
    assert!(differs);
}

fn ja_traj(json: &str) -> EpisodeRecord {
    serde_json::from_str(json).unwrap()
}

struct Counting(AtomicUsize);
impl VocabularyMapper for Counting {
    fn map(&self, _: &str, label: &str) -> Option<String> {
        self.0.fetch_add(1, Ordering::Relaxed);
        (label != "lamp").then(|| label.to_lowercase())
    }
}

/// Keeps only the first object of every viewpoint.
struct FirstOnly;
impl Perception for FirstOnly {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let mut o = IdealPerception::default().observe(input)?;
        o.detections.truncate(1);
        Ok(o)
    }
}

#[test]
fn labels_are_mapped_once_and_dropped_labels_leave_both_graphs() {
    let scene = corridor();
    let mapper = Counting(AtomicUsize::new(0));
    let mut ws = LoopWorkspace::new();
    let cfg = LoopConfig::default();
    for _ in 0..3 {
        let mut oracle = OraclePlanner::new(path(&["c", "d", "e", "f"]));
        let mut nav = SkillNavigator::default();
        let rec = ws.run_episode(
            &ctx("c"),
            &scene,
            Modules { perception: &mut FirstOnly, mapper: &mapper, planner: &mut oracle, navigator: &mut nav },
            &cfg,
        );
        assert_eq!(visited(&rec), ["c", "d", "e", "f"]);
        // At e the lamp is seen but dropped by the mapper, in both graphs.
        assert_eq!(rec.steps[2].detections, 1);
        assert_eq!(rec.steps[2].mapped, 0);
        assert!(rec.ideal_graph.nodes()[2].names.is_empty());
        // Ideal edges: c {chair, table}, d {table}. FirstOnly keeps the chair at c and the table
        // at d: S_edge = 2/3, and both names survive: S_obj = 1.
        let m = rec.graph.match_against(&rec.ideal_graph, 0.5);
        assert!((m.s_edge - 2.0 / 3.0).abs() < 1e-12, "{m:?}");
        assert!((m.s_obj - 1.0).abs() < 1e-12, "{m:?}");
    }
    // Labels seen: "Chairs", "table", "lamp" in the raw vocabulary: three mapper calls in all.
    assert_eq!(mapper.0.load(Ordering::Relaxed), 3);
}

#[test]
fn unmapped_labels_are_counted_by_label_when_the_loop_audits() {
    let scene = corridor();
    let mapper = Counting(AtomicUsize::new(0));
    let run = |audit_perception: bool| {
        let mut oracle = OraclePlanner::new(path(&["c", "d", "e", "f"]));
        run_episode(
            &ctx("c"),
            &scene,
            &mut IdealPerception::default(),
            &mapper,
            &mut oracle,
            &mut SkillNavigator::default(),
            &LoopConfig { audit_perception, ..LoopConfig::default() },
        )
    };
    let rec = run(true);
    assert_eq!(visited(&rec), ["c", "d", "e", "f"]);
    // The lamp, seen at e only, is the one label the mapper drops: one detection lost, by name.
    let audit = rec.audit.clone().unwrap();
    assert_eq!(audit.unmapped.into_iter().collect::<Vec<_>>(), [("lamp".to_string(), 1)]);
    assert_eq!(rec.steps[2].audit.as_ref().unwrap().unmapped_total(), 1);
    assert_eq!(rec.steps[0].audit.as_ref().unwrap().unmapped_total(), 0);
    // Without the audit nothing is counted (and nothing is written).
    assert!(run(false).audit.is_none());
}

#[test]
fn config_checks_name_the_key() {
    let bad = LoopConfig { navigable_hops: 0, ..LoopConfig::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("navigable_hops"));
    let bad = LoopConfig { candidate_sector_deg: 0.0, ..LoopConfig::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("candidate_sector_deg"));
    let rec = run_episode(
        &ctx("a"),
        &corridor(),
        &mut IdealPerception::default(),
        &NormalizingMapper,
        &mut Ghost,
        &mut SkillNavigator::default(),
        &bad,
    );
    assert!(
        matches!(&rec.outcome, EpisodeOutcome::Failed { role: ModuleRole::Loop, error } if error.message.contains("candidate_sector_deg"))
    );
    let toml_like: Result<LoopConfig, _> = serde_json::from_str(r#"{"max_step": 3}"#);
    assert!(toml_like.unwrap_err().to_string().contains("max_step"));
}
