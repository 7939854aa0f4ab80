//! What starts a plugin process: a command (a `NAME.plugin.toml` file, or `command = [...]` in an
//! experiment), or the host's worker loading an isolated library.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use vlnbound_plugin_sdk::process::Encoding;

use crate::HostError;

/// The suffix of a command plugin's file on the plugin path.
pub const PLUGIN_FILE_SUFFIX: &str = ".plugin.toml";

/// A plugin that is a program: its command line, working directory and extra environment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandSpec {
    /// Program and arguments; a relative program path containing `/` is resolved against `cwd`.
    pub argv: Vec<String>,
    /// Working directory of the process (the directory of the file that declared it).
    pub cwd: PathBuf,
    /// Extra environment variables.
    pub env: BTreeMap<String, String>,
    /// The file that declared it (a `.plugin.toml`, or the experiment).
    pub declared_in: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPluginFile {
    command: Vec<String>,
    #[serde(default)]
    env: BTreeMap<String, String>,
}

impl CommandSpec {
    /// A command declared in file `declared_in` (relative paths are relative to its directory).
    pub fn new(argv: Vec<String>, declared_in: &Path) -> Result<Self, HostError> {
        if argv.first().is_none_or(|p| p.trim().is_empty()) {
            return Err(HostError::BadPluginFile {
                path: declared_in.to_path_buf(),
                detail: "`command` must name a program: `command = [\"python3\", \"plugin.py\"]`".into(),
            });
        }
        let cwd = declared_in.parent().map(Path::to_path_buf).unwrap_or_default();
        let cwd = if cwd.as_os_str().is_empty() { PathBuf::from(".") } else { cwd };
        Ok(Self { argv, cwd, env: BTreeMap::new(), declared_in: declared_in.to_path_buf() })
    }

    /// Reads a `NAME.plugin.toml` file.
    pub fn from_file(path: &Path) -> Result<Self, HostError> {
        let bad = |detail: String| HostError::BadPluginFile { path: path.to_path_buf(), detail };
        let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
        let raw: RawPluginFile = toml::from_str(&text).map_err(|e| bad(e.to_string().trim_end().to_string()))?;
        let mut spec = Self::new(raw.command, path)?;
        spec.env = raw.env;
        Ok(spec)
    }

    /// The command line as one string, for messages.
    pub fn command_line(&self) -> String {
        self.argv.join(" ")
    }
}

/// The name a plugin file promises (`NAME` of `NAME.plugin.toml`), if `path` is one.
pub fn plugin_file_name(path: &Path) -> Option<&str> {
    let file = path.file_name()?.to_str()?;
    file.strip_suffix(PLUGIN_FILE_SUFFIX).filter(|n| !n.is_empty())
}

/// A process to start.
#[derive(Debug, Clone)]
pub(crate) struct Launch {
    pub(crate) program: PathBuf,
    pub(crate) args: Vec<std::ffi::OsString>,
    pub(crate) cwd: PathBuf,
    pub(crate) env: BTreeMap<String, String>,
    pub(crate) memory_limit_bytes: Option<u64>,
    /// What the host offers in its hello.
    pub(crate) encodings: Vec<Encoding>,
}

impl Launch {
    /// The launch of a command plugin.
    pub(crate) fn command(spec: &CommandSpec, memory_limit_bytes: Option<u64>) -> Self {
        let program = PathBuf::from(&spec.argv[0]);
        // std leaves a relative program with a directory part ambiguous under `current_dir`.
        let program =
            if program.is_relative() && spec.argv[0].contains('/') { spec.cwd.join(program) } else { program };
        Self {
            program,
            args: spec.argv[1..].iter().map(Into::into).collect(),
            cwd: spec.cwd.clone(),
            env: spec.env.clone(),
            memory_limit_bytes,
            encodings: vec![Encoding::Json, Encoding::Postcard],
        }
    }

    /// The launch of the worker that loads library `library` (`worker`: its program and leading
    /// arguments).
    pub(crate) fn worker(worker: &[std::ffi::OsString], library: &Path, memory_limit_bytes: Option<u64>) -> Self {
        let mut args: Vec<std::ffi::OsString> = worker[1..].to_vec();
        args.push(library.as_os_str().to_owned());
        Self {
            program: PathBuf::from(&worker[0]),
            args,
            cwd: std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
            env: BTreeMap::new(),
            memory_limit_bytes,
            encodings: vec![Encoding::Postcard],
        }
    }

    /// The command line, for messages.
    pub(crate) fn command_line(&self) -> String {
        std::iter::once(self.program.display().to_string())
            .chain(self.args.iter().map(|a| a.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(" ")
    }
}
