//! `vlnbound synth`: write the synthetic world in the real data's layout, or draw one house.

use std::path::PathBuf;

use anyhow::{Context, bail};
use vlnbound::plot::{self, floorplan::FloorPlan};
use vlnbound_core::Split;
use vlnbound_synth::{SynthConfig, WRITTEN_SPLITS, World};

/// Arguments of `vlnbound synth`.
#[derive(clap::Args)]
pub struct SynthArgs {
    /// World seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Number of houses (scans).
    #[arg(long, default_value_t = SynthConfig::default().houses)]
    pub houses: u32,
    /// R2R paths per house (three instructions each).
    #[arg(long, default_value_t = SynthConfig::default().paths_per_house)]
    pub paths_per_house: u32,
    /// Every N-th house (house 0 first) is a val_unseen house.
    #[arg(long, default_value_t = SynthConfig::default().unseen_every)]
    pub unseen_every: u32,
    /// Output directory: the world's files (mp3d/, r2r/, objects/), or the pictures with --draw.
    #[arg(long)]
    pub out: PathBuf,
    /// Draw a top-down floor plan of one house (SVG and PNG) instead of writing the world.
    #[arg(long)]
    pub draw: bool,
    /// With --draw: the house to draw, by index.
    #[arg(long, requires = "draw", conflicts_with = "episode")]
    pub house: Option<u32>,
    /// With --draw: the episode (instr_id, `<path_id>_<k>`) whose path and instruction to draw;
    /// its house is drawn. Default: the house's first path, first instruction.
    #[arg(long, requires = "draw")]
    pub episode: Option<String>,
}

impl SynthArgs {
    fn config(&self) -> SynthConfig {
        SynthConfig {
            seed: self.seed,
            houses: self.houses,
            paths_per_house: self.paths_per_house,
            unseen_every: self.unseen_every,
        }
    }
}

/// Runs `vlnbound synth`.
pub fn run(args: SynthArgs) -> anyhow::Result<()> {
    if args.draw {
        return draw(&args);
    }
    let config = args.config();
    let world = World::generate(&config)?;
    let files =
        world.write(&args.out).with_context(|| format!("writing the synthetic world to {}", args.out.display()))?;
    let viewpoints: usize = world.houses().iter().map(|h| h.graph().len()).sum();
    let objects: usize = world.houses().iter().map(|h| h.objects().objects().len()).sum();
    println!(
        "synthetic world seed {}: {} houses, {viewpoints} viewpoints, {objects} objects",
        config.seed, config.houses
    );
    for split in WRITTEN_SPLITS {
        println!("  {split}: {} paths, {} episodes", world.paths(split).count(), world.episodes(split).len());
    }
    println!("wrote {} files under {}", files.len(), args.out.display());
    Ok(())
}

fn draw(args: &SynthArgs) -> anyhow::Result<()> {
    let config = args.config();
    let (k, wanted) = match &args.episode {
        Some(id) => {
            let Some((path_id, n)) =
                id.split_once('_').and_then(|(p, n)| Some((p.parse::<u64>().ok()?, n.parse::<usize>().ok()?)))
            else {
                bail!("--episode `{id}` is not an instr_id of the form <path_id>_<k>");
            };
            // Path ids are `house * 1000 + j + 1`.
            (((path_id.max(1) - 1) / 1000) as u32, Some((path_id, n)))
        }
        None => (args.house.unwrap_or(0), None),
    };
    let house = World::generate_house(&config, k)?;
    let episode = match wanted {
        Some((path_id, n)) => {
            let path = house.paths().iter().find(|p| p.path_id == path_id && n < p.instructions.len());
            let Some(path) = path else {
                let known: Vec<String> = house.paths().iter().take(5).map(|p| format!("{}_0", p.path_id)).collect();
                bail!(
                    "house {k} ({}) of seed {} has no episode `{}`; its episodes include {}",
                    house.scan(),
                    config.seed,
                    args.episode.as_deref().unwrap_or(""),
                    known.join(", ")
                );
            };
            Some((path, n))
        }
        None => house.paths().first().map(|p| (p, 0)),
    };
    let stem = match episode {
        Some((p, n)) => args.out.join(format!("{}_{}_{n}", house.scan(), p.path_id)),
        None => args.out.join(house.scan()),
    };
    let figure = FloorPlan::new(&house, episode);
    let [svg, png] = plot::save(&figure, &stem)?;
    let split = episode.map(|(p, _)| p.split).unwrap_or(Split::ValUnseen);
    if let Some((p, n)) = episode {
        println!("{} episode {}_{n} ({split}): {}", house.scan(), p.path_id, p.instructions[n]);
    }
    println!("wrote {}\nwrote {}", svg.display(), png.display());
    Ok(())
}
