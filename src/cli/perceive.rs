//! `vlnbound perceive`: run one perception plugin at one viewpoint and print what it observes.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context as _;
use serde::Serialize;
use vlnbound_core::{Detection, Episode, EpisodeContext, PerceptionInput, Split};
use vlnbound_plugin_host::{
    ExecOptions, Executor, InstanceOptions, PluginPerception, SearchPath, params_from_toml_str,
};
use vlnbound_r2r::episodes::{read_split, split_path};
use vlnbound_r2r::resolve_data_dir;

/// Arguments of `vlnbound perceive`.
#[derive(clap::Args)]
pub struct PerceiveArgs {
    /// Perception plugin: manifest name (see `vlnbound plugins list`) or library path.
    #[arg(long)]
    plugin: String,
    /// The plugin's parameters as TOML, e.g. 'target_iou = 0.5, seed = 3'.
    #[arg(long, default_value = "")]
    params: String,
    /// Scan id.
    #[arg(long)]
    scan: String,
    /// Viewpoint id (an included viewpoint of the scan).
    #[arg(long)]
    viewpoint: String,
    /// Episode (instruction id `<path_id>_<k>`) whose context resets the plugin; searched in
    /// every split file of the data directory. Without it a neutral context is used.
    #[arg(long)]
    episode: Option<String>,
    /// Data directory (default: $VLNBOUND_DATA); the synthetic world's layout works too.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Time step passed to the plugin.
    #[arg(long, default_value_t = 0)]
    t: u32,
    /// Agent heading in radians (default: the episode's start heading at its start viewpoint,
    /// else 0).
    #[arg(long)]
    heading_rad: Option<f64>,
    /// Episode seed passed at reset.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Per-call deadline, seconds.
    #[arg(long, default_value_t = 30.0)]
    timeout_s: f64,
    /// Extra plugin directory (repeatable), searched last.
    #[arg(long = "plugin-dir")]
    plugin_dirs: Vec<PathBuf>,
}

/// What `perceive` prints.
#[derive(Serialize)]
struct Printed<'a> {
    plugin: &'a str,
    scan: &'a str,
    viewpoint: &'a str,
    episode: Option<&'a str>,
    t: u32,
    heading_rad: f64,
    ideal_objects: usize,
    vocabulary: String,
    detections: Vec<Detection>,
}

/// Runs `vlnbound perceive`.
pub fn run(a: PerceiveArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.timeout_s.is_finite() && a.timeout_s > 0.0,
        "--timeout-s must be a positive number of seconds, got {}",
        a.timeout_s
    );
    let data_dir = resolve_data_dir(a.data.as_deref())?;
    let params = params_from_toml_str(&a.plugin, &a.params)?;
    let graph = vlnbound_r2r::connectivity::load_graph(&data_dir, &a.scan)?;
    let node = graph.require(&a.viewpoint).with_context(|| format!("scan `{}` ({})", a.scan, data_dir.display()))?;
    let table = vlnbound_r2r::objects::load_table(&data_dir, &a.scan)?;
    let episode = match &a.episode {
        Some(id) => Some(find_episode(&data_dir, id, &a.scan)?),
        None => None,
    };
    let start_heading = episode.as_ref().filter(|e| e.start() == a.viewpoint).map(|e| e.heading_rad);
    let heading_rad = a.heading_rad.or(start_heading).unwrap_or(0.0);
    let ctx = match &episode {
        Some(e) => e.context(a.seed),
        None => EpisodeContext {
            instr_id: "perceive".into(),
            scan: a.scan.clone(),
            instruction: String::new(),
            start_viewpoint: a.viewpoint.clone(),
            heading_rad,
            seed: a.seed,
        },
    };
    let input = PerceptionInput {
        scan: a.scan.clone(),
        viewpoint: a.viewpoint.clone(),
        t: a.t,
        position_in_world: graph.position(node),
        heading_rad,
        ideal: table.visible_from(&a.viewpoint).cloned().collect(),
        frames: vlnbound_core::Frames::default(),
    };
    let library = SearchPath::standard(&a.plugin_dirs).find(&a.plugin)?;
    let name = library.name().to_string();
    let options = InstanceOptions { call_timeout: Duration::from_secs_f64(a.timeout_s), ..InstanceOptions::default() };
    // One call on the executor, so a hanging plugin is cut off by the watchdog.
    let exec = Executor::new(ExecOptions { workers: 1, ..ExecOptions::default() })?;
    let job_input = input.clone();
    let observation = exec.run(move || -> Result<_, vlnbound_plugin_host::HostError> {
        let mut p = PluginPerception::new(&library, &params, &options)?;
        p.try_reset(&ctx)?;
        p.try_observe(&job_input)
    })??;
    let printed = Printed {
        plugin: &name,
        scan: &a.scan,
        viewpoint: &a.viewpoint,
        episode: a.episode.as_deref(),
        t: a.t,
        heading_rad,
        ideal_objects: input.ideal.len(),
        vocabulary: observation.vocabulary,
        detections: observation.detections,
    };
    println!("{}", serde_json::to_string_pretty(&printed)?);
    Ok(())
}

/// The episode `instr_id`, from whichever split file of `data_dir` has it; it must be of `scan`.
fn find_episode(data_dir: &Path, instr_id: &str, scan: &str) -> anyhow::Result<Episode> {
    let mut searched = Vec::new();
    for split in Split::ALL {
        let path = split_path(data_dir, split);
        if !path.is_file() {
            continue;
        }
        searched.push(path.display().to_string());
        if let Some(e) = read_split(&path)?.into_iter().find(|e| e.instr_id == instr_id) {
            anyhow::ensure!(
                e.scan == scan,
                "episode `{instr_id}` is in scan `{}`, not `{scan}` ({})",
                e.scan,
                path.display()
            );
            return Ok(e);
        }
    }
    anyhow::bail!(
        "episode `{instr_id}` not found in {}",
        if searched.is_empty() { "any split file (none found)".to_string() } else { searched.join(", ") }
    )
}
