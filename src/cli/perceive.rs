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
    /// Render the viewpoint's turn with the sensor and hand the frames to the plugin (done
    /// anyway when its manifest says it reads frames). Geometry: the annotated scan of the
    /// data directory, or the synthetic house with `--synth-seed`.
    #[arg(long)]
    frames: bool,
    /// The synthetic world (seed) the data directory was written from, for its geometry.
    #[arg(long)]
    synth_seed: Option<u64>,
    /// With `--synth-seed`: the world's number of houses.
    #[arg(long, default_value_t = 12)]
    synth_houses: u32,
    /// Sensor settings (a TOML file with the keys of an experiment's `[sensor]` table).
    #[arg(long)]
    sensor: Option<PathBuf>,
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
    frames: usize,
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
    let library = SearchPath::standard(&a.plugin_dirs).find(&a.plugin)?;
    let frames = if a.frames || library.inputs().needs_frames() {
        render_frames(&a, &data_dir, &graph.position(node))?
    } else {
        vlnbound_core::Frames::default()
    };
    let input = PerceptionInput {
        scan: a.scan.clone(),
        viewpoint: a.viewpoint.clone(),
        t: a.t,
        position_in_world: graph.position(node),
        heading_rad,
        ideal: table.visible_from(&a.viewpoint).cloned().collect(),
        frames,
    };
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
        frames: input.frames.len(),
        vocabulary: observation.vocabulary,
        detections: observation.detections,
    };
    println!("{}", serde_json::to_string_pretty(&printed)?);
    Ok(())
}

/// The sensor turn at the viewpoint: the synthetic house of `--synth-seed`, or the data
/// directory's annotated scan.
fn render_frames(
    a: &PerceiveArgs,
    data_dir: &Path,
    position_in_world: &nalgebra::Point3<f64>,
) -> anyhow::Result<vlnbound_core::Frames> {
    let config = match &a.sensor {
        Some(p) => super::sensor::read_sensor_config(p)?,
        None => vlnbound_sensor::SensorConfig::default(),
    };
    let scene = match a.synth_seed {
        Some(seed) => {
            let cfg = vlnbound_synth::SynthConfig { seed, houses: a.synth_houses, ..Default::default() };
            let world = vlnbound_synth::World::generate(&cfg)?;
            let house = world.house(&a.scan).with_context(|| {
                format!(
                    "scan `{}` is not a house of the synthetic world (seed {seed}, {} houses)",
                    a.scan, a.synth_houses
                )
            })?;
            vlnbound_sensor::SensorScene::from_synth_house(house)?
        }
        None => {
            vlnbound_sensor::real::load_annotated_scene(data_dir, &a.scan, true)
                .with_context(|| {
                    format!(
                        "scan `{}` has no geometry to render frames from (only the annotated 5q7pvUzZiYa; for a \
                     written synthetic world pass --synth-seed)",
                        a.scan
                    )
                })?
                .0
        }
    };
    let turn = vlnbound_sensor::Sensor::new(config)?.render_turn(&scene, &a.scan, &a.viewpoint, position_in_world)?;
    Ok(vlnbound_core::Frames::new(turn.frames))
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
