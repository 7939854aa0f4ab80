//! Regression tests of the hardening issue, named after the defect they pin down.

mod harness_common;

use std::process::Command;

use harness_common::{bin, run};

#[test]
fn resume_removes_stale_temporary_files() {
    let dir = vlnbound_testkit::TempDir::new("harness", "stale-tmp");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"stale\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\nsample = 4\n\
         [[arms]]\nname = \"m\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    run(&exp, &out);
    // What a kill between create and rename leaves (old and new temporary names).
    let stale = [out.join("preds/.m.seed0.json.tmp.4242"), out.join(".summary.json.tmp.4242.7")];
    for p in &stale {
        std::fs::write(p, b"half").unwrap();
    }
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q", "--resume"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for p in &stale {
        assert!(!p.exists(), "{} was left behind", p.display());
    }
    assert!(out.join("preds/m.seed0.json").is_file() && out.join("summary.json").is_file());
}
