//! `vlnbound run` and `vlnbound merge`.

use std::path::PathBuf;

use anyhow::Context;
use vlnbound::run::{RunOptions, Shard};

/// Arguments of `vlnbound run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The experiment file (TOML).
    pub file: PathBuf,
    /// Continue the run directory, skipping finished episodes.
    #[arg(long)]
    pub resume: bool,
    /// Run only the deterministic slice `i/n` of the episodes, into `<output_dir>/shard-i-of-n`
    /// (with `--out D`: into D itself).
    #[arg(long)]
    pub shard: Option<Shard>,
    /// Data directory for R2R datasets (default: the file's, else $VLNBOUND_DATA).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output directory (default: the file's `output_dir`, else runs/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads, at least 1 (default: the file's, else all cores).
    #[arg(long, value_parser = at_least_one)]
    pub workers: Option<usize>,
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
    /// Exit with code 3 (after writing every output) when more than this share of an arm's
    /// episode runs failed.
    #[arg(long, default_value_t = vlnbound::exit::DEFAULT_MAX_FAILED_SHARE, value_parser = share)]
    pub max_failed_share: f64,
}

/// Arguments of `vlnbound merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Shard directories written by `vlnbound run --shard i/n`.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Where to write the merged run.
    #[arg(long)]
    pub out: PathBuf,
    /// As for `run`: exit with code 3 when more than this share of an arm's runs failed.
    #[arg(long, default_value_t = vlnbound::exit::DEFAULT_MAX_FAILED_SHARE, value_parser = share)]
    pub max_failed_share: f64,
}

/// `--workers`: the rule of `experiment.workers`, at least 1 (issue 25: the command line took
/// 0 where the file refused it).
fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("expected at least 1 worker, got `{text}`")),
    }
}

fn share(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a share in [0, 1], got `{text}`")),
    }
}

/// Runs `vlnbound run`.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let exp = vlnbound::config::load(&args.file)?;
    let opts = RunOptions {
        resume: args.resume,
        shard: args.shard,
        data_dir: args.data,
        output_dir: args.out,
        workers: args.workers,
        quiet: args.quiet,
    };
    let report = vlnbound::run::run(&exp, &opts).with_context(|| format!("running {}", args.file.display()))?;
    print!("{}", vlnbound::report::table(&report.analysis));
    eprintln!(
        "{}: {} episode runs ({} new, {} resumed, {} failed) in {:.2} s ({:.2} s of episodes)",
        report.dir.display(),
        report.ran + report.skipped,
        report.ran,
        report.skipped,
        report.failed,
        report.wall_s,
        report.episodes_s
    );
    match vlnbound::exit::ArmsFailed::check(report.arm_failures, args.max_failed_share) {
        Some(failed) => Err(failed.into()),
        None => Ok(()),
    }
}

/// Runs `vlnbound merge`.
pub fn merge(args: MergeArgs) -> anyhow::Result<()> {
    let (analysis, arm_failures) = vlnbound::run::merge(&args.shards, &args.out)?;
    print!("{}", vlnbound::report::table(&analysis));
    eprintln!("merged {} shard(s) into {}", args.shards.len(), args.out.display());
    match vlnbound::exit::ArmsFailed::check(arm_failures, args.max_failed_share) {
        Some(failed) => Err(failed.into()),
        None => Ok(()),
    }
}
