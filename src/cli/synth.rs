//! `vlnbound synth`.

/// Arguments of `vlnbound synth`.
#[derive(clap::Args)]
pub struct SynthArgs {}

/// Runs `vlnbound synth`.
pub fn run(_args: SynthArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound synth` is not built yet")
}
