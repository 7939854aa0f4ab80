//! `vlnbound config`: check an experiment file, print its JSON Schema.

use std::path::PathBuf;

use vlnbound::analysis::planner::{arm_planner_labels, planners};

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
            let labels = arm_planner_labels(&exp);
            let pw = labels.iter().map(String::len).max().unwrap_or(7).max(7);
            println!("  {:<40} {:<pw$}  PERCEPTION", "ARM", "PLANNER");
            for (a, label) in exp.arms.iter().zip(&labels) {
                let stages: Vec<&str> = a.stages.iter().map(|s| s.plugin.as_str()).collect();
                println!("  {:<40} {label:<pw$}  {}", a.name, stages.join(" -> "));
            }
            // Parameters too long for the column, in full.
            for (label, params) in planners(&exp) {
                if let Some(p) = params.filter(|p| !label.ends_with(p.as_str())) {
                    println!("  planner `{label}`: {p}");
                }
            }
            Ok(())
        }
        ConfigCommand::Schema => {
            println!("{}", serde_json::to_string_pretty(&vlnbound::config::json_schema())?);
            Ok(())
        }
    }
}
