//! `vlnbound plugins new` (issue 13, item 5): a scaffolded project of every kind, in Rust and in
//! Python, written outside the repository, builds against the SDK alone (Rust) or runs with the
//! SDK pip-installed into a virtual environment (Python), passes its own tests, and its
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

/// `vlnbound run` on a scaffolded project's experiment (with one variable of the environment
/// set), which must run every episode without a failure.
fn run_experiment(project: &Path, out: &Path, (var, value): (&str, std::ffi::OsString)) {
    let o = vlnbound()
        .args(["run"])
        .arg(project.join("experiment.toml"))
        .arg("--out")
        .arg(out)
        .arg("-q")
        .env(var, value)
        .output()
        .unwrap();
    let name = project.display();
    assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert!(results.lines().count() >= 36, "{name}: {} runs", results.lines().count());
    assert!(!results.contains("\"outcome\":\"failed\""), "{name}: a failed episode");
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
        run_experiment(
            &project,
            &dir.0.join(format!("run-{kind}")),
            ("VLNBOUND_PLUGIN_PATH", target_dir().join("debug").into()),
        );
    }
}

/// A fresh virtual environment (a lab's own) with the Python SDK pip-installed into it from its
/// path, offline. The project's Python does the install: its pinned setuptools builds the wheel
/// (a new venv's bundled one cannot without the `wheel` package).
fn venv_with_sdk(dir: &Path, python: &Path) -> std::path::PathBuf {
    let venv = dir.join("venv");
    let o = Command::new(python).args(["-m", "venv", "--without-pip"]).arg(&venv).output().unwrap();
    assert!(o.status.success(), "venv: {}", String::from_utf8_lossy(&o.stderr));
    let py = venv.join("bin/python");
    let o =
        Command::new(&py).args(["-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).output().unwrap();
    let site = String::from_utf8_lossy(&o.stdout).trim().to_string();
    let sdk = Path::new(env!("CARGO_MANIFEST_DIR")).join("plugins/sdk-python");
    let o = Command::new(python)
        .args(["-m", "pip", "install", "--quiet", "--no-index", "--no-build-isolation", "--no-deps", "--target", &site])
        .arg(&sdk)
        .output()
        .unwrap();
    assert!(o.status.success(), "pip install {}: {}", sdk.display(), String::from_utf8_lossy(&o.stderr));
    py
}

#[test]
fn a_scaffolded_python_plugin_of_every_kind_installs_passes_its_tests_and_runs_in_its_experiment() {
    let Some(python) = vlnbound_testkit::python("the Python scaffold") else { return };
    let dir = vlnbound_testkit::TempDir::new("plugins-new", "python");
    let py = venv_with_sdk(&dir.0, &python);
    // The installed SDK is the one imported, not the checkout's fallback.
    let o = Command::new(&py).args(["-c", "import vlnbound_plugin; print(vlnbound_plugin.__file__)"]).output().unwrap();
    let at = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(at.starts_with(&dir.0.join("venv").to_string_lossy().into_owned()), "imported from {at}");
    // `python3` in the experiments is the venv's.
    let path = std::env::join_paths(
        std::iter::once(dir.0.join("venv/bin"))
            .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .unwrap();
    for kind in ["perception", "planner", "navigator", "vocabulary"] {
        let name = format!("py-lab-{kind}");
        let project = dir.0.join(&name);
        let o = vlnbound()
            .args(["plugins", "new", &name, "--kind", kind, "--lang", "python", "--out"])
            .arg(&project)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for f in ["plugin.py", "test_plugin.py", "experiment.toml", "README.md", &format!("{name}.plugin.toml")] {
            assert!(project.join(f).is_file(), "{kind}: {f} missing");
        }
        let o = Command::new(&py).args(["-m", "unittest", "-q"]).current_dir(&project).output().unwrap();
        assert!(o.status.success(), "{kind}: its own tests: {}", String::from_utf8_lossy(&o.stderr));
        run_experiment(&project, &dir.0.join(format!("run-{kind}")), ("PATH", path.clone()));
        if kind == "perception" {
            // Found by name through its plugin file, and conformant.
            let o = vlnbound()
                .args(["plugins", "check", &name, "--plugin-dir"])
                .arg(&project)
                .env("PATH", &path)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "conformance: {}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
}

#[test]
fn bad_names_and_taken_directories_are_refused_with_a_reason() {
    let dir = vlnbound_testkit::TempDir::new("plugins-new", "refused");
    let refused = |args: &[&str], why: &str| {
        let o = vlnbound().args(["plugins", "new"]).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(why), "{args:?}: {err}");
    };
    refused(&["Bad_Name", "--kind", "planner", "--out", &dir.0.join("a").to_string_lossy()], "plugin name `Bad_Name`");
    std::fs::write(dir.0.join("taken.txt"), "x").unwrap();
    refused(&["ok-name", "--kind", "planner", "--out", &dir.0.to_string_lossy()], "is not empty");
    refused(&["ok-name", "--kind", "planner", "--lang", "python", "--out", &dir.0.to_string_lossy()], "is not empty");
    refused(&["ok-name", "--kind", "planner", "--lang", "perl"], "invalid value 'perl'");
}
