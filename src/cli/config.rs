//! `vlnbound config`.

/// `vlnbound config` subcommands.
#[derive(clap::Subcommand)]
pub enum ConfigCommand {}

/// Runs `vlnbound config`.
pub fn run(cmd: ConfigCommand) -> anyhow::Result<()> {
    match cmd {}
}
