//! Where plugins are found: the directory of the executable, `VLNBOUND_PLUGIN_PATH`, and the
//! caller's `plugin_dirs` (from an experiment file), in that order; the first plugin of a name
//! wins, as on `PATH`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::process::{CommandSpec, PLUGIN_FILE_SUFFIX, plugin_file_name};
use crate::{HostError, PluginLibrary};

/// Environment variable with extra plugin directories, separated like `PATH` (`:` on Unix).
pub const PLUGIN_PATH_ENV: &str = "VLNBOUND_PLUGIN_PATH";

/// An ordered list of directories to search for plugin libraries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SearchPath {
    dirs: Vec<PathBuf>,
    /// How long a command plugin found here may take to answer hello and describe.
    describe_timeout: Duration,
}

/// A library file found on the search path, loaded or not.
#[derive(Debug)]
pub struct Found {
    /// The file.
    pub path: PathBuf,
    /// The loaded library, or why it is not a usable plugin.
    pub library: Result<PluginLibrary, HostError>,
}

impl SearchPath {
    /// The standard search path: the directory of the running executable, then each directory
    /// of [`PLUGIN_PATH_ENV`], then `plugin_dirs`.
    pub fn standard(plugin_dirs: &[PathBuf]) -> Self {
        let mut dirs = Vec::new();
        if let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
            dirs.push(dir);
        }
        if let Some(paths) = std::env::var_os(PLUGIN_PATH_ENV) {
            dirs.extend(std::env::split_paths(&paths).filter(|p| !p.as_os_str().is_empty()));
        }
        dirs.extend(plugin_dirs.iter().cloned());
        Self::from_dirs(dirs)
    }

    /// Exactly these directories, in order (duplicates removed).
    pub fn from_dirs(dirs: impl IntoIterator<Item = PathBuf>) -> Self {
        let mut unique: Vec<PathBuf> = Vec::new();
        for d in dirs {
            if !unique.contains(&d) {
                unique.push(d);
            }
        }
        Self { dirs: unique, describe_timeout: DESCRIBE_TIMEOUT }
    }

    /// The directories, in search order.
    pub fn dirs(&self) -> &[PathBuf] {
        &self.dirs
    }

    /// The same path, whose command plugins must answer hello and describe within `timeout`
    /// (a run's call deadline; a few seconds for a listing): a silent program is killed then,
    /// not after [`DESCRIBE_TIMEOUT`].
    pub fn with_describe_timeout(mut self, timeout: Duration) -> Self {
        self.describe_timeout = timeout;
        self
    }

    /// The deadline of a command plugin's hello and describe on this path.
    pub fn describe_timeout(&self) -> Duration {
        self.describe_timeout
    }

    /// Plugin files in the directories, in search order, sorted by name within a directory:
    /// libraries (`lib*.so`) and command plugins (`NAME.plugin.toml`). Missing directories are
    /// skipped.
    pub fn candidates(&self) -> Result<Vec<PathBuf>, HostError> {
        let mut out = Vec::new();
        for dir in &self.dirs {
            let entries = match std::fs::read_dir(dir) {
                Ok(e) => e,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(error) => return Err(HostError::Io { error, path: dir.clone() }),
            };
            let mut files: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && (crate::library::library_name(p).is_some() || plugin_file_name(p).is_some()))
                .collect();
            files.sort();
            out.extend(files);
        }
        Ok(out)
    }

    /// Loads every candidate (to read its manifest; a command plugin is started for it).
    pub fn discover(&self) -> Result<Vec<Found>, HostError> {
        Ok(self
            .candidates()?
            .into_iter()
            .map(|path| Found { library: open_within(&path, self.describe_timeout), path })
            .collect())
    }

    /// The plugin named `name_or_path`: a path (it contains a separator or ends with the
    /// library suffix or `.plugin.toml`) is opened directly; a name is the first plugin whose
    /// manifest has that name. A command plugin's file must carry its name
    /// (`NAME.plugin.toml`), so finding a name starts only that command. Plugins that fail to
    /// load are skipped (`vlnbound plugins list` shows why).
    pub fn find(&self, name_or_path: &str) -> Result<PluginLibrary, HostError> {
        if is_path(name_or_path) {
            return open_within(Path::new(name_or_path), self.describe_timeout);
        }
        for path in self.candidates()? {
            let named = plugin_file_name(&path).is_none_or(|n| n == name_or_path);
            let opened = named.then(|| open_within(&path, self.describe_timeout).ok()).flatten();
            if let Some(lib) = opened.filter(|l| l.name() == name_or_path) {
                return Ok(lib);
            }
        }
        let searched = self.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(":");
        Err(HostError::NotFound { plugin: name_or_path.into(), searched })
    }
}

/// How long describing a command plugin may take (an interpreter starting and importing).
pub const DESCRIBE_TIMEOUT: Duration = Duration::from_secs(60);

/// Opens a plugin file: a library, or a command plugin's `NAME.plugin.toml` (given
/// [`DESCRIBE_TIMEOUT`] to answer).
pub fn open(path: &Path) -> Result<PluginLibrary, HostError> {
    open_within(path, DESCRIBE_TIMEOUT)
}

/// [`open`], a command plugin given `describe_timeout` to answer hello and describe.
pub fn open_within(path: &Path, describe_timeout: Duration) -> Result<PluginLibrary, HostError> {
    match plugin_file_name(path) {
        Some(name) => PluginLibrary::from_command(CommandSpec::from_file(path)?, Some(name), describe_timeout),
        None => PluginLibrary::load(path),
    }
}

fn is_path(s: &str) -> bool {
    s.contains(std::path::MAIN_SEPARATOR)
        || s.contains('/')
        || s.ends_with(std::env::consts::DLL_SUFFIX)
        || s.ends_with(PLUGIN_FILE_SUFFIX)
}
