//! `vlnbound plugins new`: a plugin project outside the repository that builds against the SDK
//! alone, passes its own tests, and comes with an experiment file that runs it.
//!
//! Templates live in `templates/plugin-rust/` and `templates/plugin-python/` (embedded here, so
//! the binary needs no checkout to scaffold); `{{name}}`, `{{crate}}`, `{{kind}}`,
//! `{{sdk_path}}`, `{{sdk_version}}` and `{{arms}}` are filled in. A Rust project's SDK is a
//! path dependency on this checkout's `plugins/sdk` (a git tag is given in a comment for
//! elsewhere), and vlnbound's `Cargo.lock` is copied, so the project resolves the versions
//! vlnbound was tested with, offline. A Python project imports `vlnbound_plugin`, installed
//! with pip from `plugins/sdk-python` (or, not installed, found in this checkout).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// The kinds a plugin can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Detections at a viewpoint (a detector, a simulated error model).
    Perception,
    /// The slow planner's decisions.
    Planner,
    /// The fast navigator's moves.
    Navigator,
    /// Labels onto the navigation vocabulary.
    Vocabulary,
}

/// The languages a plugin can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Lang {
    /// A Rust cdylib against the SDK.
    Rust,
    /// A Python program speaking the process protocol through the Python SDK.
    Python,
}

const CARGO_TOML: &str = include_str!("../../templates/plugin-rust/Cargo.toml.in");
const EXPERIMENT: &str = include_str!("../../templates/plugin-rust/experiment.toml.in");
const README: &str = include_str!("../../templates/plugin-rust/README.md.in");
const PY_PLUGIN_FILE: &str = include_str!("../../templates/plugin-python/plugin.toml.in");
const PY_EXPERIMENT: &str = include_str!("../../templates/plugin-python/experiment.toml.in");
const PY_README: &str = include_str!("../../templates/plugin-python/README.md.in");

/// How a Python project's experiment names its plugin.
const PY_COMMAND: &str = r#"command = ["python3", "plugin.py"]"#;

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Perception => "perception",
            Kind::Planner => "planner",
            Kind::Navigator => "navigator",
            Kind::Vocabulary => "vocabulary",
        }
    }

    fn lib(self) -> &'static str {
        match self {
            Kind::Perception => include_str!("../../templates/plugin-rust/perception.rs"),
            Kind::Planner => include_str!("../../templates/plugin-rust/planner.rs"),
            Kind::Navigator => include_str!("../../templates/plugin-rust/navigator.rs"),
            Kind::Vocabulary => include_str!("../../templates/plugin-rust/vocabulary.rs"),
        }
    }

    /// The module and its test of a Python project.
    fn python(self) -> (&'static str, &'static str) {
        match self {
            Kind::Perception => (
                include_str!("../../templates/plugin-python/perception.py"),
                include_str!("../../templates/plugin-python/test_perception.py"),
            ),
            Kind::Planner => (
                include_str!("../../templates/plugin-python/planner.py"),
                include_str!("../../templates/plugin-python/test_planner.py"),
            ),
            Kind::Navigator => (
                include_str!("../../templates/plugin-python/navigator.py"),
                include_str!("../../templates/plugin-python/test_navigator.py"),
            ),
            Kind::Vocabulary => (
                include_str!("../../templates/plugin-python/vocabulary.py"),
                include_str!("../../templates/plugin-python/test_vocabulary.py"),
            ),
        }
    }

    /// The experiment's arms (and module tables) that run a plugin of this kind, named by
    /// `module` (`plugin = "name"`, or a Python project's command).
    fn arms(self, name: &str, module: &str) -> String {
        let ideal = "[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n";
        match self {
            Kind::Perception => format!(
                "\n# The ideal bound, then the plugin, on the same episodes.\n[[arms]]\nname = \"ideal\"\n{ideal}\n\
                 [[arms]]\nname = \"{name}\"\nrole = \"real\"\n[[arms.perception]]\n{module}\n"
            ),
            Kind::Planner => format!(
                "\n# The built-in landmark planner, then the plugin, on the same episodes.\n[[arms]]\nname = \"landmark\"\n\
                 {ideal}\n[[arms]]\nname = \"{name}\"\nplanner = {{ {module} }}\n{ideal}"
            ),
            Kind::Navigator => format!(
                "\n# A navigator serves every arm of an experiment.\n[navigator]\n{module}\n\n\
                 [[arms]]\nname = \"ideal\"\n{ideal}"
            ),
            Kind::Vocabulary => format!(
                "\n# The plugin maps this arm's detections; instruction words keep the experiment's mapper.\n\
                 [[arms]]\nname = \"{name}\"\nvocabulary = {{ {module} }}\n{ideal}"
            ),
        }
    }
}

/// Writes a new plugin project `name` of `kind` into `out` (default `./name`); returns the
/// directory.
pub fn new_plugin(name: &str, kind: Kind, lang: Lang, out: Option<&Path>) -> anyhow::Result<PathBuf> {
    let valid = name.len() <= 64
        && name.starts_with(|c: char| c.is_ascii_lowercase())
        && name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        && !name.ends_with('-');
    if !valid {
        bail!("plugin name `{name}`: expected lower-case letters, digits and `-`, starting with a letter");
    }
    let dir = out.map_or_else(|| PathBuf::from(name), Path::to_path_buf);
    if dir.exists()
        && std::fs::read_dir(&dir).with_context(|| format!("cannot read {}", dir.display()))?.next().is_some()
    {
        bail!("{}: exists and is not empty; choose another --out", dir.display());
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (sdk, sdk_marker) = match lang {
        Lang::Rust => (repo.join("plugins/sdk"), "Cargo.toml"),
        Lang::Python => (repo.join("plugins/sdk-python"), "pyproject.toml"),
    };
    if !sdk.join(sdk_marker).is_file() {
        bail!(
            "{}: the SDK is not there (this vlnbound was built from a checkout that moved); \
             scaffold with a vlnbound built from the checkout whose SDK you want",
            sdk.display()
        );
    }
    let crate_name = name.replace('-', "_");
    let module = match lang {
        Lang::Rust => format!("plugin = \"{name}\""),
        Lang::Python => PY_COMMAND.to_string(),
    };
    let fill = |t: &str| {
        t.replace("{{name}}", name)
            .replace("{{crate}}", &crate_name)
            .replace("{{kind}}", kind.name())
            .replace("{{sdk_path}}", &sdk.display().to_string())
            .replace("{{sdk_version}}", env!("CARGO_PKG_VERSION"))
            .replace("{{arms}}", &kind.arms(name, &module))
    };
    let write = |rel: &str, text: String| -> anyhow::Result<()> {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).with_context(|| format!("cannot write {}", parent.display()))?;
        }
        vlnbound_io::write_atomic(&path, text.as_bytes())?;
        Ok(())
    };
    if lang == Lang::Python {
        let (module, test) = kind.python();
        write("plugin.py", fill(module))?;
        write("test_plugin.py", fill(test))?;
        write(&format!("{name}.plugin.toml"), fill(PY_PLUGIN_FILE))?;
        write("experiment.toml", fill(PY_EXPERIMENT))?;
        write("README.md", fill(PY_README))?;
        write(".gitignore", "__pycache__/\n/runs\n".into())?;
        return Ok(dir);
    }
    write("Cargo.toml", fill(CARGO_TOML))?;
    write("src/lib.rs", fill(kind.lib()))?;
    write("experiment.toml", fill(EXPERIMENT))?;
    write("README.md", fill(README))?;
    write(".gitignore", "/target\n/runs\n".into())?;
    // vlnbound's lockfile: the versions it was tested with, resolvable offline; cargo drops
    // what the plugin does not use on its first build.
    if let Ok(lock) = std::fs::read_to_string(repo.join("Cargo.lock")) {
        write("Cargo.lock", lock)?;
    }
    Ok(dir)
}
