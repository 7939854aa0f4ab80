//! Process-protocol snapshots: one example of every message of `plugins/PROTOCOL.md`, built from
//! the wire snapshots' fixed values, encoded by the real encoder, and compared with the files in
//! `tests/snapshots/process/` (`{"header": ..., "payload_hex": ...}`). Other SDKs (the Python
//! one's tests) decode these files, so a change to a payload type fails in every language.
//! Renew with `VLNBOUND_UPDATE_SNAPSHOTS=1 cargo test -p vlnbound-plugin-sdk` after bumping
//! `PROTOCOL_VERSION` (a message changed) or `ABI_VERSION` (a payload type changed).

mod snapshot;

use std::path::PathBuf;

use nalgebra::Point3;
use serde::Serialize;
use snapshot::values::*;
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::process::{
    CallRef, Encoding, ErrorStatus, HostMessage, JsonObserveRequest, PROTOCOL_VERSION, PluginMessage,
    ProcessDescriptor, read_frame, write_frame,
};
use vlnbound_plugin_sdk::wire::{CachedFramesRef, MapRequest, ObserveRequestRef};
use vlnbound_plugin_sdk::{Inputs, PluginKind};

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/process").join(format!("{name}.json"))
}

/// Frames `header` and `payload`, reads the frame back, and compares it with snapshot `name`.
fn check(name: &str, header: &[u8], payload: &[u8]) {
    let mut bytes = Vec::new();
    write_frame(&mut bytes, header, payload).expect("frames");
    let (h, p) = read_frame(&mut &bytes[..]).expect("reads").expect("one frame");
    assert_eq!((&h[..], &p[..]), (header, payload), "{name}: framing round trip");
    let header: serde_json::Value = serde_json::from_slice(&h).expect("the header is JSON");
    assert!(header["type"].is_string(), "{name}: a header has a string type");
    let hex: String = p.iter().map(|b| format!("{b:02x}")).collect();
    let body = serde_json::to_string_pretty(&serde_json::json!({"header": header, "payload_hex": hex})).expect("json");
    let body = format!("{body}\n");
    let file = path(name);
    if std::env::var("VLNBOUND_UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(file.parent().expect("dir")).expect("snapshot dir");
        std::fs::write(&file, &body).expect("write snapshot");
        return;
    }
    let old = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(
        old == body,
        "process snapshot `{name}` differs from {}: bump PROTOCOL_VERSION (a message changed) or ABI_VERSION (a \
         payload type changed), then renew with VLNBOUND_UPDATE_SNAPSHOTS=1 cargo test -p vlnbound-plugin-sdk\n\
         --- snapshot\n{old}\n+++ now\n{body}",
        file.display()
    );
}

fn message<T: Serialize>(name: &str, m: &T) {
    check(name, &serde_json::to_vec(m).expect("encodes"), &[]);
}

fn call<T: Serialize>(name: &str, method: &str, request: &T) {
    check(name, &serde_json::to_vec(&CallRef::new(method, request)).expect("encodes"), &[]);
}

fn ok<T: Serialize>(name: &str, value: &T) {
    let value = Some(serde_json::to_value(value).expect("encodes"));
    message(name, &PluginMessage::Ok { value });
}

#[test]
fn conversation_messages() {
    let encodings = vec![Encoding::Json, Encoding::Postcard];
    let host = "vlnbound".to_string();
    message("host_hello", &HostMessage::Hello { protocol: PROTOCOL_VERSION, host, version: "0.1.0".into(), encodings });
    let sdk = "vlnbound-python".to_string();
    let hello =
        PluginMessage::Hello { protocol: PROTOCOL_VERSION, encoding: Encoding::Json, sdk, version: "0.1.0".into() };
    message("plugin_hello", &hello);
    message("describe", &HostMessage::Describe);
    let mut m = manifest();
    m.inputs = Inputs::Frames;
    ok("describe_ok", &ProcessDescriptor { kind: PluginKind::Perception, manifest: m });
    let params = serde_json::json!({"max_objects": 3, "labels": ["door"]});
    let features = vec!["process-protocol".into(), "blobs".into()];
    message("create", &HostMessage::Create { params, features });
    message("ok_null", &PluginMessage::Ok { value: None });
    message("log", &PluginMessage::Log { level: "info".into(), message: "loaded model.onnx".into() });
    message("shutdown", &HostMessage::Shutdown);
    let errors = [
        (
            "error_module",
            ErrorStatus::Module,
            Some(ModuleError::bad_parameters("plugin `p`: unknown parameter `k`")),
            None,
        ),
        ("error_panic", ErrorStatus::Panic, None, Some("Traceback (most recent call last): ...")),
        ("error_bad_request", ErrorStatus::BadRequest, None, Some("create came twice")),
        ("error_bad_method", ErrorStatus::BadMethod, None, Some("a planner has no method `observe`")),
    ];
    for (name, status, error, text) in errors {
        message(name, &PluginMessage::Error { status, error, message: text.map(String::from) });
    }
}

#[test]
fn observe_calls_with_blobs() {
    let input = input();
    let p = Point3::new(0.0, -1.0, 2.0);
    let frames = frames();
    let requests = [
        ("call_observe_full", ObserveRequestRef::Full(&input)),
        ("call_observe_store", ObserveRequestRef::Store { slot: 4, input: &input }),
        (
            "call_observe_cached_new_frames",
            ObserveRequestRef::Cached {
                slot: 4,
                t: 9,
                position_in_world: &p,
                heading_rad: 1.5,
                frames: CachedFramesRef::New(&frames),
            },
        ),
        (
            "call_observe_cached_frames_kept",
            ObserveRequestRef::Cached {
                slot: 1030,
                t: 2,
                position_in_world: &p,
                heading_rad: 0.25,
                frames: CachedFramesRef::Kept,
            },
        ),
    ];
    for (name, request) in requests {
        let mut payload = Vec::new();
        let json = JsonObserveRequest::new(&request, &mut payload);
        check(name, &serde_json::to_vec(&CallRef::new("observe", &json)).expect("encodes"), &payload);
    }
    let observation = vlnbound_plugin_sdk::core::Observation { vocabulary: "nyu40".into(), detections: detections() };
    ok("ok_observation", &observation);
}

#[test]
fn the_other_calls_and_answers() {
    call("call_reset", "reset", &episode_context());
    call("call_plan", "plan", &planner_input());
    for (i, out) in plan_outputs().iter().enumerate() {
        ok(&format!("ok_plan_{i}"), out);
    }
    let input = navigator_input();
    call("call_step", "step", &input);
    let without = vlnbound_plugin_sdk::core::modules::NavigatorInput { subgoal: None, route: vec![], ..input };
    call("call_step_without_subgoal", "step", &without);
    for (i, out) in navigator_outputs().iter().enumerate() {
        ok(&format!("ok_step_{i}"), out);
    }
    call("call_map", "map", &MapRequest { vocabulary: "scannet20", label: "chair" });
    ok("ok_map_some", &Some("chair"));
    ok("ok_map_none", &None::<String>);
}
