//! The synthetic episode the planner's episode tests share, and the loop they run it in
//! (ideal perception, the normalizing mapper, the skill navigator).

use vlnbound_agent::{
    EpisodeRecord, IdealPerception, LoopConfig, NormalizingMapper, Scene, SkillNavigator, run_episode,
};
use vlnbound_core::{EpisodeContext, Planner, Split};
use vlnbound_synth::{SynthConfig, World};

/// The first val_unseen episode of the one-house synthetic world of seed 0: its context (seed
/// 0), its scene and its reference path.
pub fn first_val_unseen() -> (EpisodeContext, Scene, Vec<String>) {
    let world =
        World::generate(&SynthConfig { seed: 0, houses: 1, paths_per_house: 1, ..SynthConfig::default() }).unwrap();
    let episode = world.episodes(Split::ValUnseen).into_iter().next().expect("house 0 is a val_unseen house");
    let scene =
        Scene::new(world.graph(&episode.scan).unwrap().clone(), world.objects(&episode.scan).unwrap().clone()).unwrap();
    (episode.context(0), scene, episode.path.clone())
}

/// Runs `planner` on `ctx` in `scene` with ideal perception.
pub fn run_ideal(ctx: &EpisodeContext, scene: &Scene, planner: &mut dyn Planner, config: &LoopConfig) -> EpisodeRecord {
    run_episode(
        ctx,
        scene,
        &mut IdealPerception::default(),
        &NormalizingMapper,
        planner,
        &mut SkillNavigator::default(),
        config,
    )
}
