//! `vlnbound config`: check an experiment file, print its JSON Schema.

use std::path::PathBuf;

/// `vlnbound config` subcommands.
#[derive(clap::Subcommand)]
pub enum ConfigCommand {
    /// Parse and validate an experiment file; print the arms it expands to.
    Check {
        /// The experiment file.
        file: PathBuf,
        /// Only parse and validate the file; do not load the plugins to check their parameters.
        #[arg(long)]
        no_plugins: bool,
    },
    /// Print the JSON Schema of experiment files (for editors).
    Schema,
}

/// Runs `vlnbound config`.
pub fn run(cmd: ConfigCommand) -> anyhow::Result<()> {
    match cmd {
        ConfigCommand::Check { file, no_plugins } => {
            let exp = vlnbound::config::load(&file)?;
            if !no_plugins {
                // Loads every plugin and instantiates every module once, as a run would.
                vlnbound::run::modules::ModuleFactory::new(&exp)?;
            }
            println!(
                "{}: ok — experiment `{}`, {} arm(s) x {} seed(s)",
                file.display(),
                exp.name,
                exp.arms.len(),
                exp.seeds.len()
            );
            for a in &exp.arms {
                let stages: Vec<&str> = a.stages.iter().map(|s| s.plugin.as_str()).collect();
                println!("  {:<40} {}", a.name, stages.join(" -> "));
            }
            Ok(())
        }
        ConfigCommand::Schema => {
            println!("{}", serde_json::to_string_pretty(&vlnbound::config::json_schema())?);
            Ok(())
        }
    }
}
