//! `vlnbound data`: inspect a data directory.

use std::path::PathBuf;

use vlnbound_r2r::check::{CheckReport, Layout, check_data_dir};
use vlnbound_r2r::resolve_data_dir;

/// `vlnbound data` subcommands.
#[derive(clap::Subcommand)]
pub enum DataCommand {
    /// Verify a data directory and print counts; exits non-zero listing every problem.
    Check {
        /// Data directory (default: $VLNBOUND_DATA).
        #[arg(long)]
        data: Option<PathBuf>,
    },
}

/// Runs `vlnbound data`.
pub fn run(cmd: DataCommand) -> anyhow::Result<()> {
    match cmd {
        DataCommand::Check { data } => check(data),
    }
}

fn check(data: Option<PathBuf>) -> anyhow::Result<()> {
    let data_dir = resolve_data_dir(data.as_deref())?;
    let report = check_data_dir(&data_dir);
    print!("{}", counts(&report));
    if report.is_ok() {
        println!("ok: no problems found");
        return Ok(());
    }
    for p in &report.problems {
        eprintln!("problem: {p}");
    }
    anyhow::bail!("{}: {} problem(s) found", data_dir.display(), report.problems.len())
}

fn counts(report: &CheckReport) -> String {
    let c = &report.counts;
    let layout = match report.layout {
        Layout::Real => "real-data layout",
        Layout::OwnTables => "own object tables, as the synthetic world writes",
    };
    let mut out = format!("data directory {} ({layout})\n", report.data_dir.display());
    out.push_str(&format!("  scans                  {:>8}\n", c.scans));
    out.push_str(&format!("  viewpoints (included)  {:>8}\n", c.viewpoints));
    out.push_str(&format!("  edges                  {:>8}\n", c.edges));
    for (split, n) in &c.episodes {
        let paths = c.paths.get(split).copied().unwrap_or(0);
        let detours = c.detour_paths.get(split).copied().unwrap_or(0);
        out.push_str(&format!(
            "  episodes {split:<14}{n:>8}  ({paths} paths, {detours} longer than the shortest path)\n"
        ));
    }
    out.push_str(&format!("  object tables (R2R)    {:>8}\n", c.object_tables));
    out.push_str(&format!("  objects                {:>8}\n", c.objects));
    out.push_str(&format!(
        "  boxes annotated        {:>8}\n  boxes estimated        {:>8}\n  boxes synthetic        {:>8}\n",
        c.annotated_boxes, c.estimated_boxes, c.synthetic_boxes
    ));
    out
}
