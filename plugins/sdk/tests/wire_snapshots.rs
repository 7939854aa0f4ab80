//! Wire snapshots: every payload that crosses the ABI, built from fixed values (every enum
//! variant, every optional field both present and absent), encoded with the real encoder
//! (postcard for calls, JSON for the descriptor and creation request) and compared with the
//! committed files in `tests/snapshots/`. An encoding change fails here until `ABI_VERSION` is
//! bumped and the snapshots renewed (see `snapshot/mod.rs`); nushell's protocol snapshots are
//! the model.

mod snapshot;

use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;
use snapshot::{Encoding, assert_snapshot, hex};
use vlnbound_plugin_sdk::abi::{self, FfiBuffer, Method, PluginVTable, level, status};
use vlnbound_plugin_sdk::core::modules::{
    ModuleErrorKind, NavigableViewpoint, NavigatorInput, NavigatorOutput, PlanOutput, PlanReason, PlanUsage,
};
use vlnbound_plugin_sdk::core::{
    BoxProvenance, Candidate, Decision, Detection, EpisodeContext, ModuleError, Observation, OrientedBox,
    PerceptionInput, PlannerInput, SceneObject, SensorFrame, Skill, Subgoal, TemporalObjectGraph,
};
use vlnbound_plugin_sdk::wire::{
    self, CachedFrames, CachedFramesRef, Failure, MapRequest, ObserveRequest, ObserveRequestRef,
};
use vlnbound_plugin_sdk::{
    Control, CreateRequest, Hello, Inputs, Manifest, ParamSpec, ParamType, PluginDescriptor, PluginKind, Quantity,
};

/// Encodes `value` with postcard and compares it with snapshot `name`.
fn postcard<T: Serialize + ?Sized>(name: &str, value: &T) {
    let bytes = wire::encode(value).expect("encodes");
    assert_snapshot(name, Encoding::PostcardHex, &hex(&bytes));
}

/// Encodes `value` as the descriptor and creation request are (compact JSON) and compares it.
fn json<T: Serialize + ?Sized>(name: &str, value: &T) {
    let text = serde_json::to_string(value).expect("encodes");
    assert_snapshot(name, Encoding::Json, &text);
}

/// A box turned a quarter about z: every number exact in binary, no trigonometry.
fn bbox(x: f64) -> OrientedBox {
    let quarter = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    OrientedBox {
        center: Point3::new(x, -2.5, 0.75),
        size: Vector3::new(1.5, 0.25, 2.0),
        rotation: Rotation3::from_matrix_unchecked(quarter),
    }
}

fn objects() -> Vec<SceneObject> {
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

fn frames() -> Vec<SensorFrame> {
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

fn input() -> PerceptionInput {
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

fn detections() -> Vec<Detection> {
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

fn subgoal() -> Subgoal {
    Subgoal { skill: Skill::Approach, target_label: Some("door".into()), target_viewpoint: None, stop_after: true }
}

#[test]
fn reset_request() {
    let ctx = EpisodeContext {
        instr_id: "7_0".into(),
        scan: "scan1".into(),
        instruction: "Walk past the sofa.".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 1.25,
        seed: 42,
    };
    postcard("reset_episode_context", &ctx);
}

#[test]
fn observe_requests_and_response() {
    let input = input();
    let p = Point3::new(0.0, -1.0, 2.0);
    let frames = frames();
    let requests = [
        ("observe_full", ObserveRequestRef::Full(&input), ObserveRequest::Full(input.clone())),
        (
            "observe_store",
            ObserveRequestRef::Store { slot: 4, input: &input },
            ObserveRequest::Store { slot: 4, input: input.clone() },
        ),
        (
            "observe_cached",
            ObserveRequestRef::Cached {
                slot: 4,
                t: 9,
                position_in_world: &p,
                heading_rad: 1.5,
                frames: CachedFramesRef::New(&frames),
            },
            ObserveRequest::Cached {
                slot: 4,
                t: 9,
                position_in_world: p,
                heading_rad: 1.5,
                frames: CachedFrames::New(frames.clone().into()),
            },
        ),
        (
            "observe_cached_frames_kept",
            ObserveRequestRef::Cached {
                slot: 1030,
                t: 2,
                position_in_world: &p,
                heading_rad: 0.25,
                frames: CachedFramesRef::Kept,
            },
            ObserveRequest::Cached {
                slot: 1030,
                t: 2,
                position_in_world: p,
                heading_rad: 0.25,
                frames: CachedFrames::Kept,
            },
        ),
    ];
    for (name, host_side, plugin_side) in requests {
        postcard(name, &host_side);
        // The plugin decodes the host's bytes into the owned request.
        let back: ObserveRequest = wire::decode(&wire::encode(&host_side).expect("encodes")).expect("decodes");
        assert_eq!(back, plugin_side, "{name}");
    }
    postcard("observe_observation", &Observation { vocabulary: "matterport-raw".into(), detections: detections() });
}

#[test]
fn plan_request_and_responses() {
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
    let input = PlannerInput {
        t: 1,
        viewpoint: "v1".into(),
        heading_rad: 0.25,
        graph,
        detections: detections(),
        candidates,
        visited: vec!["v0".into(), "v1".into()],
        reason: PlanReason::Start,
    };
    postcard("plan_planner_input", &input);
    let reasons = [PlanReason::Start, PlanReason::SubgoalDone, PlanReason::TargetLost, PlanReason::Infeasible];
    postcard("plan_reasons", &reasons);
    let usage = PlanUsage { llm_calls: 1, cache_hits: 2, prompt_tokens: 300, completion_tokens: 40, fallback: true };
    let move_to =
        Subgoal { skill: Skill::MoveTo, target_label: None, target_viewpoint: Some("v4".into()), stop_after: false };
    let through = Subgoal { skill: Skill::Through, ..subgoal() };
    let outputs = [
        PlanOutput { decision: Decision::Go(subgoal()), usage },
        PlanOutput { decision: Decision::Go(move_to), usage: PlanUsage::default() },
        PlanOutput { decision: Decision::Go(through), usage: PlanUsage::default() },
        PlanOutput { decision: Decision::Stop, usage: PlanUsage::default() },
    ];
    postcard("plan_outputs", &outputs);
}

#[test]
fn step_request_and_responses() {
    let input = NavigatorInput {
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
    };
    postcard("step_navigator_input", &input);
    postcard("step_navigator_input_without_subgoal", &NavigatorInput { subgoal: None, route: vec![], ..input });
    let outputs = vec![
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
    ];
    postcard("step_navigator_outputs", &outputs);
}

#[test]
fn map_request_and_responses() {
    postcard("map_request", &MapRequest { vocabulary: "scannet20", label: "chair" });
    postcard("map_responses", &[Some("chair".to_string()), None]);
}

#[test]
fn errors_and_failure_payloads() {
    let errors = [
        ModuleError::bad_parameters("plugin `p`: parameter `k`: must be at least 1"),
        ModuleError::incompatible("needs frames"),
        ModuleError::failed("boom"),
    ];
    assert_eq!(
        errors.iter().map(|e| e.kind).collect::<Vec<_>>(),
        [ModuleErrorKind::BadParameters, ModuleErrorKind::Incompatible, ModuleErrorKind::Failed]
    );
    postcard("module_errors", &errors);
    // What each failure puts in the out-buffer, with its status code.
    let failures = [
        Failure::Module(ModuleError::failed("boom")),
        Failure::BadRequest("bad request".into()),
        Failure::BadMethod(99),
    ];
    let text: Vec<String> = failures
        .into_iter()
        .map(|f| {
            let (code, bytes) = f.into_status();
            format!("status {code}: {}", hex(&bytes))
        })
        .collect();
    assert_snapshot("failure_payloads", Encoding::Text, &text.join("\n"));
}

fn manifest() -> Manifest {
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

#[test]
fn descriptor_and_create_request_json() {
    let hello = Hello { abi_version: 4, version: "0.1.0".into(), features: vec!["postcard-calls".into()] };
    for (i, kind) in [PluginKind::Perception, PluginKind::Planner, PluginKind::Navigator, PluginKind::Vocabulary]
        .into_iter()
        .enumerate()
    {
        let mut manifest = manifest();
        // With and without a control variable, each quantity once.
        manifest.control = match i {
            0 => Some(Control { param: "p0".into(), quantity: Quantity::Retention }),
            1 => Some(Control { param: "p2".into(), quantity: Quantity::Iou }),
            _ => None,
        };
        // Perception: a detector reading frames and ideal objects; the others the default.
        if kind == PluginKind::Perception {
            manifest.inputs = Inputs::Both;
        }
        json(&format!("describe_{kind}"), &PluginDescriptor { hello: hello.clone(), kind, manifest });
    }
    let mut frames_only = manifest();
    frames_only.inputs = Inputs::Frames;
    json(
        "describe_perception_frames_only",
        &PluginDescriptor { hello: hello.clone(), kind: PluginKind::Perception, manifest: frames_only },
    );
    let request = CreateRequest { host: hello, params: serde_json::json!({"retention": 0.5, "order": "random"}) };
    json("create_request", &request);
}

#[test]
fn abi_constants() {
    let words = |bytes: usize| bytes as f64 / std::mem::size_of::<usize>() as f64;
    let mut lines = vec![
        format!("abi symbol: {}", abi::abi_symbol("crate")),
        format!("vtable symbol: {}", abi::vtable_symbol("crate")),
        // Sizes in pointer-sized words, the same on every 64- and 32-bit target.
        format!("FfiBuffer words: {}", words(std::mem::size_of::<FfiBuffer>())),
        format!("PluginVTable words: {}", words(std::mem::size_of::<PluginVTable>())),
    ];
    lines.extend(Method::ALL.iter().map(|m| format!("method {} = {}", m.name(), *m as u32)));
    let statuses = [
        ("OK", status::OK),
        ("MODULE_ERROR", status::MODULE_ERROR),
        ("PANIC", status::PANIC),
        ("BAD_REQUEST", status::BAD_REQUEST),
        ("BAD_METHOD", status::BAD_METHOD),
    ];
    lines.extend(statuses.iter().map(|(n, c)| format!("status {n} = {c}")));
    let levels = [
        ("ERROR", level::ERROR),
        ("WARN", level::WARN),
        ("INFO", level::INFO),
        ("DEBUG", level::DEBUG),
        ("TRACE", level::TRACE),
    ];
    lines.extend(levels.iter().map(|(n, c)| format!("level {n} = {c}")));
    assert_snapshot("abi_constants", Encoding::Text, &lines.join("\n"));
}
