//! Compares the offline planners on an R2R split with ideal perception.
//!
//! `VLNBOUND_DATA=... cargo run --release -p vlnbound-agent --example planner_eval -- [split] [landmark-config-json]`
//! (default `val_unseen`). Prints SR (with its Wilson 95% interval), OSR, SPL, NE, TL per
//! planner, and for the landmark planner a few diagnostics: how often its first move follows
//! the reference path, how many moves it makes, and how its episodes end.

#[path = "../tests/support/mod.rs"]
mod support;

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

use vlnbound_agent::episode::StepAction;
use vlnbound_agent::planner::LandmarkConfig;
use vlnbound_agent::{IdealPerception, LoopConfig, NormalizingMapper};
use vlnbound_core::Split;
use vlnbound_core::VocabularyMapper;
use vlnbound_core::metrics::Summary;
use vlnbound_r2r::objects::TableOptions;
use vlnbound_vocab_mapper::{Params, VocabMapper};

fn main() {
    let Some(dir) = support::data_dir() else { return };
    let mut args = std::env::args().skip(1);
    let split: Split = args.next().as_deref().unwrap_or("val_unseen").parse().expect("split name");
    let landmark: LandmarkConfig = match args.next() {
        Some(json) => serde_json::from_str(&json).expect("landmark config JSON"),
        None => LandmarkConfig::default(),
    };
    let t0 = Instant::now();
    // TABLES=unlisted: add the annotated objects REVERIE does not list (doors on 5q7pvUzZiYa);
    // SCAN=<id>: only that scan's episodes.
    let options = TableOptions {
        unlisted_annotated: std::env::var("TABLES").as_deref() == Ok("unlisted"),
        ..TableOptions::default()
    };
    let world = support::World::load_with(&dir, split, &options);
    eprintln!(
        "loaded {split}: {} episodes, {} scans in {:.1?}",
        world.dataset.episodes().len(),
        world.scenes.len(),
        t0.elapsed()
    );
    let scan = std::env::var("SCAN").unwrap_or_default();
    let contexts: Vec<_> = world.contexts(0).into_iter().filter(|c| scan.is_empty() || c.scan == scan).collect();
    let config = LoopConfig { measure_latency: false, ..LoopConfig::default() };
    // MAPPER=vocab: the vocab-mapper plugin's navigation vocabulary, in process; else the
    // normalising fallback.
    let mapper: Arc<dyn VocabularyMapper> = match std::env::var("MAPPER").as_deref() {
        Ok("vocab") => Arc::new(VocabMapper::new(Params::default()).expect("vocab mapper")),
        _ => Arc::new(NormalizingMapper),
    };
    let only = std::env::var("PLANNERS").unwrap_or_default();
    for kind in support::Kind::ALL {
        if !only.is_empty() && !only.split(',').any(|k| k == kind.name()) {
            continue;
        }
        let mut planner = kind.build_with(&world, landmark, Arc::clone(&mapper));
        let t = Instant::now();
        let records = support::run_all_with(
            &world,
            &contexts,
            planner.as_mut(),
            &mut IdealPerception::default(),
            mapper.as_ref(),
            &config,
        );
        let elapsed = t.elapsed();
        let failed = records.iter().filter(|r| r.failed()).count();
        let metrics = support::score_all(&world, &records);
        let s = Summary::of(&metrics);
        let steps: usize = records.iter().map(|r| r.steps.len()).sum();
        println!(
            "{}  failed={failed}  ({:.0} ms, {:.2} us/step)",
            support::summary_line(kind.name(), &s),
            elapsed.as_secs_f64() * 1e3,
            elapsed.as_secs_f64() * 1e6 / steps as f64
        );
        if kind != support::Kind::Landmark {
            continue;
        }
        let mut blind = kind.build_with(&world, landmark, Arc::clone(&mapper));
        let blind_records =
            support::run_all_with(&world, &contexts, blind.as_mut(), &mut support::Blind, mapper.as_ref(), &config);
        let blind_summary = Summary::of(&support::score_all(&world, &blind_records));
        println!(
            "{}  (no detections: direction words and exploration only)",
            support::summary_line("  blind", &blind_summary)
        );
        // DUMP=<file>: one JSON line per episode (instr_id, success, skills of the moves).
        if let Ok(path) = std::env::var("DUMP") {
            let lines: Vec<String> = records
                .iter()
                .zip(&metrics)
                .map(|(r, m)| {
                    let skills: Vec<String> = r
                        .steps
                        .iter()
                        .filter_map(|s| match &s.action {
                            StepAction::Move { skill, .. } => Some(format!("{skill:?}")),
                            StepAction::End => None,
                        })
                        .collect();
                    serde_json::json!({"instr_id": r.instr_id, "success": m.success, "skills": skills, "outcome": format!("{:?}", r.outcome)}).to_string()
                })
                .collect();
            std::fs::write(&path, lines.join("\n")).expect("dump written");
        }
        let mut first_on_path = 0usize;
        let mut outcomes: BTreeMap<String, (usize, usize)> = BTreeMap::new();
        let mut moves_hist: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
        let mut skills: BTreeMap<String, usize> = BTreeMap::new();
        for (rec, m) in records.iter().zip(&metrics) {
            let ep = world.dataset.episode(&rec.instr_id).expect("episode");
            if rec.trajectory.get(1).is_some_and(|p| p.viewpoint == ep.path[1]) {
                first_on_path += 1;
            }
            let o = outcomes.entry(format!("{:?}", rec.outcome)).or_default();
            o.0 += 1;
            o.1 += m.success as usize;
            let h = moves_hist.entry(rec.trajectory.len() - 1).or_default();
            h.0 += 1;
            h.1 += m.success as usize;
            for st in &rec.steps {
                if let StepAction::Move { skill, .. } = &st.action {
                    *skills.entry(format!("{skill:?}")).or_default() += 1;
                }
            }
        }
        println!("  first move on the reference path: {:.1}%", 100.0 * first_on_path as f64 / records.len() as f64);
        println!("  outcomes (episodes, successes): {outcomes:?}");
        println!("  moves (episodes, successes): {moves_hist:?}");
        println!("  moves by skill: {skills:?}");
    }
}
