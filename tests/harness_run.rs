//! `vlnbound run` end to end on the synthetic world: determinism, kill -9 and resume, shards
//! and merge, failing plugins, bad plugin parameters. Needs the cdylibs: `cargo build --workspace`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> PathBuf {
    vlnbound_testkit::vlnbound_bin!()
}

fn require_plugins() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in ["libvlnbound_ideal_masking.so", "libvlnbound_ideal_drift.so", "libvlnbound_fixture_misbehaving.so"] {
        assert!(
            dir.join(lib).exists(),
            "{} missing in {}: run `cargo build --workspace` before the tests",
            lib,
            dir.display()
        );
    }
}

fn scratch(name: &str) -> PathBuf {
    vlnbound_testkit::scratch_dir("harness", name)
}

/// The test experiment: two replicate worlds (so determinism, resume and shards are checked with
/// `world_seeds`, issue 22), a masking and a drift sweep, and `extra_arms`.
fn experiment(dir: &Path, extra_arms: &str) -> PathBuf {
    let text = format!(
        r#"
[experiment]
name = "harness-test"
seeds = [0, 1]
[dataset]
kind = "synthetic"
world_seeds = [11, 12]
houses = 6
split = "train"
sample = 40
[vocabulary]
kind = "normalizing"
[[arms]]
name = "mask"
[[arms.perception]]
plugin = "ideal-masking"
sweep = {{ retention = [0.0, 0.5, 1.0] }}
[[arms]]
name = "drift"
[[arms.perception]]
plugin = "ideal-drift"
sweep = {{ target_iou = [0.2, 0.8] }}
{extra_arms}
"#
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> std::process::Output {
    let out = Command::new(bin()).args(args).output().unwrap();
    assert!(out.status.success(), "vlnbound {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    out
}

/// `vlnbound run` whose arms `failed` fail every episode: exit code 3 (`vlnbound::exit`), every
/// output written, and the message names each failed arm.
fn run_with_failed_arms(args: &[&str], failed: &[&str]) -> std::process::Output {
    let out = Command::new(bin()).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(vlnbound::exit::ARMS_FAILED.into()), "vlnbound {args:?}:\n{err}");
    assert!(err.contains(&format!("{} arm(s) failed", failed.len())), "{err}");
    for arm in failed {
        assert!(err.contains(&format!("arm `{arm}`: ")), "{arm} is not named: {err}");
    }
    out
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The pid of a process that has exited (its temporaries are stale).
fn dead_pid() -> u32 {
    let mut child = Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

/// Asserts two files are byte-identical, showing the first differing line otherwise.
fn same_file(a: &Path, b: &Path) {
    let (x, y) = (read(a), read(b));
    if x != y {
        let (xs, ys) = (String::from_utf8_lossy(&x), String::from_utf8_lossy(&y));
        let (n, (l, r)) =
            xs.lines().zip(ys.lines()).enumerate().find(|(_, (l, r))| l != r).unwrap_or((0, ("<length>", "<length>")));
        panic!("{} and {} differ at line {}:\n{l}\n{r}", a.display(), b.display(), n + 1);
    }
}

#[test]
fn same_config_and_seed_give_byte_identical_results() {
    require_plugins();
    let d = scratch("determinism");
    let exp = experiment(&d, "");
    let (a, b) = (d.join("a"), d.join("b"));
    run(&["run", exp.to_str().unwrap(), "--out", a.to_str().unwrap(), "-q", "--workers", "2"]);
    run(&["run", exp.to_str().unwrap(), "--out", b.to_str().unwrap(), "-q", "--workers", "1"]);
    let lines = String::from_utf8(read(&a.join("results.jsonl"))).unwrap().lines().count();
    assert_eq!(lines, 40 * 5 * 2, "40 episodes x 5 arms x 2 seeds");
    let text = String::from_utf8(read(&a.join("results.jsonl"))).unwrap();
    assert!(
        !text.contains("\"outcome\":\"failed\""),
        "no episode may fail: {}",
        text.lines().find(|l| l.contains("\"failed\"")).unwrap_or("")
    );
    let summary: serde_json::Value = serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    let sr = |name: &str| {
        summary["arms"].as_array().unwrap().iter().find(|x| x["name"] == name).unwrap()["sr"]["value"].as_f64().unwrap()
    };
    let s_match = |name: &str| {
        summary["arms"].as_array().unwrap().iter().find(|x| x["name"] == name).unwrap()["s_match"].as_f64().unwrap()
    };
    // Masking shows in the graph scores, drift does not; the oracle-free sweep still navigates.
    assert_eq!(s_match("mask[retention=1.0]"), 1.0);
    assert!(
        s_match("mask[retention=0.5]") < 0.9 && s_match("mask[retention=0.0]") < 0.1,
        "{}",
        s_match("mask[retention=0.5]")
    );
    assert_eq!(s_match("drift[target_iou=0.2]"), 1.0);
    assert!(sr("mask[retention=1.0]") > 0.0);
    same_file(&a.join("results.jsonl"), &b.join("results.jsonl"));
    same_file(&a.join("summary.json"), &b.join("summary.json"));
    same_file(&a.join("preds/mask_retention_0.5_.seed1.json"), &b.join("preds/mask_retention_0.5_.seed1.json"));
    // A second run into the same directory refuses to overwrite it.
    let out =
        Command::new(bin()).args(["run", exp.to_str().unwrap(), "--out", a.to_str().unwrap(), "-q"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
}

#[test]
fn killed_run_resumes_to_identical_results() {
    require_plugins();
    let d = scratch("resume");
    let exp = experiment(&d, "");
    let full = d.join("full");
    run(&["run", exp.to_str().unwrap(), "--out", full.to_str().unwrap(), "-q"]);
    let killed = d.join("killed");
    let mut resumed_at_least_once = false;
    // Kill it at a few different moments; resume after each.
    for wait_lines in [30usize, 150, 300] {
        let resume = killed.join("run.json").exists();
        let mut args = vec!["run", exp.to_str().unwrap(), "--out", killed.to_str().unwrap(), "-q", "--workers", "1"];
        if resume {
            args.push("--resume");
        }
        let mut child = Command::new(bin()).args(&args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        let journal = killed.join("results.partial.jsonl");
        let t0 = Instant::now();
        loop {
            let n = std::fs::read(&journal).map(|b| b.iter().filter(|&&c| c == b'\n').count()).unwrap_or(0);
            if n >= wait_lines || t0.elapsed() > Duration::from_secs(60) || child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        resumed_at_least_once |= resume;
    }
    assert!(resumed_at_least_once);
    run(&["run", exp.to_str().unwrap(), "--out", killed.to_str().unwrap(), "-q", "--resume"]);
    same_file(&full.join("results.jsonl"), &killed.join("results.jsonl"));
    same_file(&full.join("summary.json"), &killed.join("summary.json"));
}

#[test]
fn shards_merge_to_the_unsharded_run() {
    require_plugins();
    let d = scratch("shards");
    let exp = experiment(&d, "");
    let full = d.join("full");
    run(&["run", exp.to_str().unwrap(), "--out", full.to_str().unwrap(), "-q"]);
    let mut dirs = Vec::new();
    for i in 0..3 {
        let s = d.join(format!("s{i}"));
        run(&["run", exp.to_str().unwrap(), "--shard", &format!("{i}/3"), "--out", s.to_str().unwrap(), "-q"]);
        dirs.push(s);
    }
    let merged = d.join("merged");
    // A missing shard is refused.
    let out = Command::new(bin())
        .args(["merge", dirs[0].to_str().unwrap(), dirs[1].to_str().unwrap(), "--out", merged.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("missing shard(s) 2/3"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Issue 25: the temporaries a killed merge left are cleaned by the next one.
    std::fs::create_dir_all(&merged).unwrap();
    let stale = merged.join(format!(".run.json.tmp.{}.0", dead_pid()));
    std::fs::write(&stale, b"half").unwrap();
    let mut args = vec!["merge".to_string()];
    args.extend(dirs.iter().map(|p| p.to_string_lossy().into_owned()));
    args.extend(["--out".into(), merged.to_string_lossy().into_owned()]);
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    same_file(&full.join("results.jsonl"), &merged.join("results.jsonl"));
    same_file(&full.join("summary.json"), &merged.join("summary.json"));
    assert!(!stale.exists(), "the killed merge's temporary is still there");
    merge_into_one_of_its_shards_is_refused(&dirs);
}

/// Issue 25: `merge A B --out A` replaced A's journal while reading it. The output may not be
/// one of the inputs, however it is spelled, and the shard is left as it was.
fn merge_into_one_of_its_shards_is_refused(dirs: &[PathBuf]) {
    let before = read(&dirs[0].join("results.jsonl"));
    let spelled = dirs[0].join(".");
    let mut args = vec!["merge".to_string()];
    args.extend(dirs.iter().map(|p| p.to_string_lossy().into_owned()));
    args.extend(["--out".into(), spelled.to_string_lossy().into_owned()]);
    let out = Command::new(bin()).args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("is one of the shards being merged"), "{err}");
    assert_eq!(read(&dirs[0].join("results.jsonl")), before, "the shard's journal was touched");
}

#[test]
fn failing_plugins_fail_their_episodes_and_the_run_goes_on() {
    require_plugins();
    let d = scratch("failing");
    let arms = r#"
[[arms]]
name = "panics"
[[arms.perception]]
plugin = "misbehaving"
params = { panic_in = "observe" }
[[arms]]
name = "hangs"
[[arms.perception]]
plugin = "misbehaving"
params = { observe_sleep_ms = 600000 }
"#;
    let exp = experiment(&d, arms);
    let text = std::fs::read_to_string(&exp)
        .unwrap()
        .replace("sample = 40", "sample = 3")
        .replace("seeds = [0, 1]", "seeds = [0]\ncall_timeout_s = 2.0\nmax_consecutive_failures = 0");
    std::fs::write(&exp, text).unwrap();
    let out_dir = d.join("out");
    let t0 = Instant::now();
    let out = run_with_failed_arms(
        &["run", exp.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "-q", "--workers", "2"],
        &["panics", "hangs"],
    );
    assert!(t0.elapsed() < Duration::from_secs(60), "the hanging plugin must be cut off by the timeout");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("arm `hangs`: a plugin call timed out (deadline 2.0 s"), "the timeout is announced: {err}");
    let results = String::from_utf8(read(&out_dir.join("results.jsonl"))).unwrap();
    let recs: Vec<serde_json::Value> = results.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(recs.len(), 3 * 7);
    for r in &recs {
        let arm = r["arm"].as_str().unwrap();
        let failure = r["failure"].as_str().unwrap_or("");
        match arm {
            "panics" => {
                assert_eq!(r["outcome"], "failed");
                assert!(failure.contains("misbehaving") && failure.contains("panic"), "{failure}");
            }
            "hangs" => {
                assert_eq!(r["outcome"], "failed");
                assert!(failure.contains("misbehaving") && failure.contains("timed out"), "{failure}");
            }
            _ => assert_ne!(r["outcome"], "failed", "{arm}: {failure}"),
        }
        // Even failed episodes are valid submissions: they start at the episode's start.
        assert!(!r["trajectory"].as_array().unwrap().is_empty());
    }
    let summary: serde_json::Value = serde_json::from_slice(&read(&out_dir.join("summary.json"))).unwrap();
    let hangs = summary["arms"].as_array().unwrap().iter().find(|a| a["name"] == "hangs").unwrap();
    assert_eq!(hangs["failed"], 3);
}

#[test]
fn bad_plugin_parameters_name_file_position_plugin_and_key() {
    require_plugins();
    let d = scratch("badparams");
    let arms = r#"
[[arms]]
name = "typo"
[[arms.perception]]
plugin = "ideal-masking"
params = { retension = 0.5 }
"#;
    let exp = experiment(&d, arms);
    let out_dir = d.join("out");
    let out = Command::new(bin())
        .args(["run", exp.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let line = std::fs::read_to_string(&exp).unwrap().lines().position(|l| l.contains("retension")).unwrap() + 1;
    assert!(err.contains(&format!("exp.toml:{line}:")), "{err}");
    assert!(
        err.contains("arms[2].perception[0].params") && err.contains("ideal-masking") && err.contains("retension"),
        "{err}"
    );
    assert!(!out_dir.exists(), "nothing may be written before the parameters are checked");
}

#[test]
fn quickstart_runs_and_its_report_has_every_figure_and_table() {
    require_plugins();
    let d = scratch("quickstart");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = d.join("run");
    run(&["run", root.join("configs/quickstart.toml").to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    let report = d.join("report");
    // Issue 25: the temporaries a killed report left are cleaned by the next one.
    std::fs::create_dir_all(&report).unwrap();
    let stale = [format!(".README.md.tmp.{}.0", dead_pid()), format!(".fig_a_sr_vs_retention.tmp-{}.png", dead_pid())];
    for f in &stale {
        std::fs::write(report.join(f), b"half").unwrap();
    }
    run(&["report", out.to_str().unwrap(), "--out", report.to_str().unwrap()]);
    for fig in ["fig_a_sr_vs_retention", "fig_b_smatch_vs_retention", "fig_c_sr_vs_smatch", "fig_d_sr_vs_target_iou"] {
        let png = read(&report.join(format!("{fig}.png")));
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{fig}.png is not a PNG");
        assert!(png.len() > 10_000, "{fig}.png is suspiciously small");
        let svg = String::from_utf8(read(&report.join(format!("{fig}.svg")))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("SR") | svg.contains("S_match"), "{fig}.svg lacks its labels");
    }
    let md = String::from_utf8(read(&report.join("README.md"))).unwrap();
    assert!(md.contains("| retention-random[retention=0.2] |") && md.contains("## Verdicts (paired tests"), "{md}");
    // Drift moves boxes, never names: S_match stays 1 and is reported as constant, not fitted.
    assert!(md.contains("`drift` (Bound") && md.contains("S_match constant at 1.000"), "{md}");
    assert!(md.contains("saturates from rho") || md.contains("no saturation shown"), "{md}");
    assert!(md.contains("### The language-only floor") && md.contains("### Replicate worlds"), "{md}");
    let csv = String::from_utf8(read(&report.join("arms.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 1 + 23, "a header and one row per arm");
    let curves = String::from_utf8(read(&report.join("curves.csv"))).unwrap();
    assert_eq!(curves.lines().filter(|l| l.starts_with("retention,")).count(), 16);
    assert_eq!(curves.lines().filter(|l| l.starts_with("target_iou,")).count(), 6);
    let json: serde_json::Value = serde_json::from_slice(&read(&report.join("report.json"))).unwrap();
    assert_eq!(json["arms"].as_array().unwrap().len(), 23);
    assert_eq!(json["worlds"], serde_json::json!([7, 11, 424242]));
    // The issue's promise: under the grounded planner SR rises from (nearly) 0 without
    // perception to a real level with all of it, on the pooled worlds.
    let grounded =
        json["retention"].as_array().unwrap().iter().find(|c| c["base"] == "retention-instruction-first").unwrap();
    let points = grounded["points"].as_array().unwrap();
    let sr = |p: &serde_json::Value| p["sr"]["value"].as_f64().unwrap();
    assert!(sr(&points[0]) <= 0.02 && sr(points.last().unwrap()) >= 0.15, "{grounded}");
    // Every pair of the 23 arms is tested, the floor against each bound.
    assert_eq!(json["paired"]["pairs"].as_array().unwrap().len(), 23 * 22 / 2);
    assert_eq!(json["paired"]["floors"].as_array().unwrap().len(), 3);
    // No temporary file is left behind by the atomic writes.
    let leftovers: Vec<_> = std::fs::read_dir(&report)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

/// Issue 14, item 4: detections with NaN coordinates, boxes far outside the scene or unknown
/// object ids fail the episode with the plugin's name and the reason; other arms go on.
#[test]
fn invalid_plugin_output_fails_the_episode_naming_the_plugin_and_the_reason() {
    require_plugins();
    let d = scratch("invalid-output");
    let mut arms = String::new();
    for output in ["nan", "outside", "foreign_id"] {
        arms.push_str(&format!(
            "[[arms]]\nname = \"{output}\"\n[[arms.perception]]\nplugin = \"misbehaving\"\nparams = {{ output = \"{output}\" }}\n"
        ));
    }
    let exp = experiment(&d, &arms);
    let text = std::fs::read_to_string(&exp)
        .unwrap()
        .replace("sample = 40", "sample = 3")
        .replace("seeds = [0, 1]", "seeds = [0]\nmax_consecutive_failures = 0");
    std::fs::write(&exp, text).unwrap();
    let out_dir = d.join("out");
    run_with_failed_arms(
        &["run", exp.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "-q"],
        &["nan", "outside", "foreign_id"],
    );
    let results = String::from_utf8(read(&out_dir.join("results.jsonl"))).unwrap();
    let recs: Vec<serde_json::Value> = results.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    for r in &recs {
        let (arm, failure) = (r["arm"].as_str().unwrap(), r["failure"].as_str().unwrap_or(""));
        let why = match arm {
            "nan" => "non-finite",
            "outside" => "from the camera",
            "foreign_id" => "object id `not-in-scene`",
            _ => {
                assert_ne!(r["outcome"], "failed", "{arm}: {failure}");
                continue;
            }
        };
        assert_eq!(r["outcome"], "failed", "{arm}");
        assert!(
            failure.contains("misbehaving") && failure.contains("invalid output") && failure.contains(why),
            "{failure}"
        );
    }
    assert!(
        recs.iter().any(|r| r["arm"] == "nan")
            && recs.iter().any(|r| !["nan", "outside", "foreign_id"].contains(&r["arm"].as_str().unwrap()))
    );
}

/// The block of `name` in README.md's "What to expect", without its stamp line (the commit
/// changes with every commit).
fn readme_block(readme: &str, name: &str) -> String {
    let begin = format!("<!-- expect:{name} begin -->");
    let end = format!("<!-- expect:{name} end -->");
    let start = readme.find(&begin).unwrap_or_else(|| panic!("README.md has no block {begin}")) + begin.len();
    let stop = readme[start..].find(&end).unwrap_or_else(|| panic!("README.md block {name} is not closed")) + start;
    let block = readme[start..stop].trim_start_matches('\n');
    let (stamp, body) = block.split_once("\n\n").unwrap_or_else(|| panic!("block {name} has no stamp line"));
    assert!(stamp.contains("made by `scripts/readme_tables.sh") && stamp.contains("at commit"), "{stamp}");
    body.to_string()
}

/// Issue 22, item 10: README figures come from code. The fast configs' blocks of "What to
/// expect" are what a fresh run of each produces now (`scripts/readme_tables.sh` writes them),
/// so a change that moves a number fails here until the README is regenerated.
#[test]
fn the_readme_tables_of_the_fast_configs_are_what_the_code_produces() {
    require_plugins();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let d = scratch("readme-tables");
    // The `fast` list of scripts/readme_tables.sh.
    for name in ["quickstart", "paper_grounded_retention_synthetic"] {
        let out = d.join(name);
        let config = root.join(format!("configs/{name}.toml"));
        run(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
        run(&["report", out.to_str().unwrap()]);
        let produced = String::from_utf8(read(&out.join("report/expect.md"))).unwrap();
        assert_eq!(
            readme_block(&readme, name),
            produced,
            "README.md's block `{name}` differs from what the code produces: run `bash scripts/readme_tables.sh {name}`"
        );
    }
}
