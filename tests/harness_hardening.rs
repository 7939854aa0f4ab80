//! Regression tests of the hardening issue, named after the defect they pin down.

mod harness_common;

use std::process::Command;

use harness_common::{bin, results, run};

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

fn small_experiment(dir: &std::path::Path, name: &str, sample: usize) -> std::path::PathBuf {
    let exp = dir.join(format!("{name}.toml"));
    std::fs::write(
        &exp,
        format!(
            "[experiment]\nname = \"{name}\"\nseeds = [0, 1]\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 3\n\
             sample = {sample}\n[[arms]]\nname = \"m\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\n\
             sweep = {{ retention = [0.0, 0.5, 1.0] }}\n"
        ),
    )
    .unwrap();
    exp
}

fn start_run(exp: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> std::process::Child {
    Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q", "--workers", "1"])
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_run_refuses_a_directory_another_process_holds() {
    let dir = vlnbound_testkit::TempDir::new("harness", "locked-dir");
    let exp = small_experiment(&dir.0, "locked", 2);
    let out = dir.0.join("run");
    std::fs::create_dir_all(&out).unwrap();
    let held = vlnbound_io::DirLock::try_acquire(&out, "a test holding the lock").unwrap();
    for extra in [&[][..], &["--resume"][..]] {
        let o = start_run(&exp, &out, extra).wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "a second writer must be refused");
        assert!(err.contains("in use by another vlnbound process") && err.contains("a test holding the lock"), "{err}");
        assert!(!out.join("results.partial.jsonl").exists(), "nothing may be written while refused");
    }
    drop(held);
    run(&exp, &out);
}

#[test]
fn two_runs_started_together_on_one_directory_leave_one_writer_and_a_resumable_journal() {
    let dir = vlnbound_testkit::TempDir::new("harness", "two-runs");
    let exp = small_experiment(&dir.0, "twice", 12);
    let out = dir.0.join("run");
    let (a, b) = (start_run(&exp, &out, &[]), start_run(&exp, &out, &[]));
    let outputs = [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()];
    let ok = outputs.iter().filter(|o| o.status.success()).count();
    assert_eq!(ok, 1, "exactly one run may write the directory");
    let refused = outputs.iter().find(|o| !o.status.success()).unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    // Which refusal depends on timing: held by the other run, or already finished by it.
    assert!(err.contains("in use by another vlnbound process") || err.contains("already holds results"), "{err}");
    let lines = results(&out);
    assert_eq!(lines.len(), 12 * 3 * 2, "one line per episode run, none interleaved or doubled");
    let o = start_run(&exp, &out, &["--resume"]).wait_with_output().unwrap();
    assert!(o.status.success(), "resume after the race: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn run_refuses_a_reference_path_through_an_isolated_viewpoint_before_running() {
    let dir = vlnbound_testkit::TempDir::new("harness", "isolated-path");
    let world = dir.0.join("world");
    let o = Command::new(bin())
        .args(["synth", "--seed", "11", "--houses", "2", "--paths-per-house", "3", "--unseen-every", "2"])
        .args(["--out", &world.to_string_lossy()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        format!(
            "[experiment]\nname = \"isolated\"\n[dataset]\nkind = \"r2r\"\nsplit = \"val_unseen\"\ndata = \"{}\"\n\
             [[arms]]\nname = \"m\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = {{ retention = 1.0 }}\n",
            world.display()
        ),
    )
    .unwrap();
    // Intact, the run's summary reads back through its own `report`.
    let intact = dir.0.join("intact");
    run(&exp, &intact);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(intact.join("summary.json")).unwrap()).unwrap();
    assert_no_null_metric(&summary, "summary");
    let o = Command::new(bin()).args(["report", &intact.to_string_lossy()]).output().unwrap();
    assert!(o.status.success(), "report of run's own summary: {}", String::from_utf8_lossy(&o.stderr));

    // Cut every edge of the second viewpoint of the first val_unseen path.
    let split = world.join("r2r/R2R_val_unseen.json");
    let paths: serde_json::Value = serde_json::from_slice(&std::fs::read(&split).unwrap()).unwrap();
    let (scan, vp) = (paths[0]["scan"].as_str().unwrap(), paths[0]["path"][1].as_str().unwrap());
    let conn = world.join(format!("mp3d/connectivity/{scan}_connectivity.json"));
    let mut nodes: Vec<serde_json::Value> = serde_json::from_slice(&std::fs::read(&conn).unwrap()).unwrap();
    let k = nodes.iter().position(|n| n["image_id"] == vp).unwrap();
    for (i, n) in nodes.iter_mut().enumerate() {
        let row = n["unobstructed"].as_array_mut().unwrap();
        if i == k {
            row.iter_mut().for_each(|u| *u = serde_json::Value::Bool(false));
        } else {
            row[k] = serde_json::Value::Bool(false);
        }
    }
    std::fs::write(&conn, serde_json::to_vec(&nodes).unwrap()).unwrap();
    let out = dir.0.join("run");
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a path through an isolated viewpoint must be refused");
    let id = format!("instr_id {}_0", paths[0]["path_id"]);
    assert!(err.contains("R2R_val_unseen.json") && err.contains(&id) && err.contains("no edge"), "{err}");
    assert!(err.contains(vp), "the message names the viewpoint: {err}");
    assert!(!out.join("results.partial.jsonl").exists(), "refused before the run directory holds results");
}

/// Metric keys of `summary.json` (and the fields of an interval): never null, wherever they
/// appear (a NaN written by serde_json becomes null, which `report` then cannot read).
const METRICS: [&str; 14] =
    ["sr", "osr", "spl", "ne", "tl", "ndtw", "sdtw", "cls", "s_obj", "s_edge", "s_match", "value", "lo", "hi"];

fn assert_no_null_metric(v: &serde_json::Value, at: &str) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                assert!(!(x.is_null() && METRICS.contains(&k.as_str())), "{at}.{k} is null");
                assert_no_null_metric(x, &format!("{at}.{k}"));
            }
        }
        serde_json::Value::Array(a) => {
            a.iter().enumerate().for_each(|(i, x)| assert_no_null_metric(x, &format!("{at}[{i}]")))
        }
        _ => {}
    }
}

#[test]
fn an_arm_whose_every_episode_failed_exits_3_after_writing_its_outputs() {
    let dir = vlnbound_testkit::TempDir::new("harness", "failed-arm");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"failed-arm\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\nsample = 3\n\
         [[arms]]\nname = \"fine\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n\
         [[arms]]\nname = \"broken\"\n[[arms.perception]]\nplugin = \"misbehaving\"\nparams = { panic_in = \"observe\" }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(vlnbound::exit::ARMS_FAILED.into()), "{err}");
    assert!(err.contains("arm `broken`: 3 of 3 episode runs failed; first: ") && !err.contains("arm `fine`"), "{err}");
    // Nothing computed is lost: every output is there, and the report reads it.
    assert!(out.join("summary.json").is_file() && out.join("preds/fine.seed0.json").is_file());
    assert_eq!(results(&out).len(), 6);
    // A share of 1 tolerates it: the same run, resumed, exits 0.
    let o = Command::new(bin())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q", "--resume"])
        .args(["--max-failed-share", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(bin()).args(["run", &exp.to_string_lossy(), "--max-failed-share", "1.5"]).output().unwrap();
    assert_eq!(o.status.code(), Some(vlnbound::exit::USAGE.into()), "a share beyond 1 is a usage error");
}

#[test]
fn a_circuit_breaker_stops_an_arm_after_consecutive_failures_and_resume_runs_what_it_skipped() {
    let dir = vlnbound_testkit::TempDir::new("harness", "breaker");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"breaker\"\nmax_consecutive_failures = 3\ncall_timeout_s = 0.2\n[dataset]\nkind = \"synthetic\"\nseed = 5\n\
         houses = 3\nsample = 12\n\
         [[arms]]\nname = \"fine\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n\
         [[arms]]\nname = \"broken\"\n[[arms.perception]]\nplugin = \"misbehaving\"\nparams = { observe_sleep_ms = 3000 }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    let run_once = |extra: &[&str]| {
        let o = start_run(&exp, &out, extra).wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(vlnbound::exit::ARM_STOPPED.into()), "{err}");
        assert!(err.contains("arm `broken` stopped after 3 failed episode runs in a row"), "{err}");
        let lines = results(&out);
        assert_eq!(lines.len(), 24, "every episode run has a record, run or not");
        let broken: Vec<&serde_json::Value> = lines.iter().filter(|r| r["arm"] == "broken").collect();
        let not_run = broken.iter().filter(|r| r["failure"].as_str().unwrap().starts_with("not run: ")).count();
        assert!(broken.iter().all(|r| r["outcome"] == "failed"));
        assert!(lines.iter().filter(|r| r["arm"] == "fine").all(|r| r["outcome"] != "failed"), "the other arm runs on");
        (broken.len() - not_run, not_run)
    };
    // A hanging plugin (each call cut off after 0.2 s): the breaker trips on the third timeout.
    let (ran, skipped) = run_once(&[]);
    assert_eq!((ran, skipped), (3, 9));
    // Resume runs the skipped ones (which hang again, and trip the breaker again).
    assert_eq!(run_once(&["--resume"]), (6, 6));
}

/// Issue 25: a run refused an output directory that held results only after loading the world
/// and rendering every sensor turn (17.7 s); it is refused before anything is loaded now.
#[test]
fn a_directory_with_results_is_refused_before_the_turns_are_rendered() {
    let d = vlnbound_testkit::TempDir::new("hardening", "early-refusal");
    let out = d.0.join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("results.jsonl"), "{}\n").unwrap();
    // Sensor-visible ideal sets render every viewpoint of 40 houses while loading.
    let config = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/quickstart_sensor_visible.toml");
    let started = std::time::Instant::now();
    let o = Command::new(bin())
        .args(["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("already holds results"), "{err}");
    assert!(started.elapsed() < std::time::Duration::from_secs(3), "refused after {:?}", started.elapsed());
    assert_eq!(std::fs::read_to_string(out.join("results.jsonl")).unwrap(), "{}\n", "the results were touched");
    assert!(!out.join("run.json").exists(), "nothing may be written");
}
