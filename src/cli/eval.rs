//! `vlnbound eval`: score an R2R submission exactly as the official evaluation does.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use vlnbound_core::Split;
use vlnbound_core::metrics::Summary;
use vlnbound_r2r::evaluate::{EpisodeResult, Evaluation, Ignored};
use vlnbound_r2r::{Dataset, R2rError, evaluate, read_submission, resolve_data_dir};

/// Arguments of `vlnbound eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Split to score against (train, val_seen, val_unseen; test has no goals).
    #[arg(long, default_value = "val_unseen")]
    pub split: String,
    /// Predictions in the R2R submission format.
    #[arg(long)]
    pub preds: PathBuf,
    /// Data directory (default: $VLNBOUND_DATA).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Write per-episode and summary JSON here (atomically).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The `--json` output.
#[derive(Serialize)]
struct EvalOutput<'a> {
    split: Split,
    preds: &'a Path,
    data_dir: &'a Path,
    summary: &'a Summary,
    ignored_unknown: &'a Ignored,
    ignored_duplicates: &'a Ignored,
    unscored_instructions: usize,
    episodes: &'a [EpisodeResult],
}

/// Runs `vlnbound eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let split: Split = args.split.parse()?;
    if split == Split::Test {
        return Err(R2rError::NoGoals { split: split.to_string() }.into());
    }
    let data_dir = resolve_data_dir(args.data.as_deref())?;
    // The submission is read while the split and its graphs load.
    let (dataset, submission) = std::thread::scope(|s| {
        let reading = s.spawn(|| read_submission(&args.preds));
        let dataset = Dataset::load(&data_dir, split);
        let submission = reading.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        (dataset, submission)
    });
    let (dataset, submission) = (dataset?, submission?);
    let evaluation = evaluate(&dataset, &args.preds, &submission)?;
    warn_ignored(&evaluation, &args.preds);
    print!("{}", table(&evaluation, &args.preds));
    if let Some(out) = &args.json {
        let output = EvalOutput {
            split,
            preds: &args.preds,
            data_dir: &data_dir,
            summary: &evaluation.summary,
            ignored_unknown: &evaluation.ignored_unknown,
            ignored_duplicates: &evaluation.ignored_duplicates,
            unscored_instructions: evaluation.unscored_instructions,
            episodes: &evaluation.episodes,
        };
        vlnbound_io::write_json_atomic(out, &output).with_context(|| "writing the --json output")?;
    }
    // The process ends here: freeing thousands of small allocations would only cost time.
    std::mem::forget(evaluation);
    std::mem::forget(submission);
    std::mem::forget(dataset);
    Ok(())
}

fn warn_ignored(evaluation: &Evaluation, preds: &Path) {
    let e = evaluation;
    if e.ignored_unknown.count > 0 {
        eprintln!(
            "warning: {}: ignored {} entries whose instr_id is not a scored instruction of {} (e.g. {})",
            preds.display(),
            e.ignored_unknown.count,
            e.split,
            e.ignored_unknown.examples.join(", ")
        );
    }
    if e.ignored_duplicates.count > 0 {
        eprintln!(
            "warning: {}: ignored {} repeated entries (the first entry of an instr_id is scored), e.g. {}",
            preds.display(),
            e.ignored_duplicates.count,
            e.ignored_duplicates.examples.join(", ")
        );
    }
    if e.unscored_instructions > 0 {
        eprintln!(
            "note: {} has {} instructions beyond the third of their path; the official evaluation does not score them",
            e.split, e.unscored_instructions
        );
    }
}

/// The printed table: rates x100, distances in metres.
fn table(evaluation: &Evaluation, preds: &Path) -> String {
    let s = &evaluation.summary;
    let pct = |v: f64| format!("{:.2}", 100.0 * v);
    let m = |v: f64| format!("{v:.3}");
    let rows = [
        ("SR (%)", pct(s.sr)),
        ("OSR (%)", pct(s.osr)),
        ("SPL (%)", pct(s.spl)),
        ("NE (m)", m(s.nav_error_m)),
        ("oracle error (m)", m(s.oracle_error_m)),
        ("TL (m)", m(s.trajectory_length_m)),
        ("nDTW (%)", pct(s.ndtw)),
        ("SDTW (%)", pct(s.sdtw)),
        ("CLS (%)", pct(s.cls)),
        ("steps", format!("{:.2}", s.steps)),
        ("episodes", s.episodes.to_string()),
    ];
    let mut out = format!("{} on {}\n", preds.display(), evaluation.split);
    for (name, value) in rows {
        out.push_str(&format!("  {name:<18}{value:>10}\n"));
    }
    out.push_str(&format!("  SR 95% CI: [{}, {}] (Wilson)\n", pct(s.sr_ci95.0), pct(s.sr_ci95.1)));
    out
}
