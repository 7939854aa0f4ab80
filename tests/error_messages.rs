//! Regression tests of issue 14, item 8: every cause is printed once, and a failed write says
//! "cannot write", never "cannot read".

use std::path::Path;
use std::process::Command;

use vlnbound_testkit::TempDir;

/// Runs `vlnbound args`, expecting failure; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "vlnbound {args:?} must fail:\n{err}");
    err
}

fn once(haystack: &str, needle: &str) {
    assert_eq!(haystack.matches(needle).count(), 1, "`{needle}` must appear exactly once in:\n{haystack}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn experiment(dir: &Path, params: &str) -> std::path::PathBuf {
    let exp = dir.join("exp.toml");
    std::fs::write(
        &exp,
        format!(
            "[experiment]\nname = \"msg\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\nsample = 2\n\
             [[arms]]\nname = \"m\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = {{ {params} }}\n"
        ),
    )
    .unwrap();
    exp
}

#[test]
fn a_missing_file_prints_its_os_error_once() {
    let dir = TempDir::new("messages", "missing");
    let missing = dir.0.join("no-such-preds.json");
    let err = fails(&["eval", "--preds", s(&missing), "--data", s(&dir.0)]);
    assert!(err.contains("no-such-preds.json") || err.contains(s(&dir.0)), "{err}");
    once(&err, "(os error 2)");
    let err = fails(&["report", s(&dir.0.join("no-such-run"))]);
    once(&err, "(os error 2)");
}

#[test]
fn an_empty_trajectory_is_reported_once() {
    let dir = TempDir::new("messages", "empty-trajectory");
    let world = dir.0.join("world");
    let o = Command::new(vlnbound_testkit::vlnbound_bin!())
        .args(["synth", "--seed", "4", "--houses", "2", "--paths-per-house", "2", "--unseen-every", "2", "--out"])
        .arg(&world)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let paths: serde_json::Value =
        serde_json::from_slice(&std::fs::read(world.join("r2r/R2R_val_unseen.json")).unwrap()).unwrap();
    let id = format!("{}_0", paths[0]["path_id"]);
    let preds = dir.0.join("preds.json");
    std::fs::write(&preds, serde_json::json!([{"instr_id": id, "trajectory": []}]).to_string()).unwrap();
    let err = fails(&["eval", "--split", "val_unseen", "--preds", s(&preds), "--data", s(&world)]);
    once(&err, "trajectory is empty");
    once(&err, &id);
}

#[test]
fn a_plugin_parameter_error_names_the_plugin_once() {
    let dir = TempDir::new("messages", "plugin-once");
    let exp = experiment(&dir.0, "retension = 0.5");
    let err = fails(&["run", s(&exp), "--out", s(&dir.0.join("run")), "-q"]);
    assert!(err.contains("retension"), "{err}");
    once(&err, "plugin `ideal-masking`");
}

#[test]
fn a_failed_write_says_cannot_write() {
    let dir = TempDir::new("messages", "cannot-write");
    let exp = experiment(&dir.0, "retention = 1.0");
    // A regular file where a directory must go: ENOTDIR whatever the user's rights (root too).
    let blocker = dir.0.join("a-file");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let err = fails(&["run", s(&exp), "--out", s(&blocker.join("run")), "-q"]);
    assert!(err.contains("cannot write") && !err.contains("cannot read"), "{err}");
    once(&err, "Not a directory");
    let run = dir.0.join("run");
    let o = Command::new(vlnbound_testkit::vlnbound_bin!())
        .args(["run", s(&exp), "--out", s(&run), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = fails(&["report", s(&run), "--out", s(&blocker.join("report"))]);
    assert!(err.contains("cannot write") && !err.contains("cannot read"), "{err}");
}

/// Issue 25: `--workers 0` was accepted on the command line while `workers = 0` in the file is
/// refused; one rule now, the same words, a usage error before anything runs.
#[test]
fn zero_workers_is_refused_on_the_command_line_as_in_the_file() {
    let d = TempDir::new("msg", "workers");
    let exp = experiment(&d.0, "retention = 1.0");
    let out_dir = d.0.join("out");
    let o = Command::new(vlnbound_testkit::vlnbound_bin!())
        .args(["run", s(&exp), "--workers", "0", "--out", s(&out_dir), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("expected at least 1 worker"), "{err}");
    assert!(!out_dir.exists(), "nothing may be written");
    let text = std::fs::read_to_string(&exp).unwrap().replace("[dataset]", "workers = 0\n[dataset]");
    std::fs::write(&exp, text).unwrap();
    once(&fails(&["config", "check", s(&exp)]), "expected at least 1 worker");
}
