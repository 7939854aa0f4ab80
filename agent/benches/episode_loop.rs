//! Episode-loop throughput without an LLM: steps per second on one core, R2R val_unseen, ideal
//! perception, the landmark planner; the oracle planner is the baseline of the same run.
//!
//! `VLNBOUND_DATA=... cargo bench -p vlnbound-agent --bench episode_loop`
//!
//! Each run covers every val_unseen episode (2349). "cold" builds a fresh planner and loop
//! workspace per run (the landmark planner parses every instruction, every per-scan cache is
//! rebuilt); "warm" reuses them, as one worker does across the arms of a sweep. Prints the
//! median of 7 runs and the ratio to the oracle.

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::Instant;

use vlnbound_agent::planner::LandmarkConfig;
use vlnbound_agent::{IdealPerception, LoopConfig, LoopWorkspace, Modules, NormalizingMapper, SkillNavigator};
use vlnbound_core::{EpisodeContext, Planner, Split};

const RUNS: usize = 7;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One pass over `contexts`; returns (steps, seconds).
fn pass(
    world: &support::World,
    contexts: &[EpisodeContext],
    planner: &mut dyn Planner,
    ws: &mut LoopWorkspace,
    config: &LoopConfig,
) -> (usize, f64) {
    let mut perception = IdealPerception::default();
    let mut navigator = SkillNavigator::default();
    let t = Instant::now();
    let mut steps = 0usize;
    for ctx in contexts {
        let scene = &world.scenes[&ctx.scan];
        let rec = ws.run_episode(
            ctx,
            scene,
            Modules {
                perception: &mut perception,
                mapper: &NormalizingMapper,
                planner: &mut *planner,
                navigator: &mut navigator,
            },
            config,
        );
        steps += rec.steps.len();
        std::hint::black_box(&rec);
    }
    (steps, t.elapsed().as_secs_f64())
}

fn main() {
    let Some(dir) = support::data_dir() else { return };
    let world = support::World::load(&dir, Split::ValUnseen);
    let contexts = world.contexts(0);
    println!(
        "episode_loop: R2R val_unseen, {} episodes, ideal perception, one core, median of {RUNS} runs",
        contexts.len()
    );
    for (label, measure_latency) in [("latency on", true), ("latency off", false)] {
        let config = LoopConfig { measure_latency, ..LoopConfig::default() };
        let mut results = Vec::new();
        for kind in [support::Kind::Oracle, support::Kind::Landmark] {
            let mut cold = Vec::new();
            let mut steps_per_episode = 0.0;
            for _ in 0..RUNS {
                let mut planner = kind.build(&world, LandmarkConfig::default());
                let mut ws = LoopWorkspace::new();
                let (steps, secs) = pass(&world, &contexts, planner.as_mut(), &mut ws, &config);
                cold.push(steps as f64 / secs);
                steps_per_episode = steps as f64 / contexts.len() as f64;
            }
            let mut planner = kind.build(&world, LandmarkConfig::default());
            let mut ws = LoopWorkspace::new();
            pass(&world, &contexts, planner.as_mut(), &mut ws, &config);
            let warm: Vec<f64> = (0..RUNS)
                .map(|_| {
                    let (steps, secs) = pass(&world, &contexts, planner.as_mut(), &mut ws, &config);
                    steps as f64 / secs
                })
                .collect();
            let (cold, warm) = (median(cold), median(warm));
            println!(
                "  [{label}] {:<9} cold {:>9.0} steps/s ({:>5.2} us/step)  warm {:>9.0} steps/s ({:>5.2} us/step)  {:.2} steps/episode",
                kind.name(),
                cold,
                1e6 / cold,
                warm,
                1e6 / warm,
                steps_per_episode
            );
            results.push((cold, warm, steps_per_episode));
        }
        let (oc, ow, _) = results[0];
        let (lc, lw, steps) = results[1];
        println!("  [{label}] landmark / oracle throughput: cold {:.2}, warm {:.2}", lc / oc, lw / ow);
        // 23,490 episodes = 10 arms of val_unseen. The harness builds one planner per arm, so
        // every episode parses its instruction once: the cold rate; ideal scaling over 2 cores.
        let per_episode_s = steps / lc;
        println!(
            "  [{label}] projected 23,490-episode sweep, landmark, 2 cores: {:.2} s (budget 2 s)",
            23_490.0 * per_episode_s / 2.0
        );
    }
}
