//! Diagnostic: how much do ideal objects in a neighbour's direction say about the reference path?
//!
//! For every viewpoint of every reference path (but the goal) and each of its neighbours, checks
//! whether the neighbour is the path's next viewpoint, and whether the ideal objects lying in
//! its direction (as the episode loop assigns them) match a landmark of the instruction
//! (any clause, toward), a landmark the instruction leaves (away), or the goal clause.
//! `VLNBOUND_DATA=... cargo run --release -p vlnbound-agent --example landmark_signal -- [split]`

#[path = "../tests/support/mod.rs"]
mod support;

use std::sync::Arc;

use vlnbound_agent::NormalizingMapper;
use vlnbound_agent::planner::landmark::Vocabulary;
use vlnbound_core::heading::angle_between;
use vlnbound_core::{Split, heading_of};

#[derive(Default, Debug)]
struct Count {
    cands: usize,
    on_path: usize,
}

fn main() {
    let Some(dir) = support::data_dir() else { return };
    let split: Split = std::env::args().nth(1).as_deref().unwrap_or("val_seen").parse().expect("split");
    let world = support::World::load(&dir, split);
    let mut vocab = Vocabulary::new(Arc::new(NormalizingMapper));
    let (mut all, mut toward, mut away, mut goal, mut toward_first, mut goal_at_goal, mut goal_elsewhere) = (
        Count::default(),
        Count::default(),
        Count::default(),
        Count::default(),
        Count::default(),
        Count::default(),
        Count::default(),
    );
    let sector = 45f64.to_radians();
    for (i, ep) in world.dataset.episodes().iter().enumerate() {
        let scene = &world.scenes[&ep.scan];
        let g = scene.graph();
        let plan = vocab.prepare(&ep.instruction, 5);
        let path = world.dataset.reference(i);
        for (k, &v) in path.iter().enumerate() {
            let here = g.position(v);
            let labels: Vec<(u32, f64)> = scene
                .visible(v)
                .map(|o| {
                    let c = o.bbox.center - here;
                    (
                        vocab.labels.id(&vlnbound_agent::mapper::NormalizingMapper.map_label(&o.raw_name)),
                        heading_of(c.x, c.y),
                    )
                })
                .collect();
            if let Some(gc) = plan.goal_clause {
                let seen = labels.iter().any(|&(l, _)| plan.clauses[gc].toward.matches(l, &vocab.labels));
                let c = if k + 1 == path.len() { &mut goal_at_goal } else { &mut goal_elsewhere };
                c.cands += 1;
                c.on_path += seen as usize;
            }
            if k + 1 == path.len() {
                continue;
            }
            let nbrs = g.neighbors(v);
            let headings: Vec<f64> = nbrs
                .iter()
                .map(|&(n, _)| {
                    let d = g.position(n) - here;
                    heading_of(d.x, d.y)
                })
                .collect();
            for (j, &(n, _)) in nbrs.iter().enumerate() {
                let on = n == path[k + 1];
                let mine: Vec<u32> = labels
                    .iter()
                    .filter(|(_, h)| {
                        let best = headings
                            .iter()
                            .enumerate()
                            .min_by(|a, b| angle_between(*h, *a.1).total_cmp(&angle_between(*h, *b.1)))
                            .map(|x| x.0);
                        best == Some(j) && angle_between(*h, headings[j]) <= sector
                    })
                    .map(|x| x.0)
                    .collect();
                let any = |f: &dyn Fn(u32) -> bool| mine.iter().any(|&l| f(l));
                let add = |c: &mut Count| {
                    c.cands += 1;
                    c.on_path += on as usize;
                };
                add(&mut all);
                if any(&|l| {
                    plan.clauses.iter().any(|c| c.toward.matches(l, &vocab.labels) && !vocab.labels.is_ubiquitous(l))
                }) {
                    add(&mut toward);
                }
                if k == 0 && any(&|l| plan.clauses.first().is_some_and(|c| c.toward.matches(l, &vocab.labels))) {
                    add(&mut toward_first);
                }
                if any(&|l| plan.clauses.iter().any(|c| c.away.matches(l, &vocab.labels))) {
                    add(&mut away);
                }
                if any(&|l| plan.goal_clause.is_some_and(|gc| plan.clauses[gc].toward.matches(l, &vocab.labels))) {
                    add(&mut goal);
                }
            }
        }
    }
    let rate = |c: &Count| {
        format!("{:>6} candidates, {:>5.1}% on the path", c.cands, 100.0 * c.on_path as f64 / c.cands.max(1) as f64)
    };
    println!("all neighbours:                          {}", rate(&all));
    println!("with a distinctive instruction landmark: {}", rate(&toward));
    println!("with a first-clause landmark, at start:  {}", rate(&toward_first));
    println!("with a landmark the instruction leaves:  {}", rate(&away));
    println!("with a goal-clause landmark:             {}", rate(&goal));
    println!(
        "goal landmark seen at the goal:          {}",
        rate(&goal_at_goal).replace("candidates", "goals").replace("on the path", "seen")
    );
    println!(
        "goal landmark seen before the goal:      {}",
        rate(&goal_elsewhere).replace("candidates", "viewpoints").replace("on the path", "seen")
    );
}
