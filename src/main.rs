//! The `vlnbound` command line: evaluation, data checks, plugins, the synthetic world,
//! experiment runs and reports.

mod cli;

use clap::{Parser, Subcommand};
use vlnbound::exit;

/// How good must 3D perception be for a zero-shot VLN agent to succeed?
#[derive(Parser)]
#[command(name = "vlnbound", version, about, long_about = None)]
struct Cli {
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `vlnbound=debug`.
    #[arg(long, global = true, default_value = "warn", env = "VLNBOUND_LOG")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Score R2R predictions exactly as the official evaluation does.
    Eval(cli::eval::EvalArgs),
    /// Inspect a data directory.
    #[command(subcommand)]
    Data(cli::data::DataCommand),
    /// Discover and inspect plugins.
    #[command(subcommand)]
    Plugins(cli::plugins::PluginsCommand),
    /// Run one perception plugin at one viewpoint and print the observation as JSON.
    Perceive(cli::perceive::PerceiveArgs),
    /// Perception metrics (instance AP, box AP, instance IoU) as mmdetection3d computes them.
    #[command(subcommand)]
    Perception(cli::perception::PerceptionCommand),
    /// The ray-cast RGB-D sensor: render a viewpoint's frames to PNG and NPZ.
    #[command(subcommand)]
    Sensor(cli::sensor::SensorCommand),
    /// Generate (or draw) the synthetic world.
    Synth(cli::synth::SynthArgs),
    /// Run an experiment file.
    Run(cli::run::RunArgs),
    /// Join the results of shard directories.
    Merge(cli::run::MergeArgs),
    /// Write the report (Markdown, CSV, JSON, plots) of a run directory.
    Report(cli::report::ReportArgs),
    /// Experiment-file tools.
    #[command(subcommand)]
    Config(cli::config::ConfigCommand),
    /// Serve one plugin library over the process protocol (what `isolation = "process"`
    /// starts; not for direct use).
    #[command(hide = true)]
    PluginWorker {
        /// The plugin library.
        library: std::path::PathBuf,
    },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let filter =
        tracing_subscriber::EnvFilter::try_new(&cli.log).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).init();
    if let Command::PluginWorker { library } = &cli.command {
        // The worker's stdout is the protocol: nothing else may print there.
        return std::process::ExitCode::from(vlnbound_plugin_host::process::worker::serve(library).clamp(0, 255) as u8);
    }
    let result = match cli.command {
        Command::Eval(a) => cli::eval::run(a),
        Command::Data(c) => cli::data::run(c),
        Command::Plugins(c) => cli::plugins::run(c),
        Command::Perceive(a) => cli::perceive::run(a),
        Command::Perception(c) => cli::perception::run(c),
        Command::Sensor(c) => cli::sensor::run(c),
        Command::Synth(a) => cli::synth::run(a),
        Command::Run(a) => cli::run::run(a),
        Command::Merge(a) => cli::run::merge(a),
        Command::Report(a) => cli::report::run(a),
        Command::Config(c) => cli::config::run(c),
        Command::PluginWorker { .. } => Ok(()),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // The one documented set of codes: `vlnbound::exit`.
            let code = e.downcast_ref::<vlnbound::exit::ArmsFailed>().map_or(exit::ERROR, |f| f.code());
            std::process::ExitCode::from(code)
        }
    }
}
