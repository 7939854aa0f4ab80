//! One module per subcommand; each owns its clap arguments and its `run` function.

pub mod config;
pub mod data;
pub mod eval;
pub mod measure;
pub mod perceive;
pub mod perception;
pub mod plugins;
pub mod report;
pub mod run;
pub mod scaffold;
pub mod sensor;
pub mod synth;
