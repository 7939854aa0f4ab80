//! Command plugins in the JSON encoding (the Python SDK's): `py-misbehaving`, the Python twin
//! of the `misbehaving` library, answers exactly as the library does (ids, labels, boxes to the
//! last bit), and a segfault, an abort, an exit, a runaway allocation or a hang in it fails
//! the call with what happened while the host goes on, as for an isolated library.

mod support;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use serde_json::json;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{CommandSpec, HostError, InstanceOptions, PluginLibrary, PluginPerception, is_timeout};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().and_then(Path::parent).expect("the repository")
}

/// The fixture as a command, the SDK found through `PYTHONPATH` (pure Python: any python3).
fn fixture() -> PluginLibrary {
    let script = repo().join("plugins/fixtures/python/misbehaving.py");
    let mut spec = CommandSpec::new(vec!["python3".into(), script.display().to_string()], &script).unwrap();
    let sdk = repo().join("plugins/sdk-python/src").display().to_string();
    spec.env = BTreeMap::from([("PYTHONPATH".to_string(), sdk)]);
    PluginLibrary::from_command(spec, None, Duration::from_secs(60)).unwrap()
}

fn options(timeout: Duration) -> InstanceOptions {
    InstanceOptions { call_timeout: timeout, ..InstanceOptions::default() }
}

#[test]
fn the_python_twin_answers_exactly_as_the_library() {
    let py = fixture();
    assert_eq!((py.name(), py.transport()), ("py-misbehaving", "command (process protocol)"));
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_fixture_misbehaving")).unwrap();
    let mut there = PluginPerception::new(&py, &json!({}), &options(Duration::from_secs(30))).unwrap();
    let mut here = PluginPerception::new(&lib, &json!({}), &InstanceOptions::default()).unwrap();
    there.try_reset(&support::episode()).unwrap();
    here.try_reset(&support::episode()).unwrap();
    let scene = Scene::room(12);
    // First visits, revisits (the SDK's slot cache), moved cameras.
    for (i, (vp, t)) in [(0, 0), (1, 1), (0, 2), (2, 3), (1, 4), (1, 5)].into_iter().enumerate() {
        let input = scene.input(vp, t, 0.3 * i as f64);
        let (a, b) = (there.try_observe(&input).unwrap(), here.try_observe(&input).unwrap());
        assert_eq!(a, b, "call {i}");
        assert!(!a.detections.is_empty());
    }
    let e = PluginPerception::new(&py, &json!({"panic_in": "create"}), &options(Duration::from_secs(30))).err();
    match e {
        Some(HostError::Panicked { method: "create", message, .. }) => {
            assert!(message.contains("RuntimeError: py-misbehaving: raise in create as asked"), "{message}")
        }
        other => panic!("expected a panic in create, got {other:?}"),
    }
    let mut failing =
        PluginPerception::new(&py, &json!({"output": "error"}), &options(Duration::from_secs(30))).unwrap();
    let e = failing.try_observe(&scene.input(0, 0, 0.0)).unwrap_err().to_string();
    assert_eq!(e, "plugin `py-misbehaving`: observe: py-misbehaving: error as asked");
}

#[test]
fn a_crash_exit_or_runaway_allocation_fails_the_call_and_a_new_process_serves() {
    let py = fixture();
    let input = Scene::room(5).input(0, 0, 0.0);
    let cases = [
        ("segfault", None, "was killed by signal 11 (SIGSEGV)"),
        ("abort", None, "was killed by signal 6 (SIGABRT)"),
        ("exit", None, "exited with status 3"),
    ];
    for (crash, limit, expected) in cases {
        let lib = py.isolated(vlnbound_plugin_host::Isolation::Process, limit);
        let params = json!({ "crash_in_observe": crash });
        let mut p = PluginPerception::new(&lib, &params, &options(Duration::from_secs(30))).unwrap();
        let e = p.try_observe(&input).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, HostError::Crashed { .. }), "{crash}: {text}");
        assert!(text.contains(expected) && text.contains("in observe"), "{crash}: {text}");
        assert!(text.contains(&format!("py-misbehaving: {crash} now, as asked")), "stderr is quoted: {text}");
        assert!(matches!(p.try_observe(&input), Err(HostError::Ended { .. })), "{crash}");
    }
    // Python turns an allocation beyond the limit into MemoryError: the call fails, the process lives.
    let limited = py.isolated(vlnbound_plugin_host::Isolation::Process, Some(512 << 20));
    let mut p =
        PluginPerception::new(&limited, &json!({"crash_in_observe": "alloc"}), &options(Duration::from_secs(60)))
            .unwrap();
    let e = p.try_observe(&input).unwrap_err().to_string();
    assert!(e.contains("panicked in observe") && e.contains("MemoryError"), "{e}");
    let mut fresh = PluginPerception::new(&limited, &json!({}), &options(Duration::from_secs(30))).unwrap();
    assert_eq!(fresh.try_observe(&input).unwrap().detections.len(), input.ideal.len());
}

#[test]
fn a_hanging_command_is_killed_at_its_deadline() {
    let py = fixture();
    let input = Scene::room(5).input(0, 0, 0.0);
    let mut p =
        PluginPerception::new(&py, &json!({"observe_sleep_ms": 60_000}), &options(Duration::from_millis(500))).unwrap();
    let started = Instant::now();
    let e = p.try_observe(&input).unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
    assert!(matches!(e, HostError::Killed { method: "observe", .. }) && is_timeout(&e.to_string()), "{e}");
    assert!(e.to_string().contains("the plugin process was killed"), "{e}");
}

/// A command that is `python3 -c SCRIPT`, with the SDK's framing at hand.
fn raw_command(script: &str) -> Result<PluginLibrary, HostError> {
    let here = repo().join("plugins/fixtures/python/misbehaving.py");
    let mut spec = CommandSpec::new(vec!["python3".into(), "-c".into(), script.into()], &here).unwrap();
    let sdk = repo().join("plugins/sdk-python/src").display().to_string();
    spec.env = BTreeMap::from([("PYTHONPATH".to_string(), sdk)]);
    PluginLibrary::from_command(spec, None, Duration::from_secs(2))
}

#[test]
fn another_protocol_version_or_garbage_on_stdout_is_refused_naming_the_command() {
    // Answers the hello with protocol 2.
    let v2 = "import json,struct,sys\n\
              i,o=sys.stdin.buffer,sys.stdout.buffer\n\
              h,p=struct.unpack('<II',i.read(8)); i.read(h+p)\n\
              b=json.dumps({'type':'hello','protocol':2,'encoding':'json'}).encode()\n\
              o.write(struct.pack('<II',len(b),0)+b); o.flush(); i.read()";
    let e = raw_command(v2).unwrap_err().to_string();
    assert!(e.contains("python3 -c") && e.contains("protocol version 2, this host speaks 1"), "{e}");
    // Prints text where frames belong.
    let chatty = "import sys\nprint('hello, world: loading the model ' * 8)\nsys.stdout.flush()\nsys.stdin.read()";
    let e = raw_command(chatty).unwrap_err().to_string();
    assert!(e.contains("protocol error") || e.contains("not a plugin message"), "{e}");
    // Issue 25: said to be text, and shown, not "a header of 1969382756 bytes".
    assert!(e.contains("printed to stdout") && e.contains("hello, w"), "{e}");
    // Never answers: cut off at the deadline.
    let started = Instant::now();
    let e = raw_command("import time\ntime.sleep(60)").unwrap_err();
    assert!(matches!(e, HostError::Killed { method: "hello", .. }), "{e}");
    assert!(started.elapsed() < Duration::from_secs(10));
    // A program that does not exist.
    let mut spec = CommandSpec::new(vec!["./no-such-plugin".into()], &repo().join("x.toml")).unwrap();
    spec.env.clear();
    let e = PluginLibrary::from_command(spec, None, Duration::from_secs(5)).unwrap_err().to_string();
    assert!(e.contains("no-such-plugin`: cannot start it: No such file"), "{e}");
}
