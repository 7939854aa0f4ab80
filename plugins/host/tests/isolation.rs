//! `isolation = "process"`: a library served by a worker child. A segfault, an abort, a stack
//! overflow or a runaway allocation ends the child, not the test process, and comes back as an
//! error naming the plugin, the method and the signal; a hang kills the child and leaves no
//! thread behind; the answers are the in-process answers. The same checks run for a command
//! plugin declared by a `NAME.plugin.toml` file (here the worker itself as the command).

mod support;

use std::time::{Duration, Instant};

use serde_json::json;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{
    HostError, InstanceOptions, Isolation, PluginLibrary, PluginPerception, SearchPath, is_timeout,
};

const WORKER: &str = env!("CARGO_BIN_EXE_vlnbound-plugin-worker");

fn options(timeout: Duration) -> InstanceOptions {
    InstanceOptions { call_timeout: timeout, worker: Some(vec![WORKER.into()]), ..InstanceOptions::default() }
}

fn isolated(memory_limit_mb: Option<u64>) -> PluginLibrary {
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_fixture_misbehaving")).unwrap();
    lib.isolated(Isolation::Process, memory_limit_mb.map(|m| m << 20))
}

fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").map(|d| d.count()).unwrap_or(0)
}

#[test]
fn an_isolated_library_answers_exactly_as_in_process() {
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_fixture_misbehaving")).unwrap();
    let scene = Scene::room(8);
    for output in ["echo", "frames"] {
        let params = json!({ "output": output });
        let mut here = PluginPerception::new(&lib, &params, &InstanceOptions::default()).unwrap();
        let mut there = PluginPerception::new(&isolated(None), &params, &options(Duration::from_secs(20))).unwrap();
        assert_eq!(there.library().transport(), "library, isolated in a process");
        here.try_reset(&support::episode()).unwrap();
        there.try_reset(&support::episode()).unwrap();
        // First visits, revisits (cached inputs) and frames.
        for (i, (vp, t)) in [(0, 0), (1, 1), (0, 2), (2, 3), (1, 4)].into_iter().enumerate() {
            let mut input = scene.input(vp, t, 0.25 * i as f64);
            if output == "frames" {
                input.frames = support::turn(3, vp as u32);
            }
            assert_eq!(there.try_observe(&input).unwrap(), here.try_observe(&input).unwrap(), "{output} call {i}");
        }
    }
}

#[test]
fn a_crash_fails_the_call_with_the_signal_and_a_fresh_instance_works() {
    let input = Scene::room(5).input(0, 0, 0.0);
    let cases = [
        ("segfault", None, "signal 11 (SIGSEGV)"),
        ("abort", None, "signal 6 (SIGABRT)"),
        ("stack_overflow", None, "SIG"),
        ("alloc", Some(512), "(its memory limit: 512 MiB)"),
    ];
    for (crash, limit, expected) in cases {
        let lib = isolated(limit);
        let mut p =
            PluginPerception::new(&lib, &json!({ "crash_in_observe": crash }), &options(Duration::from_secs(60)))
                .unwrap();
        p.try_reset(&support::episode()).unwrap();
        let e = p.try_observe(&input).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, HostError::Crashed { .. }), "{crash}: {text}");
        assert!(text.starts_with("plugin `misbehaving`: the plugin process was killed by"), "{crash}: {text}");
        assert!(text.contains("in observe") && text.contains(expected), "{crash}: {text}");
        if crash == "stack_overflow" {
            assert!(text.contains("overflowed its stack"), "the stderr tail is quoted: {text}");
        }
        // The dead instance says so; a new one (a new process) serves again.
        assert!(matches!(p.try_observe(&input), Err(HostError::Ended { .. })), "{crash}");
        let mut fresh = PluginPerception::new(&lib, &json!({}), &options(Duration::from_secs(20))).unwrap();
        fresh.try_reset(&support::episode()).unwrap();
        assert_eq!(fresh.try_observe(&input).unwrap().detections.len(), input.ideal.len(), "{crash}");
    }
}

#[test]
fn a_hang_kills_the_process_and_leaves_no_thread_behind() {
    let input = Scene::room(5).input(0, 0, 0.0);
    let lib = isolated(None);
    let opts = options(Duration::from_millis(300));
    // Warm up whatever the first process start allocates for good (the log, the clock).
    drop(PluginPerception::new(&lib, &json!({}), &opts).unwrap());
    let before = threads();
    for _ in 0..12 {
        let mut p = PluginPerception::new(&lib, &json!({ "observe_sleep_ms": 60_000 }), &opts).unwrap();
        p.try_reset(&support::episode()).unwrap();
        let started = Instant::now();
        let e = p.try_observe(&input).unwrap_err();
        assert!(started.elapsed() < Duration::from_secs(5), "cut off near the deadline: {:?}", started.elapsed());
        assert!(matches!(e, HostError::Killed { method: "observe", .. }), "{e}");
        assert!(is_timeout(&e.to_string()), "{e}");
    }
    // Each process's stderr reader ends with its process.
    let until = Instant::now() + Duration::from_secs(5);
    while threads() > before && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(threads() <= before, "threads grew from {before} to {}", threads());
}

#[test]
fn a_panic_and_bad_parameters_keep_their_meaning_across_the_process() {
    let lib = isolated(None);
    match PluginPerception::new(&lib, &json!({"panic_in": "create"}), &options(Duration::from_secs(20))) {
        Err(HostError::Panicked { plugin, method, message }) => {
            assert_eq!(
                (plugin.as_str(), method, message.as_str()),
                ("misbehaving", "create", "misbehaving: panic in create as asked")
            );
        }
        other => panic!("expected a panic, got {:?}", other.err()),
    }
    let e = PluginPerception::new(&lib, &json!({"colour": "red"}), &options(Duration::from_secs(20))).err().unwrap();
    let text = e.to_string();
    assert!(text.starts_with("plugin `misbehaving`: create: ") && text.contains("`colour`"), "{text}");
    assert!(!text.contains("plugin `misbehaving`: create: plugin `misbehaving`"), "named once: {text}");
    // A panic in a call leaves the process serving.
    let mut p =
        PluginPerception::new(&lib, &json!({"panic_in": "observe"}), &options(Duration::from_secs(20))).unwrap();
    let input = Scene::room(3).input(0, 0, 0.0);
    for _ in 0..2 {
        assert!(matches!(p.try_observe(&input), Err(HostError::Panicked { method: "observe", .. })));
    }
}

#[test]
fn a_command_plugin_file_on_the_search_path_is_found_by_name_and_runs() {
    let dir = support::temp_dir("command-plugin-file");
    let lib = support::cdylib("vlnbound_fixture_misbehaving");
    let file = dir.join("misbehaving.plugin.toml");
    let toml = format!("command = [{:?}, \"plugin-worker\", {:?}]\n", WORKER, lib.display().to_string());
    std::fs::write(&file, toml).unwrap();
    let found = SearchPath::from_dirs([dir.clone()]).find("misbehaving").unwrap();
    assert_eq!(found.transport(), "command (process protocol)");
    assert_eq!(found.path(), file);
    let mut p = PluginPerception::new(&found, &json!({}), &options(Duration::from_secs(20))).unwrap();
    let input = Scene::room(4).input(1, 0, 0.0);
    assert_eq!(p.try_observe(&input).unwrap().detections.len(), input.ideal.len());
    // The host checks a command's parameters against its manifest before starting it.
    let e = PluginPerception::new(&found, &json!({"observe_sleep_ms": "soon"}), &options(Duration::from_secs(20)))
        .err()
        .unwrap();
    assert!(e.to_string().contains("parameter `observe_sleep_ms`: expected a whole number"), "{e}");
    // A file whose name promises another plugin is refused, naming both.
    std::fs::rename(&file, dir.join("other.plugin.toml")).unwrap();
    let e = vlnbound_plugin_host::open(&dir.join("other.plugin.toml")).unwrap_err().to_string();
    assert!(e.contains("named for plugin `other`") && e.contains("`misbehaving`"), "{e}");
    std::fs::write(dir.join("broken.plugin.toml"), "command = \"python3\"\n").unwrap();
    let e = vlnbound_plugin_host::open(&dir.join("broken.plugin.toml")).unwrap_err().to_string();
    assert!(e.contains("broken.plugin.toml") && e.contains("command"), "{e}");
}
