//! Host-to-plugin call overhead for an observation of 30 objects (serialize, FFI,
//! deserialize), against the same Rust type called in-process, measured in the same run.
//!
//! Needs the release cdylib: `cargo build --release -p vlnbound-nearest-k` (or
//! `cargo build --release --workspace`), then `cargo bench -p vlnbound-plugin-host`.
//! Prints the median over runs of the mean time per call, the overhead and the ratio, for
//! revisits of a viewpoint (its objects cached in the plugin), revisits on an executor worker
//! (deadline armed per call), and first visits (the whole input sent); then the same with a
//! turn of 40 sensor frames (160x120 depth and colour) in the input: a revisit sends none; and
//! a revisit of a library isolated in a worker process (`isolation = "process"`), in wall time.

use std::hint::black_box;
use std::time::{Duration, Instant};

use serde_json::json;
use vlnbound_core::{EpisodeContext, Frames, Observation, Perception, PerceptionInput, SensorFrame};
use vlnbound_nearest_k::NearestK;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{ExecOptions, Executor, InstanceOptions, Isolation, PluginLibrary, PluginPerception};
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::wire::{decode, encode};
use vlnbound_testkit::bench::{cdylib, median, thread_cpu_time};

const RUNS: usize = 15;
const CALLS: usize = 10_000;

/// Per-call times of one variant: mean wall and thread-CPU time of each run.
#[derive(Default)]
struct Samples {
    wall: Vec<Duration>,
    cpu: Vec<Duration>,
}

impl Samples {
    /// Runs `f` `calls` times and records the mean per call.
    fn run(&mut self, f: &mut dyn FnMut(), calls: usize) {
        let (w, c) = (Instant::now(), thread_cpu_time());
        for _ in 0..calls {
            f();
        }
        self.cpu.push((thread_cpu_time() - c) / calls as u32);
        self.wall.push(w.elapsed() / calls as u32);
    }
}

/// Runs the variants interleaved (run r of every variant, then run r + 1), so that all of them
/// see the same machine load; returns the samples in order.
fn measure(variants: &mut [&mut dyn FnMut()]) -> Vec<Samples> {
    measure_calls(variants, CALLS)
}

/// [`measure`] with `calls` calls per run (for the slow variants).
fn measure_calls(variants: &mut [&mut dyn FnMut()], calls: usize) -> Vec<Samples> {
    for f in variants.iter_mut() {
        for _ in 0..(calls / 10).max(1) {
            f();
        }
    }
    let mut samples: Vec<Samples> = variants.iter().map(|_| Samples::default()).collect();
    for _ in 0..RUNS {
        for (f, s) in variants.iter_mut().zip(samples.iter_mut()) {
            s.run(*f, calls);
        }
    }
    samples
}

/// A turn of 40 frames of 160x120 (depth and colour), the sensor's default.
fn turn() -> Frames {
    let (w, h) = (160u32, 120u32);
    Frames::new(
        (0..40)
            .map(|i| SensorFrame {
                heading_rad: f64::from(i) * 9f64.to_radians(),
                elevation_rad: 0.0,
                world_from_camera: nalgebra::Isometry3::identity(),
                width: w,
                height: h,
                vfov_rad: 1.287,
                depth_m: (0..w * h).map(|p| (p % 1000) as f32 * 0.01).collect(),
                rgb: Some((0..w * h * 3).map(|p| (p % 251) as u8).collect()),
            })
            .collect(),
    )
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn main() {
    let scene = Scene::room(30);
    let input: PerceptionInput = scene.input(0, 0, 0.0);
    assert_eq!(input.ideal.len(), 30);
    // Every object kept: the response carries 30 detections.
    let params = json!({"k": 30, "max_distance_m": 100.0});
    let ctx = EpisodeContext {
        instr_id: "1_0".into(),
        scan: scene.table.scan().into(),
        instruction: "go".into(),
        start_viewpoint: "all".into(),
        heading_rad: 0.0,
        seed: 1,
    };

    let mut native = NearestK::from_params(&params).expect("params");
    native.reset(&ctx).expect("reset");
    let lib = PluginLibrary::load(&cdylib("vlnbound_nearest_k")).expect("load nearest-k");
    let mut loaded = PluginPerception::new(&lib, &params, &InstanceOptions::default()).expect("create");
    loaded.reset(&ctx).expect("reset");
    let expected = native.observe(&input).expect("observe");
    assert_eq!(expected.detections.len(), 30);
    assert_eq!(loaded.observe(&input).expect("observe"), expected, "loaded and in-process answers differ");

    let mut first = PluginPerception::new(&lib, &params, &InstanceOptions::default()).expect("create");
    first.reset(&ctx).expect("reset");
    let mut fresh = input.clone();
    let mut visit = 0u64;
    let mut variants: [&mut dyn FnMut(); 3] = [
        &mut || drop(black_box(native.observe(black_box(&input)))),
        // Revisits: the viewpoint's objects are already in the plugin's cache slot.
        &mut || drop(black_box(loaded.try_observe(black_box(&input)))),
        // First visits: a new viewpoint id every call, so every call sends the whole input.
        &mut || {
            visit += 1;
            fresh.viewpoint = format!("v{visit}");
            drop(black_box(first.try_observe(black_box(&fresh))));
        },
    ];
    let calls = measure(&mut variants);
    // Where the time goes: the four postcard steps of one whole call.
    let req = encode(&input).expect("encode");
    let resp = encode(&expected).expect("encode");
    let copy = input.ideal.clone();
    let steps = measure(&mut [
        &mut || {
            black_box(black_box(&copy) == black_box(&input.ideal));
        },
        &mut || drop(black_box(encode(black_box(&input)))),
        &mut || drop(black_box(decode::<PerceptionInput>(black_box(&req)))),
        &mut || drop(black_box(encode(black_box(&expected)))),
        &mut || drop(black_box(decode::<Observation>(black_box(&resp)))),
    ]);

    // Revisits on an executor worker, where every call arms a deadline; baseline alongside.
    let exec = Executor::new(ExecOptions::default()).expect("executor");
    let (input2, ctx2, params2) = (input.clone(), ctx.clone(), params.clone());
    let armed = exec
        .run(move || {
            let mut p = PluginPerception::new(&lib, &params2, &InstanceOptions::default()).expect("create");
            let mut n = NearestK::from_params(&params2).expect("params");
            p.reset(&ctx2).expect("reset");
            n.reset(&ctx2).expect("reset");
            measure(&mut [&mut || drop(black_box(n.observe(black_box(&input2)))), &mut || {
                drop(black_box(p.try_observe(black_box(&input2))))
            }])
        })
        .expect("job");

    println!(
        "call_overhead: observe with 30 objects in, 30 detections out; median of {RUNS} interleaved runs x {CALLS} calls"
    );
    println!("  {:<34} {:>10} {:>10} {:>8} {:>14}", "variant", "wall us", "cpu us", "ratio", "overhead us");
    let report = |name: &str, s: &Samples, base: &Samples| {
        let (w, c, bc) = (median(&s.wall), median(&s.cpu), median(&base.cpu));
        println!(
            "  {name:<34} {:>10.2} {:>10.2} {:>7.2}x {:>14.2}",
            us(w),
            us(c),
            c.as_secs_f64() / bc.as_secs_f64(),
            us(c) - us(bc)
        );
    };
    report("in-process (baseline)", &calls[0], &calls[0]);
    report("plugin, revisit (target <= 10 us)", &calls[1], &calls[0]);
    report("plugin, first visit (whole input)", &calls[2], &calls[0]);
    report("in-process, on a worker", &armed[0], &armed[0]);
    report("plugin, revisit, deadline armed", &armed[1], &armed[0]);
    // Isolated in a worker process (`isolation = "process"`): a revisit is one round trip over
    // the pipes. Wall time, since the work happens in another process; the in-process plugin's
    // revisit is the baseline.
    let worker = InstanceOptions {
        worker: Some(vec![env!("CARGO_BIN_EXE_vlnbound-plugin-worker").into()]),
        ..InstanceOptions::default()
    };
    let lib_isolated =
        PluginLibrary::load(&cdylib("vlnbound_nearest_k")).expect("load").isolated(Isolation::Process, None);
    let mut isolated = PluginPerception::new(&lib_isolated, &params, &worker).expect("create isolated");
    isolated.reset(&ctx).expect("reset");
    assert_eq!(isolated.try_observe(&input).expect("observe"), expected, "isolated and in-process answers differ");
    let iso = measure_calls(
        &mut [&mut || drop(black_box(loaded.try_observe(black_box(&input)))), &mut || {
            drop(black_box(isolated.try_observe(black_box(&input))))
        }],
        2_000,
    );
    let (base, wall) = (median(&iso[0].wall), median(&iso[1].wall));
    println!(
        "  {:<34} {:>10.2} {:>10} {:>7.2}x {:>14.2}   (wall, against the in-process plugin's {:.2} us)",
        "isolated, revisit (target <= 50 us)",
        us(wall),
        "-",
        wall.as_secs_f64() / base.as_secs_f64(),
        us(wall) - us(base),
        us(base)
    );
    let [eq, a, b, c, d] = [0, 1, 2, 3, 4].map(|i| us(median(&steps[i].cpu)));
    println!(
        "  steps (cpu us): revisit check (objects equal) {eq:.2}; postcard: encode request {a:.2} ({} B), decode request {b:.2}, encode response {c:.2} ({} B), decode response {d:.2}",
        req.len(),
        resp.len()
    );

    // With a turn of 40 frames: the in-process call, a revisit (frames kept in the plugin's
    // slot: none sent) and a first visit (5.4 MB of frames encoded, sent and decoded).
    let mut with_frames = input.clone();
    with_frames.frames = turn();
    let lib = PluginLibrary::load(&cdylib("vlnbound_nearest_k")).expect("load nearest-k");
    let mut kept = PluginPerception::new(&lib, &params, &InstanceOptions::default()).expect("create");
    kept.reset(&ctx).expect("reset");
    assert_eq!(kept.try_observe(&with_frames).expect("observe"), expected);
    let revisits = measure(&mut [&mut || drop(black_box(native.observe(black_box(&with_frames)))), &mut || {
        drop(black_box(kept.try_observe(black_box(&with_frames))))
    }]);
    let mut sent = PluginPerception::new(&lib, &params, &InstanceOptions::default()).expect("create");
    sent.reset(&ctx).expect("reset");
    let mut visit = 0u64;
    let mut fresh_frames = with_frames.clone();
    let firsts = measure_calls(
        &mut [&mut || drop(black_box(native.observe(black_box(&with_frames)))), &mut || {
            visit += 1;
            fresh_frames.viewpoint = format!("f{visit}");
            drop(black_box(sent.try_observe(black_box(&fresh_frames))));
        }],
        20,
    );
    println!("  with 40 frames of 160x120 ({:.1} MB of pixels):", with_frames.frames.pixel_bytes() as f64 / 1e6);
    report("in-process (baseline)", &revisits[0], &revisits[0]);
    report("plugin, revisit (target <= 20 us)", &revisits[1], &revisits[0]);
    report("plugin, first visit (frames sent)", &firsts[1], &firsts[0]);
}
