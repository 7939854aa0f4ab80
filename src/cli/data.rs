//! `vlnbound data`.

use std::path::PathBuf;

/// `vlnbound data` subcommands.
#[derive(clap::Subcommand)]
pub enum DataCommand {
    /// Verify a data directory and print counts.
    Check {
        /// Data directory (default: $VLNBOUND_DATA).
        #[arg(long)]
        data: Option<PathBuf>,
    },
}

/// Runs `vlnbound data`.
pub fn run(_cmd: DataCommand) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound data check` is not built yet")
}
