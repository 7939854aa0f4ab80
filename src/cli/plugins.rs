//! `vlnbound plugins`: list the plugins on the search path, and run the conformance suite.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context as _;
use nalgebra::Point3;
use std::collections::BTreeMap;
use std::sync::Arc;

use vlnbound::run::frames::SensorFrames;
use vlnbound_plugin_host::conformance::{CheckFrames, CheckOptions, Scene, check_perception};
use vlnbound_plugin_host::{Isolation, PluginLibrary, SearchPath, params_from_toml_str};
use vlnbound_r2r::resolve_data_dir;
use vlnbound_sensor::{Level, SensorConfig, SensorScene};

/// `vlnbound plugins` subcommands.
#[derive(clap::Subcommand)]
pub enum PluginsCommand {
    /// List the plugins found on the search path: the executable's directory, then
    /// $VLNBOUND_PLUGIN_PATH (colon-separated), then every --plugin-dir.
    List {
        /// Also show each plugin's description, SDK version, features and parameters.
        #[arg(long, short)]
        verbose: bool,
        /// Also list the workspace's test fixtures (the misbehaving plugins of
        /// `plugins/fixtures/`, hidden by default).
        #[arg(long)]
        all: bool,
        /// Extra plugin directory (repeatable), searched last.
        #[arg(long = "plugin-dir")]
        plugin_dirs: Vec<PathBuf>,
        /// Seconds a command plugin may take to answer hello and describe before it is listed
        /// as silent (a listing should not wait a minute for one broken plugin).
        #[arg(long, default_value_t = 5.0, value_parser = positive_seconds)]
        describe_timeout_s: f64,
    },
    /// Run the conformance suite on a perception plugin (by manifest name or library path);
    /// exits non-zero if a check fails.
    Check {
        /// Plugin name (as listed) or path to its library.
        plugin: String,
        /// The plugin's parameters as TOML, e.g. 'k = 5, categories = ["door"]'.
        #[arg(long, default_value = "")]
        params: String,
        /// Number of timed observe calls.
        #[arg(long, default_value_t = 200)]
        calls: usize,
        /// Per-call deadline, seconds (a command plugin's hello and describe included).
        #[arg(long, default_value_t = 10.0, value_parser = positive_seconds)]
        timeout_s: f64,
        /// Observe this scan of the data directory instead of the built-in room.
        #[arg(long)]
        scan: Option<String>,
        /// Data directory for --scan (default: $VLNBOUND_DATA); the synthetic world works too.
        #[arg(long, requires = "scan")]
        data: Option<PathBuf>,
        /// Where the library's instances run: `in-process`, or `process` (a worker child, as
        /// `isolation = "process"` in an experiment). A command always runs in a process.
        #[arg(long, default_value = "in-process", value_parser = ["in-process", "process"])]
        isolation: String,
        /// The plugin process's address-space limit, MiB (with `--isolation process` or a command).
        #[arg(long)]
        memory_limit_mb: Option<u64>,
        /// Extra plugin directory (repeatable), searched last.
        #[arg(long = "plugin-dir")]
        plugin_dirs: Vec<PathBuf>,
    },
    /// Write a new plugin project (outside this repository) that builds against the SDK,
    /// passes its own tests and comes with an experiment file that runs it.
    New {
        /// The plugin's name (lower case, digits, `-`): its manifest name (and a Rust crate's name).
        name: String,
        /// What kind of module it is.
        #[arg(long, value_enum)]
        kind: super::scaffold::Kind,
        /// The language it is written in.
        #[arg(long, value_enum, default_value = "rust")]
        lang: super::scaffold::Lang,
        /// Where to write it (default: ./NAME); must not exist or be empty.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// A positive, finite number of seconds.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 86_400.0 => Ok(v),
        _ => Err(format!("expected seconds in (0, 86400), got `{text}`")),
    }
}

/// Runs `vlnbound plugins`.
pub fn run(cmd: PluginsCommand) -> anyhow::Result<()> {
    match cmd {
        PluginsCommand::List { verbose, all, plugin_dirs, describe_timeout_s } => {
            let search =
                SearchPath::standard(&plugin_dirs).with_describe_timeout(Duration::from_secs_f64(describe_timeout_s));
            list(&search, verbose, all)
        }
        PluginsCommand::New { name, kind, lang, out } => {
            let dir = super::scaffold::new_plugin(&name, kind, lang, out.as_deref())?;
            println!("{}", dir.display());
            let next = match lang {
                super::scaffold::Lang::Rust => "cargo test && cargo build --release && vlnbound run experiment.toml",
                super::scaffold::Lang::Python => "python3 -m unittest && vlnbound run experiment.toml",
            };
            eprintln!("wrote the plugin project `{name}`; next: cd {} && {next}", dir.display());
            Ok(())
        }
        PluginsCommand::Check {
            plugin,
            params,
            calls,
            timeout_s,
            scan,
            data,
            isolation,
            memory_limit_mb,
            plugin_dirs,
        } => {
            let isolation = if isolation == "process" { Isolation::Process } else { Isolation::InProcess };
            let scene = match scan {
                Some(scan) => {
                    let scene = scene_of(data.as_deref(), &scan)?;
                    // The annotated scan's own geometry (walls included), when it has some.
                    let solids = resolve_data_dir(data.as_deref())
                        .ok()
                        .and_then(|d| vlnbound_sensor::real::load_annotated_scene(&d, &scan, true).ok())
                        .map(|(s, _)| s);
                    (scene, solids)
                }
                None => (Scene::room(30), None),
            };
            let placement = (isolation, memory_limit_mb.map(|mb| mb << 20));
            // A command plugin answers hello and describe within the calls' deadline too.
            let search = SearchPath::standard(&plugin_dirs).with_describe_timeout(Duration::from_secs_f64(timeout_s));
            check(&search, &plugin, &params, scene, calls, timeout_s, placement)
        }
    }
}

/// The file-name prefix of the workspace's test fixtures: their crates are named
/// `vlnbound-fixture-*` (`plugins/fixtures/`), so cargo writes `libvlnbound_fixture_*`. The
/// manifest has no field that marks a fixture, and the file name is set by the crate name,
/// which the fixtures' own loader tests rely on; a copy under another name is listed.
const FIXTURE_PREFIX: &str = "vlnbound_fixture_";

/// Whether the library at `path` is one of the workspace's test fixtures.
pub fn is_fixture(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let name = name.strip_prefix(std::env::consts::DLL_PREFIX).unwrap_or(&name);
    name.starts_with(FIXTURE_PREFIX)
}

fn list(search: &SearchPath, verbose: bool, all: bool) -> anyhow::Result<()> {
    let mut found = search.discover()?;
    let before = found.len();
    if !all {
        found.retain(|f| !is_fixture(&f.path));
    }
    let hidden = before - found.len();
    let dirs: Vec<String> = search.dirs().iter().map(|d| d.display().to_string()).collect();
    println!("search path: {}", dirs.join(":"));
    let (good, bad): (Vec<_>, Vec<_>) = found.into_iter().partition(|f| f.library.is_ok());
    let libs: Vec<PluginLibrary> = good.into_iter().filter_map(|f| f.library.ok()).collect();
    if libs.is_empty() {
        println!("no plugins found (build them with `cargo build --workspace`, or set VLNBOUND_PLUGIN_PATH)");
    } else {
        println!("{:<22} {:<11} {:<9} {:<7} PATH", "NAME", "KIND", "VERSION", "ABI");
    }
    let mut seen = std::collections::BTreeSet::new();
    for lib in &libs {
        // The first plugin of a name wins, as on PATH; later ones are shadowed.
        let shadowed = if seen.insert(lib.name().to_string()) { "" } else { "  (shadowed)" };
        let fixture = if is_fixture(lib.path()) { "  (test fixture)" } else { "" };
        // A command speaks the process protocol instead of a C ABI version.
        let abi = if lib.command().is_some() { "process".to_string() } else { lib.hello().abi_version.to_string() };
        println!(
            "{:<22} {:<11} {:<9} {:<7} {}{shadowed}{fixture}",
            lib.name(),
            lib.kind().name(),
            lib.manifest().version,
            abi,
            lib.path().display()
        );
        if verbose {
            print_details(lib);
        }
    }
    for f in bad {
        if let Err(e) = f.library {
            println!("not loadable: {e}");
        }
    }
    if hidden > 0 {
        println!("({hidden} test fixture(s) hidden; `--all` lists them)");
    }
    Ok(())
}

fn print_details(lib: &PluginLibrary) {
    let m = lib.manifest();
    let h = lib.hello();
    println!("    {}", m.description);
    println!("    SDK {} (features: {}); {}", h.version, h.features.join(", "), lib.transport());
    if let Some(c) = lib.command() {
        println!("    command: {} (in {})", c.command_line(), c.cwd.display());
    }
    if m.params.is_empty() {
        println!("    no parameters");
    }
    for p in &m.params {
        let default = p.default.as_ref().map_or_else(|| "required".to_string(), |d| format!("default {d}"));
        println!("    {:<18} {:<8} {:<18} {}", p.name, format!("{:?}", p.ty).to_lowercase(), default, p.doc);
    }
}

/// The scene of a real (or synthetic) scan: its object table, and the viewpoints that see an
/// object with their camera positions, the one that sees most first (it is the timed one).
fn scene_of(data: Option<&Path>, scan: &str) -> anyhow::Result<Scene> {
    let data_dir = resolve_data_dir(data)?;
    let graph = vlnbound_r2r::connectivity::load_graph(&data_dir, scan)?;
    let table = vlnbound_r2r::objects::load_table(&data_dir, scan)?;
    let mut viewpoints: Vec<(String, Point3<f64>)> =
        table.viewpoints().filter_map(|v| graph.index_of(v).map(|i| (v.to_string(), graph.position(i)))).collect();
    viewpoints.sort_by_key(|(v, _)| (std::cmp::Reverse(table.visible_indices(v).len()), v.clone()));
    anyhow::ensure!(
        !viewpoints.is_empty(),
        "scan `{scan}` has no viewpoint that sees an object ({})",
        data_dir.display()
    );
    Ok(Scene::from_table(table, viewpoints))
}

/// A frame source over the suite's scene: the scan's own geometry when it has some (`solids`),
/// else its object boxes over a floor one camera height below the lowest viewpoint.
fn frames_of(scene: &Scene, solids: Option<SensorScene>) -> anyhow::Result<CheckFrames> {
    let solids = match solids {
        Some(s) => s,
        None => {
            let lowest = scene.viewpoints.iter().map(|(_, p)| p.z).fold(f64::INFINITY, f64::min);
            let floor_z_m = if lowest.is_finite() { lowest - 1.5 } else { 0.0 };
            SensorScene::from_object_table(&scene.table, &[Level { floor_z_m, ceiling_z_m: floor_z_m + 3.0 }])?
        }
    };
    let scenes = BTreeMap::from([(scene.table.scan().to_string(), solids)]);
    let frames = SensorFrames::from_scenes(&SensorConfig::default(), 256 << 20, scenes)?;
    Ok(CheckFrames(Arc::new(frames)))
}

fn check(
    search: &SearchPath,
    plugin: &str,
    params: &str,
    (scene, solids): (Scene, Option<SensorScene>),
    calls: usize,
    timeout_s: f64,
    (isolation, memory_limit_bytes): (Isolation, Option<u64>),
) -> anyhow::Result<()> {
    anyhow::ensure!(
        timeout_s.is_finite() && timeout_s > 0.0,
        "--timeout-s must be a positive number of seconds, got {timeout_s}"
    );
    let params = params_from_toml_str(plugin, params)?;
    let lib = search.find(plugin)?;
    anyhow::ensure!(
        memory_limit_bytes.is_none() || isolation == Isolation::Process || lib.command().is_some(),
        "--memory-limit-mb needs a process of its own: add --isolation process"
    );
    let lib = lib.isolated(isolation, memory_limit_bytes);
    let frames = if lib.inputs().needs_frames() { Some(frames_of(&scene, solids)?) } else { None };
    let options = CheckOptions {
        params,
        scene,
        timing_calls: calls.max(1),
        call_timeout: Duration::from_secs_f64(timeout_s),
        frames,
        ..CheckOptions::default()
    };
    let report =
        check_perception(&lib, &options).with_context(|| format!("running the conformance suite on `{plugin}`"))?;
    println!("{report}");
    anyhow::ensure!(report.passed(), "plugin `{}` failed the conformance suite ({})", lib.name(), lib.path().display());
    Ok(())
}
