//! The offline planners on real R2R val_unseen with ideal perception: the landmark planner must
//! beat the random walk by a clear margin, the oracle must reach every goal, every trajectory
//! must pass the official checks, and runs must be deterministic.
//!
//! Reads `VLNBOUND_DATA`; without it the test prints a notice and returns, unless
//! `VLNBOUND_REQUIRE_DATA=1`.

mod support;

use vlnbound_agent::LoopConfig;
use vlnbound_agent::planner::LandmarkConfig;
use vlnbound_core::Split;
use vlnbound_core::metrics::Summary;

#[test]
fn landmark_beats_random_walk_and_oracle_reaches_every_goal_on_val_unseen() {
    let Some(dir) = support::data_dir() else { return };
    let world = support::World::load(&dir, Split::ValUnseen);
    let contexts = world.contexts(0);
    assert_eq!(contexts.len(), 2349);
    let config = LoopConfig { measure_latency: false, ..LoopConfig::default() };
    let mut summaries = Vec::new();
    for kind in support::Kind::ALL {
        let mut planner = kind.build(&world, LandmarkConfig::default());
        let records = support::run_all(&world, &contexts, planner.as_mut(), &config);
        assert!(records.iter().all(|r| !r.failed()), "{}: a module failed", kind.name());
        // Ideal perception keeps every object: the degraded graph is the ideal graph (S_match 1),
        // unless the walk saw nothing to perceive at all (no S_match: issue 22's rule).
        for r in records.iter().take(200) {
            let scores = r.graph.match_against(&r.ideal_graph, 0.5);
            let nothing = r.ideal_graph.object_names().is_empty();
            assert_eq!(scores.scored, !nothing, "{}", r.instr_id);
            assert!(nothing || scores.s_match == 1.0, "{}: {scores:?}", r.instr_id);
            assert_eq!(r.steps.len(), r.graph.len());
        }
        let metrics = support::score_all(&world, &records); // validates every trajectory
        let s = Summary::of(&metrics);
        eprintln!("{}", support::summary_line(kind.name(), &s));
        summaries.push(s);
    }
    let (landmark, random, oracle) = (&summaries[0], &summaries[1], &summaries[2]);
    assert_eq!(oracle.sr, 1.0);
    assert!(oracle.spl > 0.99, "oracle SPL {}", oracle.spl);
    // A clear margin: the 95% intervals do not overlap, and at least 8 points of SR.
    assert!(landmark.sr_ci95.0 > random.sr_ci95.1, "landmark {:?} vs random {:?}", landmark.sr_ci95, random.sr_ci95);
    assert!(landmark.sr > random.sr + 0.08, "landmark SR {} vs random {}", landmark.sr, random.sr);
    assert!(landmark.spl > random.spl && landmark.nav_error_m < random.nav_error_m);
}

#[test]
fn runs_are_deterministic_byte_for_byte_without_timing() {
    let Some(dir) = support::data_dir() else { return };
    let world = support::World::load(&dir, Split::ValUnseen);
    let contexts: Vec<_> = world.contexts(3).into_iter().step_by(20).collect();
    let config = LoopConfig::default();
    for kind in [support::Kind::Landmark, support::Kind::RandomWalk] {
        let run = || {
            let mut planner = kind.build(&world, LandmarkConfig::default());
            let records = support::run_all(&world, &contexts, planner.as_mut(), &config);
            let stripped: Vec<_> = records.into_iter().map(|r| r.without_timing()).collect();
            serde_json::to_string(&stripped).expect("records serialise")
        };
        assert_eq!(run(), run(), "{}", kind.name());
    }
}
