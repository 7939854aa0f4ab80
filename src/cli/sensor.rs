//! `vlnbound sensor render`: render one viewpoint's turn with the ray-cast RGB-D sensor and
//! write it as PNGs (colour, colour-mapped depth, instances; one image per frame and a contact
//! sheet of each) and as `turn.npz` for Python tools (arrays listed in the sensor crate's docs).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use nalgebra::Point3;
use vlnbound_sensor::real::load_annotated_scene;
use vlnbound_sensor::{DepthNoise, RedwoodNoise, Sensor, SensorConfig, SensorScene, visible_objects};
use vlnbound_synth::{SynthConfig, World};

/// `vlnbound sensor ...`.
#[derive(clap::Subcommand)]
pub enum SensorCommand {
    /// Render one viewpoint's full turn and write PNGs and an NPZ.
    Render(RenderArgs),
    /// Compare an experiment's ideal observations with the sensor-visible ones (objects per
    /// viewpoint, distances, overlap): what `dataset.ideal = "sensor"` changes.
    Visible(VisibleArgs),
}

/// Arguments of `vlnbound sensor visible`.
#[derive(clap::Args)]
pub struct VisibleArgs {
    /// The experiment whose dataset (and `[sensor]` table) to use.
    pub experiment: PathBuf,
    /// Instance pixels over a turn that make an object visible (default: the experiment's, or 20).
    #[arg(long)]
    pub min_pixels: Option<u64>,
    /// Data directory (overrides the experiment's).
    #[arg(long)]
    pub data: Option<PathBuf>,
}

/// Arguments of `vlnbound sensor render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scan id: a synthetic house (see `--seed`, `--houses`), or with `--data` a scan with
    /// geometry (the annotated 5q7pvUzZiYa). Default: the synthetic world's first house.
    #[arg(long)]
    pub scan: Option<String>,
    /// Viewpoint id (default: the scan's first viewpoint).
    #[arg(long)]
    pub viewpoint: Option<String>,
    /// Render from a data directory instead of the synthetic world.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Synthetic world seed.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Synthetic world size (houses).
    #[arg(long, default_value_t = 12)]
    pub houses: u32,
    /// A TOML file holding the sensor settings (the keys of an experiment's `[sensor]` table).
    #[arg(long)]
    pub sensor: Option<PathBuf>,
    /// Depth noise, overriding the settings file: `off` or `redwood`.
    #[arg(long)]
    pub noise: Option<String>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `vlnbound sensor ...`.
pub fn run(cmd: SensorCommand) -> anyhow::Result<()> {
    match cmd {
        SensorCommand::Render(args) => render(args),
        SensorCommand::Visible(args) => visible(args),
    }
}

/// Reads a sensor settings file; errors carry the file and `line:column`.
pub fn read_sensor_config(path: &Path) -> anyhow::Result<SensorConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let config: SensorConfig = toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                let line = text[..s.start].matches('\n').count() + 1;
                let col = s.start - text[..s.start].rfind('\n').map_or(0, |i| i + 1) + 1;
                format!(":{line}:{col}")
            })
            .unwrap_or_default();
        anyhow::anyhow!("{}{at}: {}", path.display(), e.message())
    })?;
    config.validate().with_context(|| format!("{}: invalid sensor settings", path.display()))?;
    Ok(config)
}

fn render(a: RenderArgs) -> anyhow::Result<()> {
    let mut config = match &a.sensor {
        Some(p) => read_sensor_config(p)?,
        None => SensorConfig::default(),
    };
    match a.noise.as_deref() {
        None => {}
        Some("off") => config.noise = DepthNoise::Off,
        Some("redwood") => config.noise = DepthNoise::Redwood(RedwoodNoise::default()),
        Some(other) => bail!("--noise `{other}`: expected `off` or `redwood`"),
    }
    let sensor = Sensor::new(config)?;
    let (scene, scan, viewpoint, position) = match &a.data {
        Some(data) => {
            let scan = a.scan.clone().unwrap_or_else(|| "5q7pvUzZiYa".into());
            let (scene, _) = load_annotated_scene(data, &scan, true).with_context(|| {
                format!("scan `{scan}` has no geometry to render (only the annotated 5q7pvUzZiYa does)")
            })?;
            let graph = vlnbound_r2r::connectivity::load_graph(data, &scan)?;
            let (vp, p) =
                pick(&a.viewpoint, graph.len() as u32, |i| (graph.id(i).to_string(), graph.position(i)), &scan)?;
            (scene, scan, vp, p)
        }
        None => {
            let world = World::generate(&SynthConfig { seed: a.seed, houses: a.houses, ..SynthConfig::default() })?;
            let house = match &a.scan {
                Some(s) => world.house(s).with_context(|| {
                    format!("scan `{s}` is not a house of the synthetic world (seed {}, {} houses)", a.seed, a.houses)
                })?,
                None => &world.houses()[0],
            };
            let scene = SensorScene::from_synth_house(house)?;
            let vps = house.viewpoints();
            let (vp, p) = pick(
                &a.viewpoint,
                vps.len() as u32,
                |i| (vps[i as usize].id.clone(), vps[i as usize].position_in_world),
                house.scan(),
            )?;
            (scene, house.scan().to_string(), vp, p)
        }
    };
    let start = Instant::now();
    let turn = sensor.render_turn(&scene, &scan, &viewpoint, &position)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let pngs = vlnbound_sensor::write_pngs(&a.out, &turn)?;
    let npz = a.out.join("turn.npz");
    vlnbound_sensor::write_npz(&npz, &turn)?;
    let rays: usize = turn.frames.iter().map(|f| (f.width * f.height) as usize).sum();
    println!(
        "{scan} {viewpoint}: {} frames, {rays} rays in {ms:.1} ms; {} objects seen (>= 20 px); {} PNGs and {} in {}",
        turn.frames.len(),
        visible_objects(&turn, 20).len(),
        pngs.len(),
        npz.file_name().map(|n| n.to_string_lossy()).unwrap_or_default(),
        a.out.display()
    );
    Ok(())
}

fn visible(a: VisibleArgs) -> anyhow::Result<()> {
    let exp = vlnbound::config::load(&a.experiment)?;
    let spec = exp.sensor.clone().unwrap_or_default();
    let min_pixels = a.min_pixels.or(exp.sensor_visible_min_pixels).unwrap_or(20);
    let episodes = vlnbound::run::ExperimentEpisodes::load(&exp.dataset, a.data.as_deref())?;
    let scans = episodes.scenes.len();
    let start = Instant::now();
    let (_, c) = episodes.with_sensor_visible(&spec.config, min_pixels, None)?;
    let secs = start.elapsed().as_secs_f64();
    let per_vp = |pairs: usize| pairs as f64 / c.viewpoints.max(1) as f64;
    let q = |v: &[f64], p: f64| if v.is_empty() { f64::NAN } else { v[((v.len() - 1) as f64 * p).round() as usize] };
    println!("{} viewpoints of {} scans rendered in {secs:.1} s ({min_pixels} px minimum)", c.viewpoints, scans);
    println!("{:<28} {:>10} {:>10}", "", "table", "sensor");
    println!("{:<28} {:>10.2} {:>10.2}", "objects per viewpoint", per_vp(c.table_pairs), per_vp(c.sensor_pairs));
    for (name, p) in [("distance p10 (m)", 0.1), ("distance median (m)", 0.5), ("distance p90 (m)", 0.9)] {
        println!("{:<28} {:>10.2} {:>10.2}", name, q(&c.table_distances_m, p), q(&c.sensor_distances_m, p));
    }
    let union = c.table_pairs + c.sensor_pairs - c.common_pairs;
    println!(
        "in both: {} pairs ({:.1}% of the table's, {:.1}% of the sensor's; Jaccard {:.3})",
        c.common_pairs,
        100.0 * c.common_pairs as f64 / c.table_pairs.max(1) as f64,
        100.0 * c.common_pairs as f64 / c.sensor_pairs.max(1) as f64,
        c.common_pairs as f64 / union.max(1) as f64
    );
    Ok(())
}

/// The viewpoint named (or the first), with its camera position.
fn pick(
    wanted: &Option<String>,
    count: u32,
    at: impl Fn(u32) -> (String, Point3<f64>),
    scan: &str,
) -> anyhow::Result<(String, Point3<f64>)> {
    if count == 0 {
        bail!("scan `{scan}` has no viewpoint");
    }
    match wanted {
        None => Ok(at(0)),
        Some(w) => {
            (0..count).map(&at).find(|(id, _)| id == w).with_context(|| format!("scan `{scan}` has no viewpoint `{w}`"))
        }
    }
}
