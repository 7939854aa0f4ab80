//! `vlnbound perception measure`: a perception plugin run on rendered viewpoints of one or more
//! scans, measured against ground truth fused from the sensor's instance images (fusion, class
//! table and the mask-from-box rule: `adapters/sensor/src/ground_truth.rs`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail, ensure};
use vlnbound_core::text::normalize_label;
use vlnbound_core::{Detection, ObjectTable};
use vlnbound_perception_eval::{EvalOptions, GroundTruth, PerceptionReport, Predictions, evaluate};
use vlnbound_plugin_host::{ExecOptions, Executor, InstanceOptions, PluginPerception, SearchPath};
use vlnbound_sensor::{ClassTable, ClassVocabulary, Sensor, SensorConfig, SensorScene};

use super::perception::{pct, table};

/// Arguments of `vlnbound perception measure`.
#[derive(clap::Args)]
pub struct MeasureArgs {
    /// Perception plugin: manifest name (see `vlnbound plugins list`) or library path.
    #[arg(long)]
    pub plugin: String,
    /// The plugin's parameters as TOML, e.g. 'retention = 0.5, order = "random"'.
    #[arg(long, default_value = "")]
    pub params: String,
    /// Synthetic world seed.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Synthetic world size (houses).
    #[arg(long, default_value_t = 12)]
    pub houses: u32,
    /// Measure on this many houses of the synthetic world (its first ones); ignored with `--scan`.
    #[arg(long, default_value_t = 1)]
    pub measure_houses: u32,
    /// Measure on a data directory's annotated scan instead of the synthetic world.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Scan id (default: the synthetic world's first house, or 5q7pvUzZiYa with `--data`).
    #[arg(long)]
    pub scan: Option<String>,
    /// Viewpoints measured per scan, spread evenly over the scan's viewpoint list.
    #[arg(long, default_value_t = 8)]
    pub viewpoints: usize,
    /// A TOML file holding the sensor settings (the keys of an experiment's `[sensor]` table).
    #[arg(long)]
    pub sensor: Option<PathBuf>,
    /// GT classes: the object table's raw names (`raw`, the ideal modules' labels), mpcat40
    /// categories (`category`), or a detector vocabulary given by a mapping file
    /// (`FILE.tsv:COLUMN`, a `raw` column and one per vocabulary; `void` or empty: no class),
    /// e.g. `models/onnx-detector/synth_labels.tsv:scannet200`.
    #[arg(long, default_value = "raw")]
    pub classes: String,
    /// Voxel size of the fused GT points, metres (0: every pixel is a point).
    #[arg(long, default_value_t = vlnbound_sensor::DEFAULT_VOXEL_M)]
    pub voxel_m: f64,
    /// GT instances and predicted masks under this many points are ignored by instance AP.
    #[arg(long, default_value_t = 100)]
    pub min_points: usize,
    /// Per-call deadline, seconds.
    #[arg(long, default_value_t = 30.0)]
    pub timeout_s: f64,
    /// Extra plugin directory (repeatable), searched last.
    #[arg(long = "plugin-dir")]
    pub plugin_dirs: Vec<PathBuf>,
    /// Write the whole measurement (reports and per-viewpoint counts) as JSON here (atomically).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// `viewpoint`: one GT scene per viewpoint (its turn's points); `scene`: one per scan, the
    /// points of every measured viewpoint fused, and the detections of all of them (those
    /// naming the same object id merged, keeping the highest score).
    #[arg(long, default_value = "viewpoint")]
    pub scope: String,
}

/// What one viewpoint contributed. `gt_*` count labelled GT instances of at least `--min-points`
/// points (the ones instance AP evaluates); `*_in_gt` count those the ideal set holds and those
/// a detection names by object id, so `detected_in_gt / gt_instances` is the kept fraction the
/// AP@25 of an ideal module should recover.
#[derive(serde::Serialize, Default)]
struct ViewpointCounts {
    viewpoint: String,
    gt_instances: usize,
    ideal: usize,
    ideal_in_gt: usize,
    detections: usize,
    detected_in_gt: usize,
    unmapped: usize,
}

/// The measurement as written by `--json` (no timing, so it is deterministic).
#[derive(serde::Serialize)]
struct Measurement {
    plugin: String,
    /// The first scan (the only one unless `--measure-houses` is above 1).
    scan: String,
    scans: Vec<String>,
    viewpoints: Vec<ViewpointCounts>,
    totals: ViewpointCounts,
    /// Detections whose label has no GT class, by label (left out of the predictions).
    unmapped_labels: BTreeMap<String, usize>,
    /// Box AP averaged over the classes that have GT only (mmdet3d's mAP is NaN as soon as one
    /// predicted class has no GT, which an ideal set of sensor-invisible objects makes common).
    box_ap25_gt_classes: Option<f64>,
    box_ap50_gt_classes: Option<f64>,
    report: PerceptionReport,
    report_class_agnostic: PerceptionReport,
}

/// One scan to measure on: its geometry, object table and viewpoints.
struct MeasureScan {
    scan: String,
    scene: SensorScene,
    table: ObjectTable,
    viewpoints: Vec<(String, nalgebra::Point3<f64>)>,
}

fn load_scans(a: &MeasureArgs) -> anyhow::Result<Vec<MeasureScan>> {
    if let Some(data) = &a.data {
        let scan = a.scan.clone().unwrap_or_else(|| "5q7pvUzZiYa".into());
        let (scene, table) = vlnbound_sensor::real::load_annotated_scene(data, &scan, true).with_context(|| {
            format!("scan `{scan}` has no geometry to render (only the annotated 5q7pvUzZiYa does)")
        })?;
        let graph = vlnbound_r2r::connectivity::load_graph(data, &scan)?;
        let viewpoints = (0..graph.len() as u32).map(|i| (graph.id(i).to_string(), graph.position(i))).collect();
        return Ok(vec![MeasureScan { scan, scene, table, viewpoints }]);
    }
    let config = vlnbound_synth::SynthConfig { seed: a.seed, houses: a.houses, ..Default::default() };
    let world = vlnbound_synth::World::generate(&config)?;
    let houses: Vec<&vlnbound_synth::House> = match &a.scan {
        Some(s) => vec![world.house(s).with_context(|| {
            format!("scan `{s}` is not a house of the synthetic world (seed {}, {} houses)", a.seed, a.houses)
        })?],
        None => {
            ensure!(a.measure_houses >= 1, "--measure-houses must be at least 1");
            ensure!(
                a.measure_houses <= a.houses,
                "--measure-houses {} exceeds the world's {} houses (--houses)",
                a.measure_houses,
                a.houses
            );
            world.houses().iter().take(a.measure_houses as usize).collect()
        }
    };
    houses
        .into_iter()
        .map(|house| {
            let viewpoints = house.viewpoints().iter().map(|v| (v.id.clone(), v.position_in_world)).collect();
            let scene = SensorScene::from_synth_house(house)?;
            Ok(MeasureScan { scan: house.scan().to_string(), scene, table: house.objects().clone(), viewpoints })
        })
        .collect()
}

/// How a raw name (and category) gets its GT class.
type NameOf = Box<dyn Fn(&str, &str) -> Option<String>>;

/// `--classes`: `raw`, `category`, or `FILE.tsv:COLUMN`.
fn class_rule(spec: &str) -> anyhow::Result<NameOf> {
    let vocabulary = match spec {
        "raw" => ClassVocabulary::RawName,
        "category" => ClassVocabulary::Category,
        other => {
            let Some((file, column)) = other.rsplit_once(':') else {
                bail!("--classes `{other}`: expected `raw`, `category` or `FILE.tsv:COLUMN`")
            };
            let map = read_class_map(Path::new(file), column)?;
            return Ok(Box::new(move |raw: &str, _: &str| map.get(&normalize_label(raw)).cloned().flatten()));
        }
    };
    Ok(Box::new(move |raw: &str, category: &str| vocabulary.class_of(raw, category)))
}

/// A raw-name -> class table from `file`'s `raw` and `column` columns.
fn read_class_map(file: &Path, column: &str) -> anyhow::Result<BTreeMap<String, Option<String>>> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read the class map {}", file.display()))?;
    let t = vlnbound_core::tsv::TsvTable::parse(&text, Some("#")).with_context(|| file.display().to_string())?;
    let raw = t.column("raw").with_context(|| format!("{}: no `raw` column", file.display()))?;
    let col = t.column(column).with_context(|| format!("{}: no column `{column}`", file.display()))?;
    let mut map = BTreeMap::new();
    for row in &t.rows {
        let name = row.field(col).trim();
        let class = (!name.is_empty() && name != "void").then(|| name.to_string());
        map.insert(normalize_label(row.field(raw)), class);
    }
    Ok(map)
}

/// Runs `vlnbound perception measure`.
pub fn measure(a: MeasureArgs) -> anyhow::Result<()> {
    ensure!(a.timeout_s.is_finite() && a.timeout_s > 0.0, "--timeout-s must be a positive number of seconds");
    ensure!(a.voxel_m.is_finite() && a.voxel_m >= 0.0, "--voxel-m must be >= 0, got {}", a.voxel_m);
    ensure!(a.viewpoints > 0, "--viewpoints must be at least 1");
    let name_of = class_rule(&a.classes)?;
    let per_scene = match a.scope.as_str() {
        "viewpoint" => false,
        "scene" => true,
        other => bail!("--scope `{other}`: expected `viewpoint` or `scene`"),
    };
    // The plugin first: a bad name or bad parameters fail before any rendering.
    let params = vlnbound_plugin_host::params_from_toml_str(&a.plugin, &a.params)?;
    let library = SearchPath::standard(&a.plugin_dirs).find(&a.plugin)?;
    let name = library.name().to_string();
    let options = InstanceOptions { call_timeout: Duration::from_secs_f64(a.timeout_s), ..Default::default() };
    // Every call runs on the executor, so a hanging plugin is cut off by the watchdog.
    let exec = Executor::new(ExecOptions { workers: 1, ..ExecOptions::default() })?;
    let plugin = exec.run(move || PluginPerception::new(&library, &params, &options))??;
    let config = match &a.sensor {
        Some(p) => crate::cli::sensor::read_sensor_config(p)?,
        None => SensorConfig::default(),
    };
    let sensor = Sensor::new(config)?;
    let scans = load_scans(&a)?;
    let tables: Vec<ObjectTable> = scans.iter().map(|s| s.table.clone()).collect();
    let names = ClassTable::names_of(&tables, &name_of);
    let mut run = Run {
        exec: Some(exec),
        plugin: Some(plugin),
        name,
        per_scene,
        voxel: (a.voxel_m > 0.0).then_some(a.voxel_m),
        ..Run::default()
    };
    let started = Instant::now();
    for s in &scans {
        ensure!(!s.viewpoints.is_empty(), "scan `{}` has no viewpoint", s.scan);
        let classes = ClassTable::from_objects_in(&s.table, names.clone(), &name_of);
        run.scan(&a, &sensor, s, &classes)?;
    }
    let measured = run.counts.len();
    let entries = names
        .iter()
        .enumerate()
        .map(|(i, n)| vlnbound_perception_eval::ClassEntry { id: i as u32 + 1, name: n.clone() })
        .collect();
    let scan_ids: Vec<String> = scans.iter().map(|s| s.scan.clone()).collect();
    let gt =
        GroundTruth { classes: entries, scenes: run.gt_scenes, source: format!("{} (fused)", scan_ids.join(", ")) };
    let preds = Predictions { scenes: run.pred_scenes, source: format!("plugin `{}`", run.name) };
    let t_eval = Instant::now();
    let report = evaluate(&gt, &preds, &EvalOptions { class_agnostic: false, min_region_size: a.min_points })?;
    let report_class_agnostic =
        evaluate(&gt, &preds, &EvalOptions { class_agnostic: true, min_region_size: a.min_points })?;
    let per_vp = |d: Duration| 1e3 * d.as_secs_f64() / measured.max(1) as f64;
    eprintln!(
        "{measured} viewpoints in {:.2} s; per viewpoint: render {:.1} ms, GT fusion {:.1} ms, plugin {:.1} ms, predictions {:.1} ms, evaluation {:.1} ms",
        started.elapsed().as_secs_f64(),
        per_vp(run.phase[0]),
        per_vp(run.phase[1]),
        per_vp(run.phase[2]),
        per_vp(run.phase[3]),
        per_vp(t_eval.elapsed())
    );
    let gt_mean = |f: fn(&vlnbound_perception_eval::BoxClassAp) -> f64| {
        let v: Vec<f64> = report.boxes.as_ref()?.classes.iter().map(f).filter(|x| !x.is_nan()).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let m = Measurement {
        plugin: run.name,
        scan: scan_ids.first().cloned().unwrap_or_default(),
        scans: scan_ids,
        box_ap25_gt_classes: gt_mean(|c| c.ap25),
        box_ap50_gt_classes: gt_mean(|c| c.ap50),
        totals: totals(&run.counts),
        viewpoints: run.counts,
        unmapped_labels: run.unmapped_labels,
        report,
        report_class_agnostic,
    };
    print_measurement(&m);
    if let Some(out) = &a.json {
        vlnbound_io::write_json_atomic(out, &m)?;
    }
    Ok(())
}

/// The state of one measurement over its scans.
#[derive(Default)]
struct Run {
    exec: Option<Executor>,
    plugin: Option<PluginPerception>,
    name: String,
    per_scene: bool,
    voxel: Option<f64>,
    gt_scenes: Vec<vlnbound_perception_eval::GtScene>,
    pred_scenes: Vec<vlnbound_perception_eval::PredScene>,
    counts: Vec<ViewpointCounts>,
    unmapped_labels: BTreeMap<String, usize>,
    phase: [Duration; 4],
}

impl Run {
    /// Renders, perceives and converts the chosen viewpoints of one scan.
    fn scan(&mut self, a: &MeasureArgs, sensor: &Sensor, s: &MeasureScan, classes: &ClassTable) -> anyhow::Result<()> {
        let n = a.viewpoints.min(s.viewpoints.len());
        let chosen: Vec<usize> = (0..n).map(|k| k * s.viewpoints.len() / n).collect();
        let (mut turns, mut all_detections) = (Vec::new(), Vec::<Detection>::new());
        for &i in &chosen {
            let (vp, position) = &s.viewpoints[i];
            let t0 = Instant::now();
            let mut turn = sensor.render_turn(&s.scene, &s.scan, vp, position)?;
            let t_render = Instant::now();
            let gt = vlnbound_sensor::gt_scene(vp, &vlnbound_sensor::fuse_turn(&turn, self.voxel)?, classes)?;
            let t1 = Instant::now();
            let ctx = vlnbound_core::EpisodeContext {
                instr_id: "measure".into(),
                scan: s.scan.clone(),
                instruction: String::new(),
                start_viewpoint: vp.clone(),
                heading_rad: 0.0,
                seed: 0,
            };
            let input = vlnbound_core::PerceptionInput {
                scan: s.scan.clone(),
                viewpoint: vp.clone(),
                t: 0,
                position_in_world: *position,
                heading_rad: 0.0,
                ideal: s.table.visible_from(vp).cloned().collect(),
                // The scene scope fuses the turns afterwards and keeps them (their frames copied).
                frames: vlnbound_core::Frames::new(if self.per_scene {
                    turn.frames.clone()
                } else {
                    std::mem::take(&mut turn.frames)
                }),
            };
            let ideal_ids: Vec<String> = input.ideal.iter().map(|o| o.id.clone()).collect();
            let mut plugin = self.plugin.take().context("the plugin was lost by an earlier failure")?;
            let exec = self.exec.as_ref().context("no executor")?;
            let (returned, observed) = exec.run(move || {
                let observed = plugin.try_reset(&ctx).and_then(|()| plugin.try_observe(&input));
                (plugin, observed)
            })?;
            self.plugin = Some(returned);
            let detections =
                observed.with_context(|| format!("plugin `{}` at viewpoint `{vp}` of scan `{}`", self.name, s.scan))?;
            let t2 = Instant::now();
            let preds = vlnbound_sensor::predictions_from_detections(&detections.detections, &gt.scene, classes);
            let evaluated = gt.instances.iter().filter(|(_, _, pts)| *pts >= a.min_points);
            let object_ids: Vec<&str> = evaluated.map(|&(_, o, _)| s.table.objects()[o as usize].id.as_str()).collect();
            let detected: BTreeSet<&str> =
                detections.detections.iter().filter_map(|d| d.object_id.as_deref()).collect();
            self.counts.push(ViewpointCounts {
                viewpoint: vp.clone(),
                gt_instances: object_ids.len(),
                ideal: ideal_ids.len(),
                ideal_in_gt: object_ids.iter().filter(|id| ideal_ids.iter().any(|i| i == *id)).count(),
                detections: detections.detections.len(),
                detected_in_gt: object_ids.iter().filter(|id| detected.contains(*id)).count(),
                unmapped: preds.unmapped.values().sum(),
            });
            for (label, k) in preds.unmapped {
                *self.unmapped_labels.entry(label).or_insert(0) += k;
            }
            if self.per_scene {
                merge_by_object(&mut all_detections, detections.detections);
                turns.push(turn);
            } else {
                self.gt_scenes.push(gt.scene);
                self.pred_scenes.push(preds.scene);
            }
            self.phase[0] += t_render - t0;
            self.phase[1] += t1 - t_render;
            self.phase[2] += t2 - t1;
            self.phase[3] += t2.elapsed();
        }
        if self.per_scene {
            // One scene: every measured viewpoint's points fused, every detection against it.
            let gt = vlnbound_sensor::gt_scene(&s.scan, &vlnbound_sensor::fuse_turns(&turns, self.voxel)?, classes)?;
            let preds = vlnbound_sensor::predictions_from_detections(&all_detections, &gt.scene, classes);
            self.gt_scenes.push(gt.scene);
            self.pred_scenes.push(preds.scene);
        }
        Ok(())
    }
}

fn totals(counts: &[ViewpointCounts]) -> ViewpointCounts {
    let mut t = ViewpointCounts { viewpoint: "all".into(), ..Default::default() };
    for c in counts {
        t.gt_instances += c.gt_instances;
        t.ideal += c.ideal;
        t.ideal_in_gt += c.ideal_in_gt;
        t.detections += c.detections;
        t.detected_in_gt += c.detected_in_gt;
        t.unmapped += c.unmapped;
    }
    t
}

/// Adds `new` to `all`; a detection naming an object id already there replaces it only with a
/// higher score (an ideal module reports the same object at every viewpoint that sees it).
fn merge_by_object(all: &mut Vec<Detection>, new: Vec<Detection>) {
    for d in new {
        let same = d.object_id.as_ref().and_then(|id| all.iter().position(|e| e.object_id.as_ref() == Some(id)));
        match same {
            Some(i) if all[i].score < d.score => all[i] = d,
            Some(_) => {}
            None => all.push(d),
        }
    }
}

fn print_measurement(m: &Measurement) {
    let t = &m.totals;
    println!(
        "plugin `{}` on {} ({}), {} viewpoints",
        m.plugin,
        plural(m.scans.len(), "scan"),
        m.scans.join(", "),
        m.viewpoints.len()
    );
    println!(
        "GT instances (>= min points): {}; in the ideal sets: {}; detected (by object id): {}; kept fraction {}",
        t.gt_instances,
        t.ideal_in_gt,
        t.detected_in_gt,
        pct(t.detected_in_gt as f64 / t.gt_instances as f64)
    );
    let unmapped: Vec<String> = m.unmapped_labels.iter().map(|(l, k)| format!("{l} x{k}")).collect();
    if !unmapped.is_empty() {
        println!("{} detections without a GT class, left out: {}", t.unmapped, unmapped.join(", "));
    }
    print!("{}", table(&m.report));
    let ap = |v: Option<f64>| v.map_or("-".to_string(), pct);
    println!("box AP over classes with GT: AP25 {}, AP50 {}", ap(m.box_ap25_gt_classes), ap(m.box_ap50_gt_classes));
    print!("\nclass-agnostic\n{}", table(&m.report_class_agnostic));
}

fn plural(n: usize, what: &str) -> String {
    if n == 1 { format!("1 {what}") } else { format!("{n} {what}s") }
}
