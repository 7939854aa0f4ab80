//! The order of the observations never changes a decision.
//!
//! Property-style over generated scenes: rooms of viewpoints with objects whose labels repeat
//! and share head words (`chair`, `office chair`; `door`, `sliding door`), duplicated boxes and
//! boxes mirrored about a viewpoint (equal distances: the navigator's ties), and instructions
//! that name those labels.
//!
//! - **Each module on its own.** Every built-in planner (landmark in its default and grounded
//!   modes, random walk, oracle) and the skill navigator run in lockstep with a twin that gets
//!   the same inputs with the detections (and each candidate's objects) shuffled; the two must
//!   decide the same at every call.
//! - **The loop.** An episode under a perception that shuffles its detections at every call is
//!   the same record as under ideal perception, for every planner.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vlnbound_agent::planner::{LandmarkConfig, LandmarkPlanner, OraclePlanner, RandomWalkPlanner};
use vlnbound_agent::{
    EpisodeRecord, IdealPerception, LoopConfig, LoopWorkspace, Modules, NormalizingMapper, Scene, SkillNavigator,
};
use vlnbound_core::modules::{NavigatorOutput, PlanOutput};
use vlnbound_core::{
    BoxProvenance, EpisodeContext, ModuleError, NavGraph, Navigator, NavigatorInput, ObjectTable, Observation,
    OrientedBox, Perception, PerceptionInput, Planner, PlannerInput, SceneObject,
};

/// Labels with repeats and shared heads, so several detections qualify for one choice.
const LABELS: [&str; 12] = [
    "chair",
    "office chair",
    "door",
    "sliding door",
    "doorway",
    "table",
    "sofa",
    "bed",
    "lamp",
    "stairs",
    "sink",
    "plant",
];

const INSTRUCTIONS: [&str; 6] = [
    "Walk past the chair and go through the door. Stop at the bed.",
    "Turn left and walk to the table. Wait by the sofa.",
    "Go through the sliding door, turn right and stop next to the lamp.",
    "Exit the bedroom and walk past the office chair. Stop at the sink.",
    "Walk straight past the plant and the table, then go up the stairs and stop by the chair.",
    "Turn around, go through the doorway and wait at the door.",
];

/// A generated scan: a jittered grid of viewpoints (some edges dropped, some diagonals added)
/// and objects near viewpoints, each seen from the viewpoints within 3.5 m.
fn scene(seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (w, h) = (rng.random_range(3..=5), rng.random_range(2..=4));
    let idx = |x: u32, y: u32| y * w + x;
    let mut vps = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let p = Point3::new(
                2.0 * f64::from(x) + rng.random_range(-0.3..0.3),
                2.0 * f64::from(y) + rng.random_range(-0.3..0.3),
                1.5,
            );
            vps.push((format!("v{}", idx(x, y)), p));
        }
    }
    let mut edges = Vec::new();
    for y in 0..h {
        for x in 0..w {
            // A spanning comb (row 0 and every column) keeps the graph connected.
            if x + 1 < w && (y == 0 || rng.random_bool(0.7)) {
                edges.push((idx(x, y), idx(x + 1, y)));
            }
            if y + 1 < h {
                edges.push((idx(x, y), idx(x, y + 1)));
            }
            if x + 1 < w && y + 1 < h && rng.random_bool(0.3) {
                edges.push((idx(x, y), idx(x + 1, y + 1)));
            }
        }
    }
    let mut objects: Vec<SceneObject> = Vec::new();
    let put = |objects: &mut Vec<SceneObject>, label: &str, bbox: OrientedBox| {
        let id = format!("o{}", objects.len());
        objects.push(SceneObject {
            id,
            raw_name: label.into(),
            category: label.into(),
            nyu40: None,
            bbox,
            provenance: BoxProvenance::Synthetic,
            visible_from: Vec::new(),
        });
    };
    for (_, at) in vps.clone() {
        for _ in 0..rng.random_range(1..=4) {
            let label = LABELS[rng.random_range(0..LABELS.len())];
            let d = Vector3::new(rng.random_range(-1.8..1.8), rng.random_range(-1.8..1.8), 0.0);
            let size = Vector3::new(rng.random_range(0.3..1.5), rng.random_range(0.1..1.2), rng.random_range(0.4..2.0));
            let c = Point3::new(at.x + d.x, at.y + d.y, 0.5);
            let bbox = OrientedBox::from_yaw(c, size, rng.random_range(0.0..3.0));
            put(&mut objects, label, bbox);
            match rng.random_range(0..4) {
                // The same box again under another id: a tie on every cost.
                0 => put(&mut objects, label, bbox),
                // Mirrored about the viewpoint: the same distance from it.
                1 => {
                    let m = Point3::new(at.x - d.x, at.y - d.y, 0.5);
                    put(&mut objects, label, OrientedBox::from_yaw(m, size, rng.random_range(0.0..3.0)));
                }
                _ => {}
            }
        }
    }
    for o in &mut objects {
        o.visible_from = vps
            .iter()
            .filter(|(_, p)| {
                let d = o.bbox.center - p;
                d.x.hypot(d.y) <= 3.5
            })
            .map(|(id, _)| id.clone())
            .collect();
        o.visible_from.sort();
    }
    // Tables list objects in an arbitrary order in real data: shuffle it too.
    objects.shuffle(&mut rng);
    let scan = format!("gen{seed}");
    let graph = NavGraph::new(scan.clone(), vps, edges).unwrap();
    Scene::new(graph, ObjectTable::new(scan, objects)).unwrap()
}

/// An episode of `scene`: a start, an instruction, a reference path (for the oracle).
fn episode(scene: &Scene, k: u64) -> (EpisodeContext, Vec<String>) {
    let g = scene.graph();
    let mut rng = ChaCha8Rng::seed_from_u64(k);
    let n = g.len() as u32;
    let start = rng.random_range(0..n);
    let goal = (start + rng.random_range(1..n)) % n;
    let path = g.path(start, goal).unwrap().into_iter().map(|v| g.id(v).to_string()).collect();
    let ctx = EpisodeContext {
        instr_id: format!("{k}_0"),
        scan: scene.scan().to_string(),
        instruction: INSTRUCTIONS[k as usize % INSTRUCTIONS.len()].to_string(),
        start_viewpoint: g.id(start).to_string(),
        heading_rad: rng.random_range(-3.0..3.0),
        seed: k,
    };
    (ctx, path)
}

/// The built-in planners, by name.
const PLANNERS: [&str; 4] = ["landmark", "landmark-grounded", "random-walk", "oracle"];

fn planner(kind: &str, path: &[String]) -> Box<dyn Planner> {
    let landmark = |grounded: bool| {
        let cfg = LandmarkConfig { grounded, ..LandmarkConfig::default() };
        Box::new(LandmarkPlanner::new(cfg, Arc::new(NormalizingMapper)).unwrap())
    };
    match kind {
        "landmark" => landmark(false),
        "landmark-grounded" => landmark(true),
        "random-walk" => Box::new(RandomWalkPlanner::default()),
        "oracle" => Box::new(OraclePlanner::new(path.to_vec())),
        other => panic!("no planner {other}"),
    }
}

/// A planner and its twin, which sees every input with the detections and each candidate's
/// objects shuffled; counts the calls and the disagreements.
struct TwinPlanner {
    a: Box<dyn Planner>,
    b: Box<dyn Planner>,
    rng: ChaCha8Rng,
    calls: usize,
    mismatches: Vec<String>,
}

impl Planner for TwinPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.a.reset(ctx)?;
        self.b.reset(ctx)
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let mut shuffled = input.clone();
        shuffled.detections.shuffle(&mut self.rng);
        for c in &mut shuffled.candidates {
            c.objects.shuffle(&mut self.rng);
        }
        let (a, b) = (self.a.plan(input), self.b.plan(&shuffled));
        self.calls += 1;
        if a != b {
            self.mismatches.push(format!("t={} at {}: {a:?} vs {b:?}", input.t, input.viewpoint));
        }
        a
    }
}

/// The navigator and its twin on shuffled detections.
struct TwinNavigator {
    a: SkillNavigator,
    b: SkillNavigator,
    rng: ChaCha8Rng,
    calls: usize,
    mismatches: Vec<String>,
}

impl Navigator for TwinNavigator {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.a.reset(ctx)?;
        self.b.reset(ctx)
    }

    fn step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        let mut shuffled = input.clone();
        shuffled.detections.shuffle(&mut self.rng);
        let (a, b) = (self.a.step(input), self.b.step(&shuffled));
        self.calls += 1;
        if a != b {
            self.mismatches.push(format!("t={} at {}: {a:?} vs {b:?}", input.t, input.viewpoint));
        }
        a
    }
}

/// Ideal perception whose detections come out in a fresh random order at every call.
struct Shuffled {
    inner: IdealPerception,
    rng: ChaCha8Rng,
}

impl Perception for Shuffled {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let mut obs = self.inner.observe(input)?;
        obs.detections.shuffle(&mut self.rng);
        Ok(obs)
    }
}

fn run(
    scene: &Scene,
    ctx: &EpisodeContext,
    perception: &mut dyn Perception,
    m: (&mut dyn Planner, &mut dyn Navigator),
) -> EpisodeRecord {
    let config = LoopConfig { measure_latency: false, ..LoopConfig::default() };
    let modules = Modules { perception, mapper: &NormalizingMapper, planner: m.0, navigator: m.1 };
    LoopWorkspace::new().run_episode(ctx, scene, modules, &config)
}

const SCENES: u64 = 12;
const EPISODES: u64 = 6;

#[test]
fn every_planner_and_the_navigator_decide_the_same_on_shuffled_observations() {
    let mut checked = [0usize; PLANNERS.len()];
    let mut nav_calls = 0;
    let mut with_detections = 0;
    for s in 0..SCENES {
        let scene = scene(s);
        for k in 0..EPISODES {
            let (ctx, path) = episode(&scene, s * 100 + k);
            for (p, kind) in PLANNERS.iter().enumerate() {
                let seed = s * 1000 + k * 10 + p as u64;
                let mut planner = TwinPlanner {
                    a: planner(kind, &path),
                    b: planner(kind, &path),
                    rng: ChaCha8Rng::seed_from_u64(seed),
                    calls: 0,
                    mismatches: Vec::new(),
                };
                let mut navigator = TwinNavigator {
                    a: SkillNavigator::default(),
                    b: SkillNavigator::default(),
                    rng: ChaCha8Rng::seed_from_u64(!seed),
                    calls: 0,
                    mismatches: Vec::new(),
                };
                let rec = run(&scene, &ctx, &mut IdealPerception::default(), (&mut planner, &mut navigator));
                let at = format!("scene {s}, episode {}, {kind}", ctx.instr_id);
                assert!(
                    !matches!(rec.outcome, vlnbound_agent::EpisodeOutcome::Failed { .. }),
                    "{at}: {:?}",
                    rec.outcome
                );
                assert!(planner.mismatches.is_empty(), "{at}: planner {:?}", planner.mismatches);
                assert!(navigator.mismatches.is_empty(), "{at}: navigator {:?}", navigator.mismatches);
                checked[p] += planner.calls;
                nav_calls += navigator.calls;
                with_detections += rec.steps.iter().filter(|st| st.mapped > 1).count();
            }
        }
    }
    // The property was exercised: many calls of each planner, on steps with several detections.
    assert!(checked.iter().all(|&c| c >= 50), "planner calls {checked:?}");
    assert!(nav_calls >= 500 && with_detections >= 200, "{nav_calls} navigator calls, {with_detections} steps");
}

#[test]
fn the_loop_gives_the_same_episode_whatever_order_perception_returns() {
    let mut moved = 0;
    for s in 0..SCENES {
        let scene = scene(s);
        for k in 0..EPISODES {
            let (ctx, path) = episode(&scene, s * 100 + k);
            for kind in PLANNERS {
                let ideal = run(
                    &scene,
                    &ctx,
                    &mut IdealPerception::default(),
                    (&mut *planner(kind, &path), &mut SkillNavigator::default()),
                );
                for shuffle_seed in 0..3 {
                    let mut shuffled =
                        Shuffled { inner: IdealPerception::default(), rng: ChaCha8Rng::seed_from_u64(shuffle_seed) };
                    let rec =
                        run(&scene, &ctx, &mut shuffled, (&mut *planner(kind, &path), &mut SkillNavigator::default()));
                    assert_eq!(rec, ideal, "scene {s}, episode {}, {kind}, shuffle {shuffle_seed}", ctx.instr_id);
                }
                moved += usize::from(ideal.trajectory.len() > 1);
            }
        }
    }
    assert!(moved >= 100, "only {moved} episodes moved");
}
