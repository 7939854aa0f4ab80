//! `vlnbound report`.

/// Arguments of `vlnbound report`.
#[derive(clap::Args)]
pub struct ReportArgs {}

/// Runs `vlnbound report`.
pub fn run(_args: ReportArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound report` is not built yet")
}
