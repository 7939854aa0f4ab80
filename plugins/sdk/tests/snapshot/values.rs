//! The fixed values every snapshot test encodes: every enum variant, every optional field both
//! present and absent, numbers exact in binary.
#![allow(dead_code)]

use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};
use vlnbound_plugin_sdk::core::modules::{
    NavigableViewpoint, NavigatorInput, NavigatorOutput, PlanOutput, PlanReason, PlanUsage,
};
use vlnbound_plugin_sdk::core::{
    BoxProvenance, Candidate, Decision, Detection, EpisodeContext, OrientedBox, PerceptionInput, PlannerInput,
    SceneObject, SensorFrame, Skill, Subgoal, TemporalObjectGraph,
};
use vlnbound_plugin_sdk::{Manifest, ParamSpec, ParamType};

/// A box turned a quarter about z: every number exact in binary, no trigonometry.
pub fn bbox(x: f64) -> OrientedBox {
    let quarter = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    OrientedBox {
        center: Point3::new(x, -2.5, 0.75),
        size: Vector3::new(1.5, 0.25, 2.0),
        rotation: Rotation3::from_matrix_unchecked(quarter),
    }
}

pub fn objects() -> Vec<SceneObject> {
    let provenances = [BoxProvenance::Annotated, BoxProvenance::Estimated, BoxProvenance::Synthetic];
    provenances
        .into_iter()
        .enumerate()
        .map(|(i, provenance)| SceneObject {
            id: format!("{i}"),
            raw_name: "sliding door".into(),
            category: "door".into(),
            nyu40: (i == 0).then(|| "door".to_string()),
            bbox: bbox(i as f64),
            provenance,
            visible_from: vec!["v1".into(), "v2".into()],
        })
        .collect()
}

pub fn frames() -> Vec<SensorFrame> {
    let pose = Isometry3::from_parts(
        Translation3::new(1.0, 2.0, 1.5),
        UnitQuaternion::new_unchecked(Quaternion::new(0.5, 0.5, 0.5, 0.5)),
    );
    [Some(vec![255u8, 0, 17, 1, 2, 3]), None]
        .into_iter()
        .map(|rgb| SensorFrame {
            heading_rad: 0.5,
            elevation_rad: -0.25,
            world_from_camera: pose,
            width: 2,
            height: 1,
            vfov_rad: 1.0,
            depth_m: vec![0.0, 2.75],
            rgb,
        })
        .collect()
}

pub fn input() -> PerceptionInput {
    PerceptionInput {
        scan: "scan1".into(),
        viewpoint: "v1".into(),
        t: 3,
        position_in_world: Point3::new(1.0, 2.0, 1.5),
        heading_rad: 0.5,
        ideal: objects(),
        frames: frames().into(),
    }
}

pub fn detections() -> Vec<Detection> {
    vec![
        Detection {
            object_id: Some("12".into()),
            label: "door".into(),
            score: 0.75,
            bbox: bbox(1.0),
            achieved_iou: Some(0.5),
        },
        Detection { object_id: None, label: "chair".into(), score: 1.0, bbox: bbox(-1.0), achieved_iou: None },
    ]
}

pub fn subgoal() -> Subgoal {
    Subgoal { skill: Skill::Approach, target_label: Some("door".into()), target_viewpoint: None, stop_after: true }
}

pub fn manifest() -> Manifest {
    let mut m = Manifest::new("demo", "1.2.3", "Every parameter type.");
    let types = [
        (ParamType::Float, None),
        (ParamType::Bool, Some(serde_json::json!(true))),
        (ParamType::Integer, Some(serde_json::json!(3))),
        (ParamType::String, Some(serde_json::json!("a \"quoted\" word"))),
        (ParamType::List, Some(serde_json::json!(["x"]))),
        (ParamType::Table, Some(serde_json::json!({"k": 0.5}))),
    ];
    m.params = types
        .into_iter()
        .enumerate()
        .map(|(i, (ty, default))| ParamSpec { name: format!("p{i}"), ty, default, doc: format!("Doc {i}.") })
        .collect();
    m
}

/// An episode's context.
pub fn episode_context() -> EpisodeContext {
    EpisodeContext {
        instr_id: "7_0".into(),
        scan: "scan1".into(),
        instruction: "Walk past the sofa.".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 1.25,
        seed: 42,
    }
}

/// A planner input with a graph, detections and both kinds of candidate.
pub fn planner_input() -> PlannerInput {
    let mut graph = TemporalObjectGraph::new();
    graph.push("v0", ["door", "sofa"]);
    graph.push("v1", Vec::<String>::new());
    let candidates = vec![
        Candidate {
            viewpoint: "v2".into(),
            heading_rad: -0.5,
            distance_m: 2.25,
            rise_m: 0.5,
            objects: vec!["door".into()],
            further: vec!["v3".into(), "v4".into()],
        },
        Candidate {
            viewpoint: "v5".into(),
            heading_rad: 3.0,
            distance_m: 1.0,
            rise_m: 0.0,
            objects: vec![],
            further: vec![],
        },
    ];
    PlannerInput {
        t: 1,
        viewpoint: "v1".into(),
        heading_rad: 0.25,
        graph,
        detections: detections(),
        candidates,
        visited: vec!["v0".into(), "v1".into()],
        reason: PlanReason::Start,
    }
}

/// Every decision.
pub fn plan_outputs() -> [PlanOutput; 4] {
    let usage = PlanUsage { llm_calls: 1, cache_hits: 2, prompt_tokens: 300, completion_tokens: 40, fallback: true };
    let move_to =
        Subgoal { skill: Skill::MoveTo, target_label: None, target_viewpoint: Some("v4".into()), stop_after: false };
    let through = Subgoal { skill: Skill::Through, ..subgoal() };
    [
        PlanOutput { decision: Decision::Go(subgoal()), usage },
        PlanOutput { decision: Decision::Go(move_to), usage: PlanUsage::default() },
        PlanOutput { decision: Decision::Go(through), usage: PlanUsage::default() },
        PlanOutput { decision: Decision::Stop, usage: PlanUsage::default() },
    ]
}

/// A navigator input with a subgoal and a route.
pub fn navigator_input() -> NavigatorInput {
    NavigatorInput {
        t: 2,
        viewpoint: "v1".into(),
        position_in_world: Point3::new(1.0, 2.0, 1.5),
        heading_rad: -1.5,
        detections: detections(),
        subgoal: Some(subgoal()),
        navigable: vec![
            NavigableViewpoint { viewpoint: "v1".into(), position_in_world: Point3::new(1.0, 2.0, 1.5), hops: 0 },
            NavigableViewpoint { viewpoint: "v2".into(), position_in_world: Point3::new(3.0, 2.0, 1.5), hops: 1 },
        ],
        route: vec!["v2".into(), "v3".into()],
    }
}

/// Every navigator answer.
pub fn navigator_outputs() -> Vec<NavigatorOutput> {
    vec![
        NavigatorOutput::Move {
            to: "v2".into(),
            skill: Skill::Approach,
            target_point: Some(Point3::new(2.5, 2.0, 0.0)),
            subgoal_done: true,
        },
        NavigatorOutput::Move { to: "v3".into(), skill: Skill::MoveTo, target_point: None, subgoal_done: false },
        NavigatorOutput::Arrived,
        NavigatorOutput::NeedPlan(PlanReason::TargetLost),
        NavigatorOutput::Stop,
    ]
}
