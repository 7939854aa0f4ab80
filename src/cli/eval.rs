//! `vlnbound eval`.

use std::path::PathBuf;

/// Arguments of `vlnbound eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Split to score against.
    #[arg(long, default_value = "val_unseen")]
    pub split: String,
    /// Predictions in the R2R submission format.
    #[arg(long)]
    pub preds: PathBuf,
    /// Data directory (default: $VLNBOUND_DATA).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Write per-episode and summary JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Runs `vlnbound eval`.
pub fn run(_args: EvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound eval` is not built yet")
}
