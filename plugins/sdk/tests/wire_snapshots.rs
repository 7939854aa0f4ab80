//! Wire snapshots: every payload that crosses the ABI, built from fixed values (every enum
//! variant, every optional field both present and absent), encoded with the real encoder
//! (postcard for calls, JSON for the descriptor and creation request) and compared with the
//! committed files in `tests/snapshots/`. An encoding change fails here until `ABI_VERSION` is
//! bumped and the snapshots renewed (see `snapshot/mod.rs`); nushell's protocol snapshots are
//! the model.

mod snapshot;

use nalgebra::Point3;
use serde::Serialize;
use snapshot::values::*;
use snapshot::{Encoding, assert_snapshot, hex};
use vlnbound_plugin_sdk::abi::{self, FfiBuffer, Method, PluginVTable, level, status};
use vlnbound_plugin_sdk::core::modules::{ModuleErrorKind, NavigatorInput, PlanReason};
use vlnbound_plugin_sdk::core::{ModuleError, Observation};
use vlnbound_plugin_sdk::wire::{
    self, CachedFrames, CachedFramesRef, Failure, MapRequest, ObserveRequest, ObserveRequestRef,
};
use vlnbound_plugin_sdk::{Control, CreateRequest, Hello, Inputs, PluginDescriptor, PluginKind, Quantity};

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

#[test]
fn reset_request() {
    postcard("reset_episode_context", &episode_context());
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
    let input = planner_input();
    postcard("plan_planner_input", &input);
    let reasons = [PlanReason::Start, PlanReason::SubgoalDone, PlanReason::TargetLost, PlanReason::Infeasible];
    postcard("plan_reasons", &reasons);
    let outputs = plan_outputs();
    postcard("plan_outputs", &outputs);
}

#[test]
fn step_request_and_responses() {
    let input = navigator_input();
    postcard("step_navigator_input", &input);
    postcard("step_navigator_input_without_subgoal", &NavigatorInput { subgoal: None, route: vec![], ..input });
    let outputs = navigator_outputs();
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
