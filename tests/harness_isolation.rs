//! `isolation = "process"` in an experiment: a library that segfaults fails its own episodes
//! (each with the plugin's name and the signal) while the run and the other arms go on, and an
//! isolated library gives byte-identical results to the same library in process.

mod harness_common;

use std::process::Command;

use harness_common::{bin, results, run_with_failed_arms};

fn metrics_of(lines: &[serde_json::Value], arm: &str) -> Vec<String> {
    lines
        .iter()
        .filter(|r| r["arm"] == arm)
        .map(|r| {
            let mut r = r.clone();
            r.as_object_mut().unwrap().remove("arm");
            r.to_string()
        })
        .collect()
}

#[test]
fn a_segfaulting_isolated_plugin_fails_its_episodes_and_the_run_goes_on() {
    let dir = vlnbound_testkit::TempDir::new("harness", "isolation");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"isolation\"\nmax_consecutive_failures = 0\nworkers = 2\n\
         [dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\nsample = 4\n\
         [[arms]]\nname = \"echo\"\n[[arms.perception]]\nplugin = \"misbehaving\"\n\
         [[arms]]\nname = \"isolated-echo\"\n[[arms.perception]]\nplugin = \"misbehaving\"\nisolation = \"process\"\n\
         [[arms]]\nname = \"segfaults\"\n[[arms.perception]]\nplugin = \"misbehaving\"\nisolation = \"process\"\n\
         memory_limit_mb = 1024\nparams = { crash_in_observe = \"segfault\" }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    run_with_failed_arms(&exp, &out, &["segfaults"]);
    let lines = results(&out);
    assert_eq!(lines.len(), 12);
    for r in lines.iter().filter(|r| r["arm"] == "segfaults") {
        let failure = r["failure"].as_str().unwrap();
        let signal = "plugin `misbehaving`: the plugin process was killed by signal 11 (SIGSEGV)";
        assert!(failure.contains(signal) && failure.contains("1024 MiB) in observe"), "{failure}");
    }
    assert!(lines.iter().filter(|r| r["arm"] != "segfaults").all(|r| r["outcome"] != "failed"));
    assert_eq!(metrics_of(&lines, "isolated-echo"), metrics_of(&lines, "echo"), "the same results in a process");
}

#[test]
fn placement_keys_are_checked_with_their_place_in_the_file() {
    let dir = vlnbound_testkit::TempDir::new("harness", "isolation-config");
    let cases = [
        ("isolation = \"threads\"", "arms[0].perception[0].isolation", "expected `in-process` or `process`"),
        ("memory_limit_mb = 512", "arms[0].perception[0].memory_limit_mb", "add `isolation = \"process\"`"),
        ("isolation = \"process\"\nmemory_limit_mb = 8", "arms[0].perception[0].memory_limit_mb", "at least 64"),
        ("command = []", "arms[0].perception[0].command", "must name a program"),
    ];
    for (i, (keys, key_path, message)) in cases.into_iter().enumerate() {
        let exp = dir.0.join(format!("exp{i}.toml"));
        let plugin = if keys.starts_with("command") { "" } else { "plugin = \"misbehaving\"\n" };
        std::fs::write(
            &exp,
            format!(
                "[experiment]\nname = \"c\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\n\
                 [[arms]]\nname = \"a\"\n[[arms.perception]]\n{plugin}{keys}\n"
            ),
        )
        .unwrap();
        let o = Command::new(bin()).args(["config", "check", &exp.to_string_lossy()]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{keys}: accepted");
        assert!(
            err.contains(&format!("exp{i}.toml:")) && err.contains(key_path) && err.contains(message),
            "{keys}: {err}"
        );
    }
}
