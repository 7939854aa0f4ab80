//! `vlnbound plugins`.

/// `vlnbound plugins` subcommands.
#[derive(clap::Subcommand)]
pub enum PluginsCommand {
    /// List the plugins found on the search path.
    List,
}

/// Runs `vlnbound plugins`.
pub fn run(_cmd: PluginsCommand) -> anyhow::Result<()> {
    anyhow::bail!("`vlnbound plugins` is not built yet")
}
