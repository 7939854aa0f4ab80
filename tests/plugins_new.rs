//! `vlnbound plugins new` (issue 13, item 5, the Rust half): a scaffolded project of every kind,
//! written outside the repository, builds against the SDK alone, passes its own tests, and its
//! experiment file runs it through `vlnbound run`.

use std::path::Path;
use std::process::Command;

fn vlnbound() -> Command {
    Command::new(vlnbound_testkit::vlnbound_bin!())
}

/// Where the scaffolded projects build: one cached target directory, so their shared
/// dependencies (the SDK, core and what they use) compile once.
fn target_dir() -> std::path::PathBuf {
    let home = std::env::var_os("HOME").map_or_else(std::env::temp_dir, std::path::PathBuf::from);
    home.join(".cache/vlnbound/scaffold-target")
}

fn cargo(project: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO"))
        .args(args)
        .arg("--offline")
        .current_dir(project)
        .env("CARGO_TARGET_DIR", target_dir())
        .output()
        .unwrap();
    assert!(o.status.success(), "cargo {args:?} in {}:\n{}", project.display(), String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_scaffolded_plugin_of_every_kind_builds_passes_its_tests_and_runs_in_its_experiment() {
    let dir = vlnbound_testkit::TempDir::new("plugins-new", "kinds");
    for kind in ["perception", "planner", "navigator", "vocabulary"] {
        let name = format!("lab-{kind}");
        let project = dir.0.join(&name);
        let o = vlnbound().args(["plugins", "new", &name, "--kind", kind, "--out"]).arg(&project).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for f in ["Cargo.toml", "Cargo.lock", "src/lib.rs", "experiment.toml", "README.md"] {
            assert!(project.join(f).is_file(), "{kind}: {f} missing");
        }
        let manifest = std::fs::read_to_string(project.join("Cargo.toml")).unwrap();
        assert!(
            manifest.contains("vlnbound-plugin-sdk = { path = ") && !manifest.contains("vlnbound-core"),
            "{manifest}"
        );
        cargo(&project, &["test", "-q"]);
        cargo(&project, &["build", "-q"]);
        let out = dir.0.join(format!("run-{kind}"));
        let o = vlnbound()
            .args(["run"])
            .arg(project.join("experiment.toml"))
            .arg("--out")
            .arg(&out)
            .arg("-q")
            .env("VLNBOUND_PLUGIN_PATH", target_dir().join("debug"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{kind}: {}", String::from_utf8_lossy(&o.stderr));
        let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
        assert!(results.lines().count() >= 36, "{kind}: {} runs", results.lines().count());
        assert!(!results.contains("\"outcome\":\"failed\""), "{kind}: a failed episode");
    }
}

#[test]
fn bad_names_taken_directories_and_python_are_refused_with_a_reason() {
    let dir = vlnbound_testkit::TempDir::new("plugins-new", "refused");
    let refused = |args: &[&str], why: &str| {
        let o = vlnbound().args(["plugins", "new"]).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(why), "{args:?}: {err}");
    };
    refused(&["Bad_Name", "--kind", "planner", "--out", &dir.0.join("a").to_string_lossy()], "plugin name `Bad_Name`");
    std::fs::write(dir.0.join("taken.txt"), "x").unwrap();
    refused(&["ok-name", "--kind", "planner", "--out", &dir.0.to_string_lossy()], "is not empty");
    refused(
        &["ok-name", "--kind", "perception", "--lang", "python", "--out", &dir.0.join("b").to_string_lossy()],
        "out-of-process plugin protocol",
    );
}
