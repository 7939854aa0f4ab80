//! `vlnbound report`.

use std::path::PathBuf;

/// Arguments of `vlnbound report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// A run directory written by `vlnbound run` (or `merge`).
    pub run_dir: PathBuf,
    /// Where to write the report (default: `<run_dir>/report`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `vlnbound report`.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let files = vlnbound::report::write_report(&args.run_dir, args.out.as_deref())?;
    for f in &files.files {
        println!("{}", f.display());
    }
    Ok(())
}
