//! `vlnbound perceive`.

/// Arguments of `vlnbound perceive`.
#[derive(clap::Args)]
pub struct PerceiveArgs {}

/// Runs `vlnbound perceive`.
pub fn run(_args: PerceiveArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound perceive` is not built yet")
}
