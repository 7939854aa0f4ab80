//! Issue 14, items 7 (display) and 10: the run table, the report and the figures on a small
//! synthetic experiment with every case in it: bound sweeps under two planners, real arms that
//! share a base name and real arms with identical results, an arm whose every episode fails, a
//! replayed detector with labels the vocabulary mapper does not know, and an empty S_match
//! bucket. One run serves every test. Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use harness_common::{bin, results};
use serde_json::{Value, json};
use vlnbound::analysis::Analysis;
use vlnbound::report::{Chart, Style};
use vlnbound_synth::{SynthConfig, World};

const SEED: u64 = 5;
const EPISODES: usize = 12;

/// Real arms with results, in config order (their figure numbers are 1, 2, ...).
const REAL: [&str; 4] = ["det[k=1]", "det[k=3]", "twin", "replay"];

struct Run {
    dir: PathBuf,
    analysis: Analysis,
}

fn require_plugins() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in ["ideal_masking", "ideal_drift", "nearest_k", "esam_replay", "fixture_misbehaving", "vocab_mapper"] {
        let file = format!("libvlnbound_{lib}.so");
        assert!(dir.join(&file).exists(), "{file} missing in {}: run `cargo build --workspace` first", dir.display());
    }
}

/// Recorded detections for every viewpoint of the world's first house: each object it sees
/// under its own name, plus one `gizmo`, a label no vocabulary has.
fn write_recordings(dir: &Path) -> String {
    let world = World::generate(&SynthConfig { seed: SEED, houses: 1, ..SynthConfig::default() }).unwrap();
    let house = &world.houses()[0];
    let (graph, table) = (house.graph(), house.objects());
    let mut viewpoints = serde_json::Map::new();
    for (i, v) in graph.ids().iter().enumerate() {
        let p = graph.position(i as _);
        let mut dets: Vec<Value> = table
            .visible_from(v)
            .map(|o| {
                let b = o.bbox.aabb();
                json!({"label": o.raw_name, "score": 0.9,
                       "bbox": [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z]})
            })
            .collect();
        dets.push(json!({"label": "gizmo", "score": 0.5,
                         "bbox": [p.x + 0.5, p.y, p.z - 1.0, p.x + 0.8, p.y + 0.3, p.z - 0.7]}));
        viewpoints.insert(v.clone(), Value::Array(dets));
    }
    std::fs::create_dir_all(dir).unwrap();
    let file = json!({"format": "vlnbound-detections/1", "vocabulary": "scannet200", "viewpoints": viewpoints});
    std::fs::write(dir.join(format!("{}.json", house.scan())), file.to_string()).unwrap();
    house.scan().to_string()
}

fn experiment(dir: &Path) -> PathBuf {
    let rec = dir.join("recordings");
    write_recordings(&rec);
    let text = format!(
        r#"
[experiment]
name = "report-hardening"
seeds = [0]
[dataset]
kind = "synthetic"
seed = {SEED}
houses = 1
split = "val_unseen"
sample = {EPISODES}
[analysis]
smatch_buckets = [0.0, 0.01, 0.02, 0.5, 1.0]
[[arms]]
name = "mask"
[[arms.perception]]
plugin = "ideal-masking"
sweep = {{ retention = [0.0, 0.5, 1.0] }}
[[arms]]
name = "walk"
[[arms.perception]]
plugin = "ideal-masking"
sweep = {{ retention = [0.5, 1.0] }}
[arms.planner]
kind = "random-walk"
[[arms]]
name = "drift"
[[arms.perception]]
plugin = "ideal-drift"
sweep = {{ target_iou = [0.3, 0.8] }}
[[arms]]
name = "det"
role = "real"
[[arms.perception]]
plugin = "nearest-k"
sweep = {{ k = [1, 3] }}
[[arms]]
name = "twin"
role = "real"
[[arms.perception]]
plugin = "nearest-k"
params = {{ k = 3 }}
[[arms]]
name = "broken"
role = "real"
[[arms.perception]]
plugin = "misbehaving"
params = {{ panic_in = "observe" }}
[[arms]]
name = "replay"
role = "real"
[[arms.perception]]
plugin = "esam-replay"
params = {{ dir = "{}", vocabulary = "scannet200" }}
"#,
        rec.display()
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the experiment once (its failing arm makes `run` exit non-zero by design; the outputs
/// must be there all the same) and writes its report.
fn shared() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        require_plugins();
        let dir = vlnbound_testkit::scratch_dir("report-hardening", "run");
        let exp = experiment(&dir);
        let out = dir.join("run");
        let o = Command::new(bin())
            .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
            .output()
            .unwrap();
        assert!(out.join("summary.json").is_file(), "no summary.json:\n{}", String::from_utf8_lossy(&o.stderr));
        let o = Command::new(bin()).args(["report", &out.to_string_lossy()]).output().unwrap();
        assert!(o.status.success(), "vlnbound report failed:\n{}", String::from_utf8_lossy(&o.stderr));
        let analysis = serde_json::from_slice(&std::fs::read(out.join("report/report.json")).unwrap()).unwrap();
        Run { dir: out, analysis }
    })
}

fn read(run: &Run, name: &str) -> String {
    std::fs::read_to_string(run.dir.join("report").join(name)).unwrap()
}

fn figure<'a>(figs: &'a [(&'static str, Chart)], stem: &str) -> &'a Chart {
    &figs.iter().find(|(s, _)| *s == stem).unwrap_or_else(|| panic!("no figure {stem}")).1
}

const FIGURES: [&str; 4] =
    ["fig_a_sr_vs_retention", "fig_b_smatch_vs_retention", "fig_c_sr_vs_smatch", "fig_d_sr_vs_target_iou"];

#[test]
fn two_real_arms_get_their_own_legend_entries() {
    let run = shared();
    let figs = vlnbound::report::figures(&run.analysis);
    for stem in FIGURES {
        let chart = figure(&figs, stem);
        let svg = read(run, &format!("{stem}.svg"));
        for (k, arm) in REAL.iter().enumerate() {
            // One series of its own, numbered as in every other figure, in the legend and the SVG.
            let own: Vec<_> =
                chart.series.iter().filter(|s| s.label.starts_with(&format!("{arm} (detector"))).collect();
            assert_eq!(own.len(), 1, "{stem}: {arm}: {:?}", chart.legend());
            assert_eq!(own[0].tag.as_deref(), Some(format!("{}", k + 1).as_str()), "{stem}: {arm}");
            assert_eq!(own[0].points.len(), 1, "{stem}: {arm}");
            // Two planners in the experiment: every entry names its own.
            let entry = format!("{}  {arm} (detector, landmark default mode)", k + 1);
            assert!(chart.legend().contains(&entry) && svg.contains(&entry), "{stem}: no legend entry {entry:?}");
        }
        assert!(!chart.series.iter().any(|s| s.label.contains("broken")), "{stem}: the failed arm is drawn");
    }
    // `twin` repeats `det[k=3]` exactly: the same SR and S_match, which used to put one marker on
    // the other in (c). They are drawn apart, and the chart says so.
    let (a, b) = (arm(run, "det[k=3]"), arm(run, "twin"));
    assert_eq!((a["sr"]["k"].clone(), a["s_match"].clone()), (b["sr"]["k"].clone(), b["s_match"].clone()));
    let c = figure(&figs, "fig_c_sr_vs_smatch");
    let x = |name: &str| c.series.iter().find(|s| s.label.starts_with(name)).unwrap().points[0].x;
    assert!((x("det[k=3]") - x("twin")).abs() > 0.01, "overlapping markers not moved apart");
    assert!(c.note.as_deref().is_some_and(|n| n.contains("offset")), "{:?}", c.note);
}

#[test]
fn sr_axis_starts_at_zero_and_fits_the_data() {
    let run = shared();
    let figs = vlnbound::report::figures(&run.analysis);
    for stem in ["fig_a_sr_vs_retention", "fig_c_sr_vs_smatch", "fig_d_sr_vs_target_iou"] {
        let chart = figure(&figs, stem);
        let values: Vec<f64> =
            chart.series.iter().flat_map(|s| s.points.iter().flat_map(|p| [p.lo, p.y, p.hi])).collect();
        let hi = values.iter().fold(f64::NEG_INFINITY, |h, v| h.max(*v));
        let (y0, y1) = chart.y_range;
        // Issue 22, item 9: SR is read against the whole scale from 0, never a zoomed window;
        // the top fits the highest interval with some room.
        assert_eq!(y0, 0.0, "{stem}");
        assert!(hi <= y1 && y1 <= 1.3 * hi + 10.0 && y1 <= 100.0, "{stem}: axis {y0}..{y1} for data up to {hi}");
    }
    // A 27 -> 38 rise no longer looks like a knee: the axis still starts at 0.
    let mut a = run.analysis.clone();
    for (c, (v, l, h)) in a
        .drift
        .iter_mut()
        .flat_map(|c| c.points.iter_mut())
        .zip([(0.31, 0.27, 0.36), (0.34, 0.29, 0.38)].iter().cycle())
    {
        (c.sr.value, c.sr.lo, c.sr.hi) = (*v, *l, *h);
    }
    let only_drift = Analysis { retention: vec![], smatch_buckets: vec![], smatch_buckets_by_planner: vec![], ..a };
    let figs = vlnbound::report::figures(&only_drift);
    let d = figure(&figs, "fig_d_sr_vs_target_iou");
    assert!(d.y_range.0 == 0.0 && (38.0..=60.0).contains(&d.y_range.1), "{:?}", d.y_range);
}

#[test]
fn empty_bucket_prints_a_dash() {
    let run = shared();
    let empty: Vec<_> = run.analysis.smatch_buckets.iter().filter(|b| b.sr.n == 0).collect();
    assert!(!empty.is_empty(), "expected the bucket [0.01, 0.02) to be empty: {:?}", run.analysis.smatch_buckets);
    let md = read(run, "README.md");
    for b in &empty {
        let row = format!("| [{:.2}, {:.2}) | 0 | - |", b.lo, b.hi);
        assert!(md.contains(&row), "no row {row:?} in\n{md}");
    }
    assert!(!md.contains("0.0 [0.0, 100.0]"), "{md}");
    let csv = read(run, "buckets.csv");
    assert!(csv.lines().any(|l| l.ends_with(",0.01,0.02,0,,,,")), "{csv}");
}

#[test]
fn failed_arm_shows_as_failed_not_s_match_1() {
    let run = shared();
    let broken = run.analysis.arms.iter().find(|a| a.name == "broken").unwrap();
    assert!(broken.all_failed() && broken.runs == EPISODES, "{broken:?}");
    let table = vlnbound::report::table(&run.analysis);
    let line = table.lines().find(|l| l.starts_with("broken ")).unwrap();
    assert!(line.ends_with(&format!("failed ({EPISODES}/{EPISODES} episodes)")), "{line}");
    assert!(!line.contains("1.000") && !line.contains("0.0 ["), "{line}");
    let md = read(run, "README.md");
    let row = md.lines().find(|l| l.starts_with("| broken |")).unwrap();
    assert!(row.contains(&format!("| failed ({EPISODES}/{EPISODES} episodes) |")) && !row.contains("1.000"), "{row}");
    assert!(md.contains("- `broken` failed in every episode (12/12): left out of the curves and figures"), "{md}");
    // No curve carries it, and its CSV metrics are empty rather than numbers.
    assert!(
        run.analysis.retention.iter().chain(&run.analysis.drift).all(|c| c.points.iter().all(|p| p.arm != "broken"))
    );
    let csv = read(run, "arms.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().find(|l| l.starts_with("broken,")).unwrap().split(',').collect();
    assert_eq!(header.len(), row.len());
    let at = |k: &str| row[header.iter().position(|h| *h == k).unwrap()];
    assert_eq!((at("sr"), at("s_match"), at("failed")), ("", "", "12"));
}

#[test]
fn planner_of_every_arm_is_shown() {
    let run = shared();
    let table = vlnbound::report::table(&run.analysis);
    let md = read(run, "README.md");
    for a in &run.analysis.arms {
        let want = if a.base == "walk" { "random-walk" } else { "landmark" };
        assert_eq!(a.planner_label, want, "{}", a.name);
        let line = table.lines().find(|l| l.starts_with(&format!("{} ", a.name))).unwrap();
        assert_eq!(line.split_whitespace().nth(1), Some(want), "{line}");
        assert!(md.contains(&format!("| {} | {want} |", a.name)), "{}", a.name);
    }
    assert!(
        md.contains("- `random-walk` (no parameters): 2 arm(s): `walk[retention=0.5]`, `walk[retention=1.0]`"),
        "{md}"
    );
    let exp = run.dir.parent().unwrap().join("exp.toml");
    let o = Command::new(bin()).args(["config", "check", &exp.to_string_lossy(), "--no-plugins"]).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let walk = out.lines().find(|l| l.trim_start().starts_with("walk[retention=0.5]")).unwrap();
    assert_eq!(walk.split_whitespace().nth(1), Some("random-walk"), "{out}");
    let det = out.lines().find(|l| l.trim_start().starts_with("det[k=1]")).unwrap();
    assert_eq!(det.split_whitespace().nth(1), Some("landmark"), "{out}");
}

#[test]
fn arms_that_differ_in_planner_are_not_pooled_silently() {
    let run = shared();
    let a = &run.analysis;
    assert_eq!(a.bucket_planners, ["landmark", "random-walk"]);
    assert_eq!(a.smatch_buckets_by_planner.len(), 2);
    // Each planner's buckets hold its own runs: the pooled counts are their sums.
    for (i, pooled) in a.smatch_buckets.iter().enumerate() {
        let parts: usize = a.smatch_buckets_by_planner.iter().map(|g| g.buckets[i].sr.n).sum();
        assert_eq!(parts, pooled.sr.n, "bucket {i}");
    }
    let landmark: usize = a.smatch_buckets_by_planner[0].buckets.iter().map(|b| b.sr.n).sum();
    assert_eq!(landmark, 3 * EPISODES, "the three landmark retention arms");
    let md = read(run, "README.md");
    assert!(md.contains("bound retention arms of 2 planners pooled: `landmark`, `random-walk`"), "{md}");
    assert!(md.contains("Planner `random-walk` alone:"), "{md}");
    // Figure (c) draws one bucket line per planner, none pooled.
    let figs = vlnbound::report::figures(a);
    let lines: Vec<&str> = figure(&figs, "fig_c_sr_vs_smatch")
        .series
        .iter()
        .filter(|s| s.style == Style::Line)
        .map(|s| s.label.as_str())
        .collect();
    assert_eq!(lines, ["retention arms, planner landmark (bound)", "retention arms, planner random-walk (bound)"]);
}

#[test]
fn unknown_labels_are_counted_per_arm() {
    let run = shared();
    // One `gizmo` per viewpoint, so one per time node of the replay arm.
    let time_nodes: u64 = results(&run.dir)
        .iter()
        .filter(|r| r["arm"] == "replay" && r["outcome"] != "failed")
        .map(|r| r["time_nodes"].as_u64().unwrap())
        .sum();
    assert!(time_nodes > 0);
    let replay = run.analysis.arms.iter().find(|a| a.name == "replay").unwrap();
    let m = replay.perception.as_ref().expect("real arms are audited");
    assert_eq!(m.unmapped_labels.get("gizmo").copied(), Some(time_nodes), "{m:?}");
    assert!(m.unmapped >= time_nodes && m.detections > 0, "{m:?}");
    // Reported per arm: the run table's note, the report's perception table and label list.
    let table = vlnbound::report::table(&run.analysis);
    assert!(
        table.lines().any(|l| l.starts_with("note: `replay`: ") && l.contains(&format!("`gizmo` {time_nodes}"))),
        "{table}"
    );
    let md = read(run, "README.md");
    assert!(md.lines().any(|l| l.starts_with("- `replay`: ") && l.contains(&format!("`gizmo` {time_nodes}"))), "{md}");
    let raw = m.detections + m.unmapped;
    assert!(md.contains(&format!("| {} of {raw} (", m.unmapped)), "{md}");
    // The nearest-k arms give every object its own (known) name: nothing unmapped there.
    let det = run.analysis.arms.iter().find(|a| a.name == "det[k=3]").unwrap();
    assert!(!det.perception.as_ref().unwrap().unmapped_labels.contains_key("gizmo"));
}

#[test]
fn measured_iou_definition_is_stated_beside_its_table() {
    let md = read(shared(), "README.md");
    let at = md.find("## Perception measured against the ideal observation").expect("the perception table");
    let table = md[at..].find("| arm | runs |").unwrap();
    let text = &md[at..at + table];
    assert!(text.contains("an ideal object that no detection of its label overlaps counting 0"), "{text}");
}

fn arm(run: &Run, name: &str) -> Value {
    let v = serde_json::to_value(&run.analysis).unwrap();
    v["arms"].as_array().unwrap().iter().find(|a| a["name"] == name).unwrap_or_else(|| panic!("no arm {name}")).clone()
}
