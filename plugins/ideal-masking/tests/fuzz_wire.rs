//! Fuzzing the plugin wire on both sides of the ABI, on the stable toolchain
//! (`vlnbound_testkit::fuzz`). It lives here because this crate links the SDK, the host and the
//! testkit, and is the reference perception plugin. Plugin side: the SDK's `create` and `call`
//! shims of this plugin and of one small plugin per other kind take mutated requests (JSON
//! creation requests, postcard calls seeded with the encodings of real messages); a bad request
//! must come back as `BAD_REQUEST` or `BAD_METHOD`, never as a panic, and every answer must
//! decode on the host side. Host side: the decoders the host runs on a plugin's answers
//! (postcard responses, the JSON descriptor, `--params` text) and the output check after them.
//! `VLNBOUND_FUZZ_SECS=600` runs each target for ten minutes.

use std::ffi::c_void;

use nalgebra::{Isometry3, Point3, Vector3};
use vlnbound_ideal_masking::{IdealMasking, PLUGIN_NAME};
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{check_manifest, output_check, params_from_toml_str};
use vlnbound_plugin_sdk::abi::{FfiBuffer, Method, PluginVTable, status};
use vlnbound_plugin_sdk::core::modules::{
    Candidate, Decision, EpisodeContext, ModuleError, NavigableViewpoint, NavigatorInput, NavigatorOutput, PlanOutput,
    PlanReason, PlanUsage, PlannerInput, Skill, Subgoal,
};
use vlnbound_plugin_sdk::core::{Frames, Navigator, Observation, Perception, Planner, SensorFrame, VocabularyMapper};
use vlnbound_plugin_sdk::shim::{NavigatorExport, PerceptionExport, PlannerExport, VocabularyExport, vtable};
use vlnbound_plugin_sdk::wire::{CachedFramesRef, MapRequest, ObserveRequestRef, decode, encode};
use vlnbound_plugin_sdk::{CreateRequest, Hello, Manifest, PluginDescriptor, PluginInfo, PluginKind};
use vlnbound_testkit::fuzz::{self, Seed, Verdict};

/// A planner that always stops, a navigator that always asks for a plan, a mapper that keeps
/// every label: the shims around them are what is fuzzed.
struct Stub;

impl PluginInfo for Stub {
    fn manifest() -> Manifest {
        Manifest::new("fuzz-stub", "1", "Answers every call.")
    }
    fn from_params(_: &serde_json::Value) -> Result<Self, ModuleError> {
        Ok(Stub)
    }
}

impl Planner for Stub {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }
    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let _ = input.graph.to_prompt_text();
        Ok(PlanOutput { decision: Decision::Stop, usage: PlanUsage::default() })
    }
}

impl Navigator for Stub {
    fn reset(&mut self, _: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(())
    }
    fn step(&mut self, _: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        Ok(NavigatorOutput::NeedPlan(PlanReason::Start))
    }
}

impl VocabularyMapper for Stub {
    fn map(&self, _: &str, label: &str) -> Option<String> {
        Some(label.to_string())
    }
}

static VTABLES: [PluginVTable; 4] = [
    vtable::<PerceptionExport<IdealMasking>>(),
    vtable::<PlannerExport<Stub>>(),
    vtable::<NavigatorExport<Stub>>(),
    vtable::<VocabularyExport<Stub>>(),
];

/// Byte 0 of a plugin-side input picks the plugin (`VTABLES`, or creation when 4), byte 1
/// the method code; the rest is the request.
fn tagged(plugin: u8, method: Method, payload: Vec<u8>) -> Vec<u8> {
    [vec![plugin, method as u8], payload].concat()
}

fn context() -> EpisodeContext {
    EpisodeContext {
        instr_id: "4332_0".into(),
        scan: "conformance".into(),
        instruction: "Walk past the sofa and stop at the door.".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 4.055,
        seed: 7,
    }
}

fn frame() -> SensorFrame {
    SensorFrame {
        heading_rad: 0.5,
        elevation_rad: 0.0,
        world_from_camera: Isometry3::new(Vector3::new(1.0, 2.0, 1.5), Vector3::new(0.0, 0.3, 0.0)),
        width: 4,
        height: 2,
        vfov_rad: 1.0,
        depth_m: vec![0.0, 1.5, 2.25, 3.0, 0.5, 9.75, 4.0, 1.0],
        rgb: Some((0..24).collect()),
    }
}

fn plugin_side_seeds() -> Vec<Seed> {
    let scene = Scene::room(6);
    let input = scene.input(1, 2, 0.25);
    let frames = Frames::new(vec![frame()]);
    let with_frames = vlnbound_plugin_sdk::core::PerceptionInput { frames: frames.clone(), ..scene.input(2, 3, 1.0) };
    let p = Point3::new(1.0, -2.0, 1.5);
    let detections = IdealMasking::from_params(&serde_json::json!({"retention": 0.5})).and_then(|mut n| {
        n.reset(&context())?;
        n.observe(&input)
    });
    let detections = detections.expect("ideal-masking observes the conformance scene").detections;
    let planner = PlannerInput {
        t: 2,
        viewpoint: "v1".into(),
        heading_rad: 0.5,
        graph: {
            let mut g = vlnbound_plugin_sdk::core::TemporalObjectGraph::new();
            g.push("v0", ["sofa", "door"]);
            g.push("v1", ["door"]);
            g
        },
        detections: detections.clone(),
        candidates: vec![Candidate {
            viewpoint: "v2".into(),
            heading_rad: 1.0,
            distance_m: 2.5,
            rise_m: 0.0,
            objects: vec!["door".into()],
            further: vec!["v3".into()],
        }],
        visited: vec!["v0".into(), "v1".into()],
        reason: PlanReason::SubgoalDone,
    };
    let subgoal =
        Subgoal { skill: Skill::Approach, target_label: Some("door".into()), target_viewpoint: None, stop_after: true };
    let navigator = NavigatorInput {
        t: 2,
        viewpoint: "v1".into(),
        position_in_world: p,
        heading_rad: 0.5,
        detections,
        subgoal: Some(subgoal),
        navigable: vec![NavigableViewpoint { viewpoint: "v2".into(), position_in_world: p, hops: 1 }],
        route: vec!["v2".into()],
    };
    let create = |params| {
        let host =
            Hello { abi_version: vlnbound_plugin_sdk::abi::ABI_VERSION, version: "0.1.0".into(), features: vec![] };
        serde_json::to_vec(&CreateRequest { host, params }).expect("a create request encodes")
    };
    let cached = ObserveRequestRef::Cached {
        slot: 4,
        t: 5,
        position_in_world: &p,
        heading_rad: 2.0,
        frames: CachedFramesRef::Kept,
    };
    let cached_new = ObserveRequestRef::Cached {
        slot: 1024,
        t: 6,
        position_in_world: &p,
        heading_rad: 2.0,
        frames: CachedFramesRef::New(&frames),
    };
    let seeds = [
        ("create ideal-masking", tagged(4, Method::Reset, create(serde_json::json!({"retention": 0.5})))),
        ("reset", tagged(0, Method::Reset, enc(&context()))),
        ("observe full", tagged(0, Method::Observe, enc(&ObserveRequestRef::Full(&input)))),
        ("observe store", tagged(0, Method::Observe, enc(&ObserveRequestRef::Store { slot: 4, input: &input }))),
        ("observe cached", tagged(0, Method::Observe, enc(&cached))),
        (
            "observe store frames",
            tagged(0, Method::Observe, enc(&ObserveRequestRef::Store { slot: 1024, input: &with_frames })),
        ),
        ("observe cached frames", tagged(0, Method::Observe, enc(&cached_new))),
        ("plan", tagged(1, Method::Plan, enc(&planner))),
        ("step", tagged(2, Method::Step, enc(&navigator))),
        ("map", tagged(3, Method::Map, enc(&MapRequest { vocabulary: "scannet20", label: "chair" }))),
    ];
    seeds.into_iter().map(|(name, bytes)| Seed::new(name, bytes)).collect()
}

/// The postcard encoding of a real message.
fn enc<T: serde::Serialize>(value: &T) -> Vec<u8> {
    encode(value).expect("a message encodes")
}

/// Live instances of the four plugins, made once: state (the perception plugin's episode and
/// cache slots) carries over from case to case, as it does in a run.
struct Instances([*mut c_void; 4]);

// SAFETY: the instances are used by the fuzz worker thread only, one call at a time, as the
// host uses them.
unsafe impl Send for Instances {}

/// Runs `create` of plugin `k`: status, instance, the answer's bytes.
fn create(k: usize, request: &[u8]) -> (i32, *mut c_void, Vec<u8>) {
    let vt = &VTABLES[k];
    let (mut instance, mut out) = (std::ptr::null_mut(), FfiBuffer::empty());
    // SAFETY: the request is `request.len()` readable bytes; both out-pointers are writable;
    // the answer is copied out before the same library frees it.
    unsafe {
        let code = (vt.create)(request.as_ptr(), request.len(), None, &mut instance, &mut out);
        let bytes = out.as_slice().to_vec();
        (vt.free_buffer)(out);
        (code, instance, bytes)
    }
}

/// Runs `call` of plugin `k` on `instance`: status and the answer's bytes.
fn call(k: usize, instance: *mut c_void, method: u32, request: &[u8]) -> (i32, Vec<u8>) {
    let vt = &VTABLES[k];
    let mut out = FfiBuffer::empty();
    // SAFETY: `instance` is a live instance of plugin `k` (made by its `create`); as above.
    unsafe {
        let code = (vt.call)(instance, method, request.as_ptr(), request.len(), &mut out);
        let bytes = out.as_slice().to_vec();
        (vt.free_buffer)(out);
        (code, bytes)
    }
}

impl Instances {
    fn new() -> Self {
        let make = |k: usize| match create(k, &plugin_side_seeds()[0].bytes[2..]) {
            (status::OK, instance, _) => instance,
            (code, _, bytes) => panic!("plugin {k}: create failed ({code}): {}", String::from_utf8_lossy(&bytes)),
        };
        Instances([make(0), make(1), make(2), make(3)])
    }
}

impl Drop for Instances {
    fn drop(&mut self) {
        for (vt, &instance) in VTABLES.iter().zip(&self.0) {
            // SAFETY: each instance was made by this vtable's `create` and is destroyed once.
            unsafe { (vt.destroy)(instance) };
        }
    }
}

/// Whether `bytes` decode as the answer the host expects of `method` (what it decodes an OK
/// answer as).
fn answer_decodes(method: Option<Method>, bytes: &[u8]) -> Result<(), String> {
    match method {
        Some(Method::Reset) => decode::<()>(bytes),
        Some(Method::Observe) => decode::<Observation>(bytes).map(drop),
        Some(Method::Plan) => decode::<PlanOutput>(bytes).map(drop),
        Some(Method::Step) => decode::<NavigatorOutput>(bytes).map(drop),
        Some(Method::Map) => decode::<Option<String>>(bytes).map(drop),
        None => Err("an OK answer to an unknown method".into()),
    }
}

/// The verdict on one plugin-side input (see [`tagged`]).
fn check_plugin_side(instances: &Instances, bytes: &[u8]) -> Verdict {
    let (k, method) = (usize::from(bytes.first().copied().unwrap_or(0)) % 5, bytes.get(1).copied().unwrap_or(0));
    let payload = bytes.get(2..).unwrap_or_default();
    let (code, answer) = if k == 4 {
        let (code, instance, answer) = create(0, payload);
        if code == status::OK {
            // SAFETY: a live instance just made by plugin 0, destroyed once.
            unsafe { (VTABLES[0].destroy)(instance) };
        }
        (code, answer)
    } else {
        call(k, instances.0[k], u32::from(method), payload)
    };
    let text = String::from_utf8_lossy(&answer);
    match code {
        status::OK if k == 4 => Verdict::Accepted,
        status::OK => match answer_decodes(Method::from_code(u32::from(method)), &answer) {
            Ok(()) => Verdict::Accepted,
            Err(e) => Verdict::Violation(format!("plugin {k} answered OK with bytes the host cannot decode: {e}")),
        },
        status::MODULE_ERROR => match decode::<ModuleError>(&answer) {
            Ok(e) if k == 4 && !e.message.contains(PLUGIN_NAME) => {
                Verdict::Violation(format!("a parameter error does not name the plugin: {}", e.message))
            }
            Ok(_) => Verdict::Rejected,
            Err(e) => Verdict::Violation(format!("plugin {k}: undecodable module error: {e}")),
        },
        status::BAD_REQUEST | status::BAD_METHOD if !text.trim().is_empty() => Verdict::Rejected,
        status::PANIC => Verdict::Violation(format!("plugin {k} panicked: {text}")),
        other => Verdict::Violation(format!("plugin {k}: status {other} with answer {text:?}")),
    }
}

#[test]
fn fuzzed_requests_never_panic_a_plugin_and_every_answer_decodes() {
    let instances = Instances::new();
    fuzz::run("wire-plugin-side", plugin_side_seeds(), &[], 10_000, move |bytes| check_plugin_side(&instances, bytes));
}

/// Byte 0 of a host-side input picks what the host decodes the rest as.
const OBSERVATION: u8 = 0;
const MODULE_ERROR: u8 = 1;
const PLAN: u8 = 2;
const STEP: u8 = 3;
const LABEL: u8 = 4;
const DESCRIPTOR: u8 = 5;
const PARAMS: u8 = 6;

/// The answers of real plugins, two descriptors and `--params` texts.
fn host_side_seeds() -> Vec<Seed> {
    let scene = Scene::room(6);
    let mut plugin = IdealMasking::from_params(&serde_json::json!({"retention": 0.4})).expect("ideal-masking");
    let bad_params = IdealMasking::from_params(&serde_json::json!({"retention": 2.0})).err();
    let bad_params = bad_params.expect("a retention of 2 is refused");
    plugin.reset(&context()).expect("reset");
    let observation = plugin.observe(&scene.input(1, 1, 0.5)).expect("observe");
    let subgoal =
        Subgoal { skill: Skill::MoveTo, target_label: None, target_viewpoint: Some("v2".into()), stop_after: false };
    let plan =
        PlanOutput { decision: Decision::Go(subgoal), usage: PlanUsage { llm_calls: 1, ..PlanUsage::default() } };
    let step = NavigatorOutput::Move {
        to: "v2".into(),
        skill: Skill::Through,
        target_point: Some(Point3::new(0.5, 1.5, 0.0)),
        subgoal_done: true,
    };
    let descriptor = |kind, manifest| {
        let d = PluginDescriptor { hello: Hello::sdk(), kind, manifest };
        serde_json::to_vec_pretty(&d).expect("a descriptor encodes")
    };
    let seeds = [
        ("observation", OBSERVATION, enc(&observation)),
        ("module error", MODULE_ERROR, enc(&bad_params)),
        ("plan", PLAN, enc(&plan)),
        ("step", STEP, enc(&step)),
        ("label", LABEL, enc(&Some("door".to_string()))),
        ("ideal-masking descriptor", DESCRIPTOR, descriptor(PluginKind::Perception, IdealMasking::manifest())),
        ("stub descriptor", DESCRIPTOR, descriptor(PluginKind::Planner, Stub::manifest())),
        ("params", PARAMS, b"k = 5, categories = [\"door\"], rate = 0.5".to_vec()),
        ("params lines", PARAMS, b"k = 5\norder = \"instruction-first\"\n[nested]\nx = [1.5, 2]\n".to_vec()),
    ];
    seeds.into_iter().map(|(name, tag, bytes)| Seed::new(name, [vec![tag], bytes].concat())).collect()
}

/// The verdict on a postcard decoding of a plugin's answer.
fn decoded<T>(result: Result<T, String>) -> Verdict {
    match result {
        Ok(_) => Verdict::Accepted,
        Err(e) if e.starts_with("postcard decoding failed") => Verdict::Rejected,
        Err(e) => Verdict::Violation(format!("unexpected decoding error: {e}")),
    }
}

/// The verdict on one host-side input: what the host makes of a plugin's answer.
fn check_host_side(input: &vlnbound_plugin_sdk::core::PerceptionInput, bytes: &[u8]) -> Verdict {
    let (tag, rest) = bytes.split_first().map_or((OBSERVATION, &[][..]), |(t, r)| (*t % 7, r));
    match tag {
        OBSERVATION => match decode::<Observation>(rest) {
            // The host checks every observation before anything uses it.
            Ok(obs) => match output_check::check_observation(input, &obs) {
                Ok(()) => Verdict::Accepted,
                Err(e) if e.starts_with("detection #") => Verdict::Rejected,
                Err(e) => Verdict::Violation(format!("the output check does not name the detection: {e}")),
            },
            Err(e) => decoded::<()>(Err(e)),
        },
        MODULE_ERROR => decoded(decode::<ModuleError>(rest)),
        PLAN => decoded(decode::<PlanOutput>(rest)),
        STEP => decoded(decode::<NavigatorOutput>(rest)),
        LABEL => decoded(decode::<Option<String>>(rest)),
        DESCRIPTOR => match serde_json::from_slice::<PluginDescriptor>(rest) {
            Err(_) => Verdict::Rejected,
            Ok(d) => match check_manifest(&d.manifest) {
                Ok(()) => Verdict::Accepted,
                Err(e) if e.contains(&format!("`{}`", d.manifest.name)) => Verdict::Rejected,
                Err(e) => Verdict::Violation(format!("the manifest error does not name the plugin: {e}")),
            },
        },
        _ => match std::str::from_utf8(rest).map(|text| params_from_toml_str("fuzz-plugin", text)) {
            Err(_) | Ok(Ok(_)) => Verdict::Accepted,
            Ok(Err(e)) if e.to_string().contains("plugin `fuzz-plugin`") => Verdict::Rejected,
            Ok(Err(e)) => Verdict::Violation(format!("the parameter error does not name the plugin: {e}")),
        },
    }
}

#[test]
fn fuzzed_plugin_answers_never_panic_the_host_and_rejections_name_the_plugin() {
    let input = Scene::room(6).input(1, 1, 0.5);
    fuzz::run("wire-host-side", host_side_seeds(), &[], 10_000, move |bytes| check_host_side(&input, bytes));
}
