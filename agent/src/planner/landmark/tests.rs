//! The landmark planner's decisions on hand-made planner inputs.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use vlnbound_core::modules::{PlanReason, PlannerInput};
use vlnbound_core::{
    Candidate, Decision, Detection, EpisodeContext, OrientedBox, Planner, Skill, Subgoal, TemporalObjectGraph,
};

use super::*;
use crate::mapper::NormalizingMapper;

fn planner() -> LandmarkPlanner {
    LandmarkPlanner::new(LandmarkConfig::default(), Arc::new(NormalizingMapper)).unwrap()
}

fn ctx(instr_id: &str, instruction: &str) -> EpisodeContext {
    EpisodeContext {
        instr_id: instr_id.into(),
        scan: "s".into(),
        instruction: instruction.into(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed: 0,
    }
}

fn cand(id: &str, heading_deg: f64, rise_m: f64, objects: &[&str]) -> Candidate {
    Candidate {
        viewpoint: id.into(),
        heading_rad: heading_deg.to_radians(),
        distance_m: 2.0,
        rise_m,
        objects: objects.iter().map(|o| o.to_string()).collect(),
        further: Vec::new(),
    }
}

fn det(label: &str) -> Detection {
    Detection {
        object_id: Some(label.into()),
        label: label.into(),
        score: 1.0,
        bbox: OrientedBox::axis_aligned(Point3::new(1.0, 1.0, 1.0), Vector3::new(0.5, 0.5, 0.5)),
        achieved_iou: None,
    }
}

fn input(visited: &[&str], candidates: Vec<Candidate>, detections: Vec<Detection>, reason: PlanReason) -> PlannerInput {
    PlannerInput {
        t: visited.len() as u32 - 1,
        viewpoint: visited.last().unwrap().to_string(),
        heading_rad: 0.0,
        graph: TemporalObjectGraph::new(),
        detections,
        candidates,
        visited: visited.iter().map(|s| s.to_string()).collect(),
        reason,
    }
}

fn target(d: &Decision) -> Option<&str> {
    match d {
        Decision::Go(Subgoal { skill: Skill::MoveTo, target_viewpoint: Some(v), .. }) => Some(v.as_str()),
        _ => None,
    }
}

/// Ahead, right, behind, left.
fn compass() -> Vec<Candidate> {
    vec![
        cand("ahead", 0.0, 0.0, &[]),
        cand("right", 90.0, 0.0, &[]),
        cand("behind", 180.0, 0.0, &[]),
        cand("left", 270.0, 0.0, &[]),
    ]
}

#[test]
fn direction_words_choose_the_first_move() {
    for (text, want) in [
        ("Turn left and walk down the hall.", "left"),
        ("Turn right and walk down the hall.", "right"),
        ("Turn around and walk down the hall.", "behind"),
        ("Walk straight down the hall.", "ahead"),
    ] {
        let mut p = planner();
        p.reset(&ctx("1_0", text)).unwrap();
        let out = p.plan(&input(&["v0"], compass(), vec![], PlanReason::Start)).unwrap();
        assert_eq!(target(&out.decision), Some(want), "{text}");
        assert_eq!(out.usage, Default::default());
    }
}

#[test]
fn stairs_follow_the_rise() {
    let cands = vec![cand("flat", 0.0, 0.0, &[]), cand("up", 60.0, 1.2, &[]), cand("down", -60.0, -1.2, &[])];
    let mut p = planner();
    p.reset(&ctx("1_0", "Go up the stairs and wait at the top.")).unwrap();
    assert_eq!(
        target(&p.plan(&input(&["v0"], cands.clone(), vec![], PlanReason::Start)).unwrap().decision),
        Some("up")
    );
    p.reset(&ctx("1_1", "Walk down the stairs and wait at the bottom.")).unwrap();
    assert_eq!(
        target(&p.plan(&input(&["v0"], cands.clone(), vec![], PlanReason::Start)).unwrap().decision),
        Some("down")
    );
    // No stairs in the instruction: changing floors is penalised, straight ahead wins.
    p.reset(&ctx("1_2", "Walk forward into the kitchen.")).unwrap();
    assert_eq!(target(&p.plan(&input(&["v0"], cands, vec![], PlanReason::Start)).unwrap().decision), Some("flat"));
}

#[test]
fn landmarks_in_a_direction_and_what_is_left_behind_steer() {
    // Ahead and 40 degrees right are nearly equal by heading; the couch decides.
    let cands = vec![cand("ahead", 0.0, 0.0, &[]), cand("couch side", 40.0, 0.0, &["sofa"])];
    let mut p = planner();
    p.reset(&ctx("2_0", "Walk towards the couch.")).unwrap();
    assert_eq!(
        target(&p.plan(&input(&["v0"], cands, vec![], PlanReason::Start)).unwrap().decision),
        Some("couch side")
    );
    // Leaving the bedroom: away from the bed even though it is straight ahead.
    let cands = vec![cand("bed", 0.0, 0.0, &["bed"]), cand("other", 40.0, 0.0, &[])];
    p.reset(&ctx("2_1", "Exit the bedroom.")).unwrap();
    assert_eq!(target(&p.plan(&input(&["v0"], cands, vec![], PlanReason::Start)).unwrap().decision), Some("other"));
}

#[test]
fn visited_viewpoints_are_avoided() {
    let mut p = planner();
    p.reset(&ctx("3_0", "Walk down the long hallway and keep going.")).unwrap();
    let cands = vec![cand("v0", 0.0, 0.0, &[]), cand("new", 60.0, 0.0, &[])];
    let out = p.plan(&input(&["v0", "v1"], cands, vec![], PlanReason::SubgoalDone)).unwrap();
    assert_eq!(target(&out.decision), Some("new"));
}

#[test]
fn a_stop_clause_approaches_its_observed_landmark_or_stops() {
    let mut p = planner();
    p.reset(&ctx("4_0", "Walk forward. Stop at the fireplace.")).unwrap();
    // The first clause gets all 5 expected moves, then the stop clause begins.
    let ids: Vec<String> = (0..=6).map(|k| format!("v{k}")).collect();
    let mut visited: Vec<&str> = vec!["v0"];
    for (k, id) in ids.iter().enumerate().take(6).skip(1) {
        let out = p
            .plan(&input(&visited, compass(), vec![], if k == 1 { PlanReason::Start } else { PlanReason::SubgoalDone }))
            .unwrap();
        assert_eq!(target(&out.decision), Some("ahead"), "move {k}");
        visited.push(id);
    }
    // Fireplace observed: Approach it and stop there; the direction hint is where the clause
    // would walk (straight on).
    let out =
        p.plan(&input(&visited, compass(), vec![det("chair"), det("fireplace")], PlanReason::SubgoalDone)).unwrap();
    assert_eq!(
        out.decision,
        Decision::Go(Subgoal {
            skill: Skill::Approach,
            target_label: Some("fireplace".into()),
            target_viewpoint: Some("ahead".into()),
            stop_after: true
        })
    );
    // The navigator lost it: search one move (stop_search_moves = 1) ...
    let out = p.plan(&input(&visited, compass(), vec![], PlanReason::TargetLost)).unwrap();
    assert_eq!(target(&out.decision), Some("ahead"));
    // ... then max_moves = 7 is not reached yet but the search is over: stop.
    visited.push(&ids[6]);
    let out = p.plan(&input(&visited, compass(), vec![], PlanReason::SubgoalDone)).unwrap();
    assert_eq!(out.decision, Decision::Stop);
}

#[test]
fn through_a_door_ahead_once_then_walk_on() {
    let text = "Go through the door and walk down the hall. Stop at the piano.";
    let mut p = planner();
    p.reset(&ctx("8_0", text)).unwrap();
    // A doorway to the left only: not in the clause's direction, so no Through.
    let side = vec![cand("ahead", 0.0, 0.0, &[]), cand("left", 270.0, 0.0, &["doorway"])];
    let out = p.plan(&input(&["v0"], side, vec![det("doorway")], PlanReason::Start)).unwrap();
    assert_eq!(target(&out.decision), Some("ahead"));
    // A doorway ahead: Through it, hinting the direction.
    p.reset(&ctx("8_0", text)).unwrap();
    let ahead = vec![cand("ahead", 0.0, 0.0, &["doorway"]), cand("left", 270.0, 0.0, &[])];
    let out = p.plan(&input(&["v0"], ahead.clone(), vec![det("doorway")], PlanReason::Start)).unwrap();
    assert_eq!(
        out.decision,
        Decision::Go(Subgoal {
            skill: Skill::Through,
            target_label: Some("doorway".into()),
            target_viewpoint: Some("ahead".into()),
            stop_after: false
        })
    );
    // Done: the same door, still in view, is not traversed again; the clause walks on.
    let out = p.plan(&input(&["v0", "v1"], ahead, vec![det("doorway")], PlanReason::SubgoalDone)).unwrap();
    assert_eq!(target(&out.decision), Some("ahead"));
}

#[test]
fn a_goal_landmark_seen_late_ends_the_walk_early() {
    let mut p = planner();
    p.reset(&ctx("5_0", "Walk down the hall and turn left. Walk past the piano. Wait by the refrigerator.")).unwrap();
    let visited = ["v0", "v1", "v2", "v3", "v4"];
    // After goal_min_moves = 4 moves, a refrigerator in view makes the stop clause current.
    let out = p.plan(&input(&visited, compass(), vec![det("refrigerator")], PlanReason::SubgoalDone)).unwrap();
    assert!(
        matches!(out.decision, Decision::Go(Subgoal { skill: Skill::Approach, stop_after: true, .. })),
        "{:?}",
        out.decision
    );
    // Before that, it does not.
    p.reset(&ctx("5_0", "Walk down the hall and turn left. Walk past the piano. Wait by the refrigerator.")).unwrap();
    let out = p.plan(&input(&visited[..3], compass(), vec![det("refrigerator")], PlanReason::SubgoalDone)).unwrap();
    assert!(target(&out.decision).is_some(), "{:?}", out.decision);
}

#[test]
fn max_moves_and_an_exhausted_chain_stop() {
    let mut p = planner();
    p.reset(&ctx("6_0", "Walk forward.")).unwrap();
    let visited: Vec<&str> = vec!["a", "b", "c", "d", "e", "f"];
    // Five moves made: the single clause's budget (5) is used up, the chain is exhausted.
    assert_eq!(p.plan(&input(&visited, compass(), vec![], PlanReason::SubgoalDone)).unwrap().decision, Decision::Stop);
    assert_eq!(
        p.plan(&input(&visited[..5], vec![], vec![], PlanReason::SubgoalDone)).unwrap().decision,
        Decision::Stop
    );
}

#[test]
fn parses_are_cached_per_instr_id_and_refreshed_when_the_text_changes() {
    let mut p = planner();
    p.reset(&ctx("7_0", "Turn left.")).unwrap();
    p.reset(&ctx("7_0", "Turn left.")).unwrap();
    p.reset(&ctx("7_1", "Turn right.")).unwrap();
    assert_eq!(p.cached_plans(), 2);
    p.reset(&ctx("7_0", "Turn right.")).unwrap();
    let out = p.plan(&input(&["v0"], compass(), vec![], PlanReason::Start)).unwrap();
    assert_eq!(target(&out.decision), Some("right"));
    // plan() before any reset is an error, not a panic.
    assert!(planner().plan(&input(&["v0"], compass(), vec![], PlanReason::Start)).is_err());
    let bad = LandmarkConfig { max_moves: 0, ..LandmarkConfig::default() };
    assert!(LandmarkPlanner::new(bad, Arc::new(NormalizingMapper)).unwrap_err().to_string().contains("max_moves"));
}

#[test]
fn turn_angles_are_clockwise() {
    assert_eq!(score::turn_angle(super::super::instruction::Turn::Right), FRAC_PI_2);
    assert_eq!(score::turn_angle(super::super::instruction::Turn::Around), PI);
}

/// Regression: plans shared between planners carried the producer's label ids, so a planner
/// whose interner had seen other labels first misread them (results then depended on which
/// arms a worker had run before). Shared plans are now rebound to each planner's ids.
#[test]
fn shared_plans_are_rebound_to_each_planners_label_ids() {
    let cache = PlanCache::default();
    let mut producer =
        LandmarkPlanner::with_plan_cache(LandmarkConfig::default(), Arc::new(NormalizingMapper), cache.clone())
            .unwrap();
    producer.reset(&ctx("2_0", "Walk towards the couch.")).unwrap();
    // The consumer interns other labels first, so its ids differ from the producer's.
    let mut consumer =
        LandmarkPlanner::with_plan_cache(LandmarkConfig::default(), Arc::new(NormalizingMapper), cache).unwrap();
    consumer.reset(&ctx("9_0", "Go up the stairs past the refrigerator, the table and the chair.")).unwrap();
    consumer.reset(&ctx("2_0", "Walk towards the couch.")).unwrap();
    assert_eq!(consumer.cached_plans(), 2);
    // As in `landmarks_in_a_direction_and_what_is_left_behind_steer`: the couch decides.
    let cands = vec![cand("ahead", 0.0, 0.0, &[]), cand("couch side", 40.0, 0.0, &["sofa"])];
    let decision = consumer.plan(&input(&["v0"], cands, vec![], PlanReason::Start)).unwrap().decision;
    assert_eq!(target(&decision), Some("couch side"));
}

fn grounded_planner() -> LandmarkPlanner {
    let config = LandmarkConfig { grounded: true, ..LandmarkConfig::default() };
    LandmarkPlanner::new(config, Arc::new(NormalizingMapper)).unwrap()
}

#[test]
fn grounded_mode_stops_where_no_direction_shows_an_object() {
    let mut p = grounded_planner();
    p.reset(&ctx("1_0", "Turn left and walk down the hall.")).unwrap();
    // The default mode walks left on the direction word alone; the grounded one cannot.
    let out = p.plan(&input(&["v0"], compass(), vec![det("chair")], PlanReason::Start)).unwrap();
    assert_eq!(out.decision, Decision::Stop);
    let mut d = planner();
    d.reset(&ctx("1_0", "Turn left and walk down the hall.")).unwrap();
    assert_eq!(target(&d.plan(&input(&["v0"], compass(), vec![], PlanReason::Start)).unwrap().decision), Some("left"));
}

#[test]
fn grounded_mode_approaches_an_object_then_walks_towards_it_when_the_approach_did_not_move() {
    let cands = vec![cand("ahead", 0.0, 0.0, &["table"]), cand("left", 270.0, 0.0, &["plant"])];
    let mut p = grounded_planner();
    p.reset(&ctx("1_0", "Turn left and walk past the plant.")).unwrap();
    let dets = vec![det("table"), det("plant")];
    let first = p.plan(&input(&["v0"], cands.clone(), dets.clone(), PlanReason::Start)).unwrap().decision;
    let want = |skill, label: &str, vp: &str| {
        Decision::Go(Subgoal {
            skill,
            target_label: Some(label.into()),
            target_viewpoint: Some(vp.into()),
            stop_after: false,
        })
    };
    // The direction word and the landmark agree: the plant, to the left.
    assert_eq!(first, want(Skill::Approach, "plant", "left"));
    // The navigator arrived without moving: walk towards the plant.
    let again = p.plan(&input(&["v0"], cands.clone(), dets.clone(), PlanReason::SubgoalDone)).unwrap().decision;
    assert_eq!(again, want(Skill::MoveTo, "plant", "left"));
}
