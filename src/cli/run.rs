//! `vlnbound run` and `vlnbound merge`.

/// Arguments of `vlnbound run`.
#[derive(clap::Args)]
pub struct RunArgs {}

/// Arguments of `vlnbound merge`.
#[derive(clap::Args)]
pub struct MergeArgs {}

/// Runs `vlnbound run`.
pub fn run(_args: RunArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound run` is not built yet")
}

/// Runs `vlnbound merge`.
pub fn merge(_args: MergeArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound merge` is not built yet")
}
