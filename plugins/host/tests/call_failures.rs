//! Failures inside calls: each comes back as an error naming the plugin and the method, and a
//! run of several jobs goes on past a hanging plugin.

mod support;

use std::time::{Duration, Instant};

use serde_json::json;
use vlnbound_core::Perception;
use vlnbound_core::modules::ModuleErrorKind;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{ExecOptions, Executor, HostError, InstanceOptions, PluginLibrary, PluginPerception};

fn misbehaving() -> PluginLibrary {
    PluginLibrary::load(&support::cdylib("vlnbound_fixture_misbehaving")).unwrap()
}

fn instance(params: serde_json::Value) -> Result<PluginPerception, HostError> {
    PluginPerception::new(&misbehaving(), &params, &InstanceOptions::default())
}

#[test]
fn a_panic_in_each_entry_point_becomes_an_error_naming_plugin_and_method() {
    match instance(json!({"panic_in": "create"})).err().unwrap() {
        HostError::Panicked { plugin, method, message } => {
            assert_eq!((plugin.as_str(), method), ("misbehaving", "create"));
            assert_eq!(message, "misbehaving: panic in create as asked");
        }
        other => panic!("expected Panicked, got {other}"),
    }
    let mut p = instance(json!({"panic_in": "reset"})).unwrap();
    let e = p.try_reset(&support::episode()).unwrap_err();
    assert_eq!(e.to_string(), "plugin `misbehaving` panicked in reset: misbehaving: panic in reset as asked");
    let mut p = instance(json!({"panic_in": "observe"})).unwrap();
    p.try_reset(&support::episode()).unwrap();
    let input = Scene::room(5).input(0, 0, 0.0);
    // Through the core trait the error keeps the plugin and method in its message.
    let e = Perception::observe(&mut p, &input).unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::Failed);
    assert!(e.message.starts_with("plugin `misbehaving` panicked in observe"), "{}", e.message);
    // The instance survives its own panic: the next call is answered again.
    assert!(matches!(p.try_observe(&input), Err(HostError::Panicked { .. })));
}

#[test]
fn a_module_error_keeps_its_kind_across_the_boundary() {
    let e = instance(json!({"output": "echo", "colour": "red"})).err().unwrap();
    match &e {
        HostError::Module { plugin, method, error } => {
            assert_eq!(
                (plugin.as_str(), *method, error.kind),
                ("misbehaving", "create", ModuleErrorKind::BadParameters)
            );
            assert!(error.message.contains("unknown field `colour`"), "{}", error.message);
        }
        other => panic!("expected Module, got {other}"),
    }
    let mut p = instance(json!({"output": "error"})).unwrap();
    let e = Perception::observe(&mut p, &Scene::room(3).input(0, 0, 0.0)).unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::Failed);
    assert_eq!(e.message, "plugin `misbehaving`: observe: misbehaving: error as asked");
}

#[test]
fn malformed_response_bytes_are_an_error_naming_plugin_and_method() {
    let lib = PluginLibrary::load(&support::raw_abi_as("malformed", "vlnbound_fixture_raw_abi")).unwrap();
    assert_eq!(lib.name(), "raw-abi");
    assert_eq!(lib.hello().features, ["made-up-feature"], "unknown features are tolerated");
    let mut p = PluginPerception::new(&lib, &json!({}), &InstanceOptions::default()).unwrap();
    p.try_reset(&support::episode()).unwrap();
    match p.try_observe(&Scene::room(2).input(0, 0, 0.0)).unwrap_err() {
        HostError::Malformed { plugin, method, detail } => {
            assert_eq!((plugin.as_str(), method), ("raw-abi", "observe"));
            assert!(detail.contains("postcard"), "{detail}");
        }
        other => panic!("expected Malformed, got {other}"),
    }
}

#[test]
fn a_hanging_call_fails_its_job_and_the_run_goes_on() {
    let exec = Executor::new(ExecOptions { workers: 2, scan_interval: Duration::from_millis(2) }).unwrap();
    let options = InstanceOptions { call_timeout: Duration::from_millis(50), ..InstanceOptions::default() };
    let lib = misbehaving();
    // Five "episodes"; the third one's plugin hangs (sleeps far past the deadline).
    let jobs: Vec<_> = (0..5)
        .map(|i| {
            let (lib, options) = (lib.clone(), options.clone());
            move || -> Result<usize, HostError> {
                let sleep_ms = if i == 2 { 2_000 } else { 0 };
                let mut p = PluginPerception::new(&lib, &json!({"observe_sleep_ms": sleep_ms}), &options)?;
                p.try_reset(&support::episode())?;
                Ok(p.try_observe(&Scene::room(4).input(0, 0, 0.0))?.detections.len())
            }
        })
        .collect();
    let started = Instant::now();
    let results = exec.run_all(jobs);
    assert!(
        started.elapsed() < Duration::from_millis(1_500),
        "the run did not wait for the hang: {:?}",
        started.elapsed()
    );
    for (i, r) in results.iter().enumerate() {
        match (i, r) {
            (2, Err(HostError::Timeout { plugin, method, elapsed })) => {
                assert_eq!((plugin.as_str(), method.as_str()), ("misbehaving", "observe"));
                assert!(*elapsed >= Duration::from_millis(50), "{elapsed:?}");
            }
            (2, other) => panic!("episode 2 should time out, got {other:?}"),
            (_, Ok(Ok(n))) => assert_eq!(*n, 4),
            (_, other) => panic!("episode {i} should succeed, got {other:?}"),
        }
    }
    assert_eq!(exec.replaced_workers(), 1);
    // The replacement worker serves the next job.
    assert_eq!(exec.run(|| 5).unwrap(), 5);
}

#[test]
fn the_timeout_is_configurable_per_instance() {
    let exec = Executor::new(ExecOptions { workers: 1, scan_interval: Duration::from_millis(2) }).unwrap();
    let lib = misbehaving();
    // The same 100 ms call passes with a 5 s deadline.
    let r = exec.run(move || -> Result<usize, HostError> {
        let mut p = PluginPerception::new(
            &lib,
            &json!({"observe_sleep_ms": 100}),
            &InstanceOptions { call_timeout: Duration::from_secs(5), ..InstanceOptions::default() },
        )?;
        p.try_reset(&support::episode())?;
        Ok(p.try_observe(&Scene::room(3).input(0, 0, 0.0))?.detections.len())
    });
    assert_eq!(r.unwrap().unwrap(), 3);
    assert_eq!(exec.replaced_workers(), 0);
}

#[test]
fn invalid_detections_fail_the_call_naming_the_plugin_and_the_reason() {
    for (output, needle) in [
        ("nan", "non-finite"),
        ("outside", "from the camera (at most 50 m)"),
        ("foreign_id", "object id `not-in-scene` is not one of viewpoint"),
    ] {
        let mut p = instance(json!({ "output": output })).unwrap();
        p.try_reset(&support::episode()).unwrap();
        let input = Scene::room(5).input(0, 0, 0.0);
        let e = p.try_observe(&input).unwrap_err().to_string();
        assert!(e.contains("misbehaving") && e.contains("invalid output") && e.contains(needle), "{output}: {e}");
    }
    // The fixture's ordinary answer passes.
    let mut p = instance(json!({})).unwrap();
    p.try_reset(&support::episode()).unwrap();
    assert!(p.try_observe(&Scene::room(5).input(0, 0, 0.0)).is_ok());
}
