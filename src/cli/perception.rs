//! `vlnbound perception eval`: perception metrics of a detector's output against ground truth,
//! exactly as mmdetection3d computes them (see `perception-eval/README.md` for the files).
//!
//! `vlnbound perception measure`: the same metrics for a perception plugin run on rendered
//! viewpoints, against ground truth fused from the sensor's instance images (one GT scene per
//! viewpoint; fusion, class table and the mask-from-box rule: `adapters/sensor/src/ground_truth.rs`).

use std::fmt::Write as _;
use std::path::PathBuf;

use vlnbound_perception_eval::{EvalOptions, GroundTruth, PerceptionReport, Predictions, evaluate};

pub use super::measure::MeasureArgs;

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
        PerceptionCommand::Measure(args) => super::measure::measure(args),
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
pub(super) fn pct(v: f64) -> String {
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
