//! Cost of an `observe` call of `ideal-false-positives` and `ideal-aspect` on a revisit with 30
//! ideal objects (the host bench's scene, `Scene::room(30)` at viewpoint `all`), against
//! `ideal-masking` measured in the same run: loaded through the host (serialize, FFI,
//! deserialize, the plugin's work) and in-process (the plugin's work alone).
//!
//! Needs the release cdylibs: `cargo build --release -p vlnbound-ideal-masking
//! -p vlnbound-ideal-aspect -p vlnbound-ideal-false-positives`, then
//! `cargo bench -p vlnbound-ideal-false-positives`. Prints, per variant, the median over runs of
//! the mean thread-CPU time per call and its ratio to masking's (same mode).

use std::hint::black_box;
use std::time::Duration;

use serde_json::{Value, json};
use vlnbound_ideal_aspect::IdealAspect;
use vlnbound_ideal_false_positives::IdealFalsePositives;
use vlnbound_ideal_masking::IdealMasking;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{InstanceOptions, PluginLibrary, PluginPerception};
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::{EpisodeContext, Perception, PerceptionInput};
use vlnbound_testkit::bench::{cdylib, median, thread_cpu_time};

const RUNS: usize = 15;
const CALLS: usize = 2_000;

/// One measured variant: a name and the call it makes.
struct Variant<'a> {
    name: String,
    call: Box<dyn FnMut() + 'a>,
    per_call: Vec<Duration>,
}

fn main() {
    let scene = Scene::room(30);
    let input: PerceptionInput = scene.input(0, 0, 0.0);
    assert_eq!(input.ideal.len(), 30);
    let ctx = EpisodeContext {
        instr_id: "1_0".into(),
        scan: scene.table.scan().into(),
        instruction: "go".into(),
        start_viewpoint: "all".into(),
        heading_rad: 0.0,
        seed: 1,
    };
    let masking = json!({"retention": 1.0});
    let fp_mean = json!({"mean_per_viewpoint": 3.0});
    let fp_ratio = json!({"ratio": 0.5});
    let aspect = json!({"target_iou": 0.5});

    let libs = [
        ("vlnbound_ideal_masking", &masking),
        ("vlnbound_ideal_false_positives", &fp_mean),
        ("vlnbound_ideal_false_positives", &fp_ratio),
        ("vlnbound_ideal_aspect", &aspect),
    ];
    let mut loaded: Vec<(String, PluginPerception)> = libs
        .iter()
        .map(|(lib, params)| {
            let library = PluginLibrary::load(&cdylib(lib)).expect("load");
            let mut p = PluginPerception::new(&library, params, &InstanceOptions::default()).expect("create");
            p.reset(&ctx).expect("reset");
            (format!("{} {params}", library.name()), p)
        })
        .collect();
    let native = |params: &Value| -> Box<dyn Perception> {
        let mut p: Box<dyn Perception> = if params.get("retention").is_some() {
            Box::new(IdealMasking::from_params(params).expect("params"))
        } else if params.get("target_iou").is_some() {
            Box::new(IdealAspect::from_params(params).expect("params"))
        } else {
            Box::new(IdealFalsePositives::from_params(params).expect("params"))
        };
        p.reset(&ctx).expect("reset");
        p
    };
    let mut natives: Vec<Box<dyn Perception>> = libs.iter().map(|(_, params)| native(params)).collect();
    for ((name, p), n) in loaded.iter_mut().zip(natives.iter_mut()) {
        let (a, b) = (p.observe(&input).expect("observe"), n.observe(&input).expect("observe"));
        assert_eq!(a, b, "{name}: loaded and in-process answers differ");
        println!("  {name}: {} detections out", a.detections.len());
    }

    let mut variants: Vec<Variant> = Vec::new();
    for (n, params) in natives.iter_mut().zip(libs.iter().map(|(_, p)| p)) {
        let input = &input;
        variants.push(Variant {
            name: format!("in-process {params}"),
            call: Box::new(move || drop(black_box(n.observe(black_box(input))))),
            per_call: Vec::new(),
        });
    }
    for (name, p) in loaded.iter_mut() {
        let input = &input;
        variants.push(Variant {
            name: format!("plugin, revisit: {name}"),
            call: Box::new(move || drop(black_box(p.try_observe(black_box(input))))),
            per_call: Vec::new(),
        });
    }
    // Warm up, then interleave the runs so every variant sees the same machine load.
    for v in variants.iter_mut() {
        for _ in 0..CALLS / 10 {
            (v.call)();
        }
    }
    for _ in 0..RUNS {
        for v in variants.iter_mut() {
            let start = thread_cpu_time();
            for _ in 0..CALLS {
                (v.call)();
            }
            v.per_call.push((thread_cpu_time() - start) / CALLS as u32);
        }
    }

    println!("call cost, 30 objects in, median of {RUNS} interleaved runs x {CALLS} calls (thread CPU time)");
    println!("  {:<78} {:>9} {:>14}", "variant", "us/call", "x masking");
    let k = libs.len();
    for (i, v) in variants.iter().enumerate() {
        let base = median(&variants[if i < k { 0 } else { k }].per_call).as_secs_f64();
        let t = median(&v.per_call).as_secs_f64();
        println!("  {:<78} {:>9.2} {:>13.2}x", v.name, t * 1e6, t / base);
    }
}
