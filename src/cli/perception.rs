//! `vlnbound perception eval`: perception metrics of a detector's output against ground truth,
//! exactly as mmdetection3d computes them (see `perception-eval/README.md` for the files).
//!
//! `vlnbound perception measure`: the same metrics for a perception plugin run on rendered
//! viewpoints, against ground truth fused from the sensor's instance images (one GT scene per
//! viewpoint; fusion, class table and the mask-from-box rule: `adapters/sensor/src/ground_truth.rs`).

use std::fmt::Write as _;
use std::path::PathBuf;

use vlnbound_perception_eval::{EvalOptions, GroundTruth, PerceptionReport, Predictions, evaluate};

/// `vlnbound perception ...`.
#[derive(clap::Subcommand)]
pub enum PerceptionCommand {
    /// ScanNet instance AP / AP@50 / AP@25, box AP@25 / AP@50 and the instance box IoU.
    Eval(EvalArgs),
    /// Render viewpoints, run a perception plugin on them and measure it against ground truth
    /// fused from the sensor's instance images.
    Measure(MeasureArgs),
}

/// Arguments of `vlnbound perception eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Ground-truth file (classes, per-point instance ids, optional points).
    #[arg(long)]
    pub gt: PathBuf,
    /// Predictions file (per scene: label, score, box, optional point mask).
    #[arg(long)]
    pub preds: PathBuf,
    /// Class-agnostic instance AP (every labelled GT instance is one class).
    #[arg(long)]
    pub class_agnostic: bool,
    /// GT instances and predicted masks under this many points are ignored by instance AP.
    #[arg(long, default_value_t = 100)]
    pub min_points: usize,
    /// Write the whole report as JSON here (atomically).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Runs `vlnbound perception ...`.
pub fn run(cmd: PerceptionCommand) -> anyhow::Result<()> {
    match cmd {
        PerceptionCommand::Eval(args) => eval(args),
        PerceptionCommand::Measure(args) => measure(args),
    }
}

fn eval(args: EvalArgs) -> anyhow::Result<()> {
    let gt = GroundTruth::from_path(&args.gt)?;
    let preds = Predictions::from_path(&args.preds)?;
    let options = EvalOptions { class_agnostic: args.class_agnostic, min_region_size: args.min_points };
    let report = evaluate(&gt, &preds, &options)?;
    print!("{}", table(&report));
    if let Some(out) = &args.json {
        vlnbound_io::write_json_atomic(out, &report)?;
    }
    Ok(())
}

/// A percentage with one decimal, `-` for NaN (a class without ground truth).
fn pct(v: f64) -> String {
    if v.is_nan() { "-".into() } else { format!("{:.1}", 100.0 * v) }
}

/// The report as a plain-text table: per class, then the overall row.
pub fn table(r: &PerceptionReport) -> String {
    let mut s = String::new();
    let c = &r.counts;
    let _ = writeln!(
        s,
        "{} scenes, {} points, {} GT instances ({} of at least the minimum size), {} predictions",
        c.scenes, c.points, c.gt_instances, c.gt_instances_evaluated, c.predictions
    );
    if let Some(inst) = &r.instance {
        let mode = if r.class_agnostic { " (class-agnostic)" } else { "" };
        let _ = writeln!(s, "\ninstance AP{mode}\n{:<24} {:>6} {:>6} {:>6}", "class", "AP", "AP50", "AP25");
        for k in &inst.classes {
            let _ = writeln!(s, "{:<24} {:>6} {:>6} {:>6}", k.name, pct(k.ap), pct(k.ap50), pct(k.ap25));
        }
        let _ = writeln!(s, "{:<24} {:>6} {:>6} {:>6}", "mean", pct(inst.ap), pct(inst.ap50), pct(inst.ap25));
    } else {
        let _ = writeln!(s, "\ninstance AP: no prediction carries a point mask");
    }
    if let Some(b) = &r.boxes {
        let _ = writeln!(s, "\nbox AP (axis-aligned)\n{:<24} {:>6} {:>6}", "class", "AP25", "AP50");
        for k in &b.classes {
            let _ = writeln!(s, "{:<24} {:>6} {:>6}", k.name, pct(k.ap25), pct(k.ap50));
        }
        let _ = writeln!(s, "{:<24} {:>6} {:>6}", "mean", pct(b.ap25), pct(b.ap50));
        let _ = writeln!(s, "instance box IoU (unmatched GT counts 0): {}", pct(b.instance_iou));
    } else {
        let _ = writeln!(s, "\nbox AP: the ground truth has no points");
    }
    s
}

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
    /// Measure on a data directory's annotated scan instead of the synthetic world.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Scan id (default: the synthetic world's first house, or 5q7pvUzZiYa with `--data`).
    #[arg(long)]
    pub scan: Option<String>,
    /// Viewpoints measured, spread evenly over the scan's viewpoint list.
    #[arg(long, default_value_t = 8)]
    pub viewpoints: usize,
    /// A TOML file holding the sensor settings (the keys of an experiment's `[sensor]` table).
    #[arg(long)]
    pub sensor: Option<PathBuf>,
    /// GT classes: the object table's raw names (`raw`, the ideal modules' labels) or mpcat40
    /// categories (`category`).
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
    scan: String,
    viewpoints: Vec<ViewpointCounts>,
    totals: ViewpointCounts,
    /// Detections whose label has no GT class, by label (left out of the predictions).
    unmapped_labels: std::collections::BTreeMap<String, usize>,
    /// Box AP averaged over the classes that have GT only (mmdet3d's mAP is NaN as soon as one
    /// predicted class has no GT, which an ideal set of sensor-invisible objects makes common).
    box_ap25_gt_classes: Option<f64>,
    box_ap50_gt_classes: Option<f64>,
    report: PerceptionReport,
    report_class_agnostic: PerceptionReport,
}

/// One scan to measure on: its geometry, object table and viewpoints.
struct MeasureScan {
    scene: vlnbound_sensor::SensorScene,
    table: vlnbound_core::ObjectTable,
    viewpoints: Vec<(String, nalgebra::Point3<f64>)>,
}

fn load_scan(a: &MeasureArgs) -> anyhow::Result<(String, MeasureScan)> {
    use anyhow::Context as _;
    if let Some(data) = &a.data {
        let scan = a.scan.clone().unwrap_or_else(|| "5q7pvUzZiYa".into());
        let (scene, table) = vlnbound_sensor::real::load_annotated_scene(data, &scan, true).with_context(|| {
            format!("scan `{scan}` has no geometry to render (only the annotated 5q7pvUzZiYa does)")
        })?;
        let graph = vlnbound_r2r::connectivity::load_graph(data, &scan)?;
        let viewpoints = (0..graph.len() as u32).map(|i| (graph.id(i).to_string(), graph.position(i))).collect();
        return Ok((scan, MeasureScan { scene, table, viewpoints }));
    }
    let config = vlnbound_synth::SynthConfig { seed: a.seed, houses: a.houses, ..Default::default() };
    let world = vlnbound_synth::World::generate(&config)?;
    let house = match &a.scan {
        Some(s) => world.house(s).with_context(|| {
            format!("scan `{s}` is not a house of the synthetic world (seed {}, {} houses)", a.seed, a.houses)
        })?,
        None => world.houses().first().context("the synthetic world has no house")?,
    };
    let viewpoints = house.viewpoints().iter().map(|v| (v.id.clone(), v.position_in_world)).collect();
    let scene = vlnbound_sensor::SensorScene::from_synth_house(house)?;
    Ok((house.scan().to_string(), MeasureScan { scene, table: house.objects().clone(), viewpoints }))
}

fn measure(a: MeasureArgs) -> anyhow::Result<()> {
    use anyhow::{Context as _, bail, ensure};
    use std::time::{Duration, Instant};
    use vlnbound_plugin_host::{ExecOptions, Executor, InstanceOptions, PluginPerception, SearchPath};
    use vlnbound_sensor::{ClassTable, ClassVocabulary, Sensor, SensorConfig};

    ensure!(a.timeout_s.is_finite() && a.timeout_s > 0.0, "--timeout-s must be a positive number of seconds");
    ensure!(a.voxel_m.is_finite() && a.voxel_m >= 0.0, "--voxel-m must be >= 0, got {}", a.voxel_m);
    ensure!(a.viewpoints > 0, "--viewpoints must be at least 1");
    let vocabulary = match a.classes.as_str() {
        "raw" => ClassVocabulary::RawName,
        "category" => ClassVocabulary::Category,
        other => bail!("--classes `{other}`: expected `raw` or `category`"),
    };
    // The plugin first: a bad name or bad parameters fail before any rendering.
    let params = vlnbound_plugin_host::params_from_toml_str(&a.plugin, &a.params)?;
    let library = SearchPath::standard(&a.plugin_dirs).find(&a.plugin)?;
    let name = library.name().to_string();
    let options = InstanceOptions { call_timeout: Duration::from_secs_f64(a.timeout_s), ..Default::default() };
    // Every call runs on the executor, so a hanging plugin is cut off by the watchdog.
    let exec = Executor::new(ExecOptions { workers: 1, ..ExecOptions::default() })?;
    let mut plugin = exec.run(move || PluginPerception::new(&library, &params, &options))??;
    let config = match &a.sensor {
        Some(p) => crate::cli::sensor::read_sensor_config(p)?,
        None => SensorConfig::default(),
    };
    let sensor = Sensor::new(config)?;
    let (scan, world) = load_scan(&a)?;
    ensure!(!world.viewpoints.is_empty(), "scan `{scan}` has no viewpoint");
    let classes = ClassTable::from_objects(&world.table, vocabulary);
    let n = a.viewpoints.min(world.viewpoints.len());
    let chosen: Vec<usize> = (0..n).map(|k| k * world.viewpoints.len() / n).collect();
    let voxel = (a.voxel_m > 0.0).then_some(a.voxel_m);
    let per_scene = match a.scope.as_str() {
        "viewpoint" => false,
        "scene" => true,
        other => bail!("--scope `{other}`: expected `viewpoint` or `scene`"),
    };
    let mut turns = Vec::new();
    let mut all_detections: Vec<vlnbound_core::Detection> = Vec::new();

    let (mut gt_scenes, mut pred_scenes, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    let mut unmapped_labels = std::collections::BTreeMap::new();
    let started = Instant::now();
    let mut phase = [Duration::ZERO; 4];
    for &i in &chosen {
        let (vp, position) = &world.viewpoints[i];
        let t0 = Instant::now();
        let mut turn = sensor.render_turn(&world.scene, &scan, vp, position)?;
        let t_render = Instant::now();
        let gt = vlnbound_sensor::gt_scene(vp, &vlnbound_sensor::fuse_turn(&turn, voxel)?, &classes)?;
        let t1 = Instant::now();
        let ctx = vlnbound_core::EpisodeContext {
            instr_id: "measure".into(),
            scan: scan.clone(),
            instruction: String::new(),
            start_viewpoint: vp.clone(),
            heading_rad: 0.0,
            seed: 0,
        };
        let input = vlnbound_core::PerceptionInput {
            scan: scan.clone(),
            viewpoint: vp.clone(),
            t: 0,
            position_in_world: *position,
            heading_rad: 0.0,
            ideal: world.table.visible_from(vp).cloned().collect(),
            // The scene scope fuses the turns afterwards and keeps them (their frames copied).
            frames: vlnbound_core::Frames::new(if per_scene {
                turn.frames.clone()
            } else {
                std::mem::take(&mut turn.frames)
            }),
        };
        let ideal_ids: Vec<String> = input.ideal.iter().map(|o| o.id.clone()).collect();
        let (returned, observed) = exec.run(move || {
            let observed = plugin.try_reset(&ctx).and_then(|()| plugin.try_observe(&input));
            (plugin, observed)
        })?;
        plugin = returned;
        let detections = observed.with_context(|| format!("plugin `{name}` at viewpoint `{vp}` of scan `{scan}`"))?;
        let t2 = Instant::now();
        let preds = vlnbound_sensor::predictions_from_detections(&detections.detections, &gt.scene, &classes);
        let evaluated = gt.instances.iter().filter(|(_, _, pts)| *pts >= a.min_points);
        let object_ids: Vec<&str> = evaluated.map(|&(_, o, _)| world.table.objects()[o as usize].id.as_str()).collect();
        let detected: std::collections::BTreeSet<&str> =
            detections.detections.iter().filter_map(|d| d.object_id.as_deref()).collect();
        counts.push(ViewpointCounts {
            viewpoint: vp.clone(),
            gt_instances: object_ids.len(),
            ideal: ideal_ids.len(),
            ideal_in_gt: object_ids.iter().filter(|id| ideal_ids.iter().any(|i| i == *id)).count(),
            detections: detections.detections.len(),
            detected_in_gt: object_ids.iter().filter(|id| detected.contains(*id)).count(),
            unmapped: preds.unmapped.values().sum(),
        });
        for (label, k) in preds.unmapped {
            *unmapped_labels.entry(label).or_insert(0) += k;
        }
        if per_scene {
            merge_by_object(&mut all_detections, detections.detections);
            turns.push(turn);
        } else {
            gt_scenes.push(gt.scene);
            pred_scenes.push(preds.scene);
        }
        phase[0] += t_render - t0;
        phase[1] += t1 - t_render;
        phase[2] += t2 - t1;
        phase[3] += t2.elapsed();
    }
    if per_scene {
        // One scene: every measured viewpoint's points fused, every detection against it.
        let gt = vlnbound_sensor::gt_scene(&scan, &vlnbound_sensor::fuse_turns(&turns, voxel)?, &classes)?;
        let preds = vlnbound_sensor::predictions_from_detections(&all_detections, &gt.scene, &classes);
        gt_scenes.push(gt.scene);
        pred_scenes.push(preds.scene);
    }
    let gt = GroundTruth { classes: classes.entries(), scenes: gt_scenes, source: format!("{scan} (fused)") };
    let preds = Predictions { scenes: pred_scenes, source: format!("plugin `{name}`") };
    let t_eval = Instant::now();
    let report = evaluate(&gt, &preds, &EvalOptions { class_agnostic: false, min_region_size: a.min_points })?;
    let report_class_agnostic =
        evaluate(&gt, &preds, &EvalOptions { class_agnostic: true, min_region_size: a.min_points })?;
    let eval_s = t_eval.elapsed().as_secs_f64();
    let per_vp = |d: Duration| 1e3 * d.as_secs_f64() / n as f64;
    eprintln!(
        "{n} viewpoints in {:.2} s; per viewpoint: render {:.1} ms, GT fusion {:.1} ms, plugin {:.1} ms, predictions {:.1} ms, evaluation {:.1} ms",
        started.elapsed().as_secs_f64(),
        per_vp(phase[0]),
        per_vp(phase[1]),
        per_vp(phase[2]),
        per_vp(phase[3]),
        1e3 * eval_s / n as f64
    );
    let gt_mean = |f: fn(&vlnbound_perception_eval::BoxClassAp) -> f64| {
        let v: Vec<f64> = report.boxes.as_ref()?.classes.iter().map(f).filter(|x| !x.is_nan()).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let mut totals = ViewpointCounts { viewpoint: "all".into(), ..Default::default() };
    for c in &counts {
        totals.gt_instances += c.gt_instances;
        totals.ideal += c.ideal;
        totals.ideal_in_gt += c.ideal_in_gt;
        totals.detections += c.detections;
        totals.detected_in_gt += c.detected_in_gt;
        totals.unmapped += c.unmapped;
    }
    let m = Measurement {
        plugin: name,
        scan,
        box_ap25_gt_classes: gt_mean(|c| c.ap25),
        box_ap50_gt_classes: gt_mean(|c| c.ap50),
        viewpoints: counts,
        totals,
        unmapped_labels,
        report,
        report_class_agnostic,
    };
    print_measurement(&m);
    if let Some(out) = &a.json {
        vlnbound_io::write_json_atomic(out, &m)?;
    }
    Ok(())
}

/// Adds `new` to `all`; a detection naming an object id already there replaces it only with a
/// higher score (an ideal module reports the same object at every viewpoint that sees it).
fn merge_by_object(all: &mut Vec<vlnbound_core::Detection>, new: Vec<vlnbound_core::Detection>) {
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
    println!("plugin `{}` on scan `{}`, {} viewpoints", m.plugin, m.scan, m.viewpoints.len());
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
