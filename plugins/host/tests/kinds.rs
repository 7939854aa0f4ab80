//! Every kind through a real library: planner, navigator and vocabulary plugins (fixture
//! personalities of the `misbehaving` library) behind the core traits.

mod support;

use std::sync::Arc;

use nalgebra::Point3;
use serde_json::json;
use vlnbound_core::modules::{NavigableViewpoint, NavigatorInput, NavigatorOutput, PlanReason};
use vlnbound_core::{
    Candidate, Decision, EpisodeContext, Navigator, Planner, PlannerInput, Skill, Subgoal, TemporalObjectGraph,
    VocabularyMapper,
};
use vlnbound_plugin_host::{
    HostError, InstanceOptions, PluginKind, PluginLibrary, PluginNavigator, PluginPlanner, PluginVocabulary,
};

/// The misbehaving library copied under the file name of one of its personalities.
fn personality(test: &str, lib_name: &str) -> PluginLibrary {
    let dir = support::temp_dir(test);
    let to = dir.join(format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    std::fs::copy(support::cdylib("vlnbound_fixture_misbehaving"), &to).unwrap();
    PluginLibrary::load(&to).unwrap()
}

fn ctx() -> EpisodeContext {
    EpisodeContext {
        instr_id: "4_0".into(),
        scan: "s".into(),
        instruction: "go".into(),
        start_viewpoint: "a".into(),
        heading_rad: 0.0,
        seed: 1,
    }
}

#[test]
fn a_planner_plugin_plans_and_keeps_its_state_between_calls() {
    let lib = personality("planner", "fixture_planner");
    assert_eq!((lib.name(), lib.kind()), ("fixture-planner", PluginKind::Planner));
    let mut p = PluginPlanner::new(&lib, &json!({}), &InstanceOptions::default()).unwrap();
    p.reset(&ctx()).unwrap();
    p.reset(&ctx()).unwrap();
    let candidate = Candidate {
        viewpoint: "b".into(),
        heading_rad: 1.0,
        distance_m: 2.0,
        rise_m: 0.0,
        objects: vec!["door".into()],
        further: vec![],
    };
    let mut input = PlannerInput {
        t: 0,
        viewpoint: "a".into(),
        heading_rad: 0.0,
        graph: TemporalObjectGraph::new(),
        detections: vec![],
        candidates: vec![candidate],
        visited: vec!["a".into()],
        reason: PlanReason::Start,
    };
    let out = p.plan(&input).unwrap();
    assert_eq!(out.usage.llm_calls, 2, "the plugin counted both resets");
    match out.decision {
        Decision::Go(s) => assert_eq!((s.skill, s.target_viewpoint.as_deref()), (Skill::MoveTo, Some("b"))),
        Decision::Stop => panic!("expected Go"),
    }
    input.candidates.clear();
    assert_eq!(p.plan(&input).unwrap().decision, Decision::Stop);
    let e = PluginPlanner::new(&lib, &json!({"temperature": 0.0}), &InstanceOptions::default()).err().unwrap();
    assert!(e.to_string().contains("unknown field `temperature`"), "{e}");
}

#[test]
fn a_navigator_plugin_steps() {
    let lib = personality("navigator", "fixture_navigator");
    let mut n = PluginNavigator::new(&lib, &json!({}), &InstanceOptions::default()).unwrap();
    n.reset(&ctx()).unwrap();
    let here = NavigableViewpoint { viewpoint: "a".into(), position_in_world: Point3::new(0.0, 0.0, 1.5), hops: 0 };
    let there = NavigableViewpoint { viewpoint: "b".into(), position_in_world: Point3::new(2.0, 0.0, 1.5), hops: 1 };
    let subgoal = |to: &str| Subgoal {
        skill: Skill::MoveTo,
        target_label: None,
        target_viewpoint: Some(to.into()),
        stop_after: false,
    };
    let mut input = NavigatorInput {
        t: 1,
        viewpoint: "a".into(),
        position_in_world: here.position_in_world,
        heading_rad: 0.0,
        detections: vec![],
        subgoal: Some(subgoal("b")),
        navigable: vec![here, there],
        route: vec![],
    };
    assert_eq!(
        n.step(&input).unwrap(),
        NavigatorOutput::Move { to: "b".into(), skill: Skill::MoveTo, target_point: None, subgoal_done: true }
    );
    input.subgoal = Some(subgoal("far-away"));
    assert_eq!(n.step(&input).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
}

#[test]
fn a_vocabulary_plugin_is_shared_by_threads_and_its_failures_are_counted() {
    let lib = personality("vocabulary", "fixture_vocabulary");
    let mapper = Arc::new(PluginVocabulary::new(&lib, &json!({}), &InstanceOptions::default()).unwrap());
    let threads: Vec<_> = (0..4)
        .map(|i| {
            let m = mapper.clone();
            std::thread::spawn(move || {
                for j in 0..500 {
                    let label = format!("label {i} {j}");
                    assert_eq!(m.map("test", &label), Some(label.to_uppercase()));
                    assert_eq!(m.map("other", &label), None);
                }
            })
        })
        .collect();
    threads.into_iter().for_each(|t| t.join().unwrap());
    assert_eq!(mapper.failures(), 0);
    assert!(matches!(mapper.try_map("test", "panic"), Err(HostError::Panicked { .. })));
    assert_eq!(mapper.map("test", "panic"), None, "a failed map drops the label");
    assert_eq!(mapper.failures(), 1);
}
