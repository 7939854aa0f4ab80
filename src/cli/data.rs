//! `vlnbound data`: inspect a data directory, or list what it (or the synthetic world) holds
//! with the exact scan, viewpoint and episode ids `perceive` takes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;
use serde::Serialize;
use vlnbound_core::{Episode, NavGraph, ObjectTable, Split};
use vlnbound_r2r::check::{CheckReport, Layout, check_data_dir};
use vlnbound_r2r::resolve_data_dir;
use vlnbound_synth::{SynthConfig, WRITTEN_SPLITS, World};

/// Object names shown per viewpoint before the rest is counted.
const NAMES_SHOWN: usize = 6;

/// `vlnbound data` subcommands.
#[derive(clap::Subcommand)]
pub enum DataCommand {
    /// Verify a data directory and print counts; exits non-zero listing every problem.
    Check {
        /// Data directory (default: $VLNBOUND_DATA).
        #[arg(long)]
        data: Option<PathBuf>,
    },
    /// List scans (with counts), one scan's viewpoints (with the objects each sees) and
    /// episodes (with their scan and start), by the exact ids `vlnbound perceive` takes.
    /// No --scan and no --split: the scans; --scan: its viewpoints and episodes; --split:
    /// that split's episodes.
    List(ListArgs),
}

/// Arguments of `vlnbound data list`.
#[derive(clap::Args)]
pub struct ListArgs {
    /// Data directory (default: $VLNBOUND_DATA); the synthetic world's written layout works too.
    #[arg(long, conflicts_with = "synthetic")]
    data: Option<PathBuf>,
    /// List the synthetic world of this seed instead (generated in memory; nothing is read).
    #[arg(long)]
    synthetic: Option<u64>,
    /// With --synthetic: number of houses (scans).
    #[arg(long, default_value_t = SynthConfig::default().houses, requires = "synthetic")]
    houses: u32,
    /// With --synthetic: R2R paths per house.
    #[arg(long, default_value_t = SynthConfig::default().paths_per_house, requires = "synthetic")]
    paths_per_house: u32,
    /// With --synthetic: every N-th house is a val_unseen house.
    #[arg(long, default_value_t = SynthConfig::default().unseen_every, requires = "synthetic")]
    unseen_every: u32,
    /// One scan: its viewpoints and its episodes.
    #[arg(long)]
    scan: Option<String>,
    /// Episodes of this split only (train, val_seen, val_unseen, test).
    #[arg(long)]
    split: Option<Split>,
    /// Print JSON instead of columns.
    #[arg(long)]
    json: bool,
}

/// Runs `vlnbound data`.
pub fn run(cmd: DataCommand) -> anyhow::Result<()> {
    match cmd {
        DataCommand::Check { data } => check(data),
        DataCommand::List(args) => list(&args),
    }
}

fn check(data: Option<PathBuf>) -> anyhow::Result<()> {
    let data_dir = resolve_data_dir(data.as_deref())?;
    let report = check_data_dir(&data_dir);
    print!("{}", counts(&report));
    if report.is_ok() {
        println!("ok: no problems found");
        return Ok(());
    }
    for p in &report.problems {
        eprintln!("problem: {p}");
    }
    anyhow::bail!("{}: {} problem(s) found", data_dir.display(), report.problems.len())
}

fn counts(report: &CheckReport) -> String {
    let c = &report.counts;
    let layout = match report.layout {
        Layout::Real => "real-data layout",
        Layout::OwnTables => "own object tables, as the synthetic world writes",
    };
    let mut out = format!("data directory {} ({layout})\n", report.data_dir.display());
    out.push_str(&format!("  scans                  {:>8}\n", c.scans));
    out.push_str(&format!("  viewpoints (included)  {:>8}\n", c.viewpoints));
    out.push_str(&format!("  edges                  {:>8}\n", c.edges));
    for (split, n) in &c.episodes {
        let paths = c.paths.get(split).copied().unwrap_or(0);
        let detours = c.detour_paths.get(split).copied().unwrap_or(0);
        out.push_str(&format!(
            "  episodes {split:<14}{n:>8}  ({paths} paths, {detours} longer than the shortest path)\n"
        ));
    }
    out.push_str(&format!("  object tables (R2R)    {:>8}\n", c.object_tables));
    out.push_str(&format!("  objects                {:>8}\n", c.objects));
    out.push_str(&format!(
        "  boxes annotated        {:>8}\n  boxes estimated        {:>8}\n  boxes synthetic        {:>8}\n",
        c.annotated_boxes, c.estimated_boxes, c.synthetic_boxes
    ));
    out
}

/// Where the listed world comes from: a data directory (read with the loaders `perceive` uses)
/// or the synthetic world (generated as `synth` writes it).
enum Source {
    Dir(PathBuf),
    Synthetic(Box<World>),
}

impl Source {
    fn open(a: &ListArgs) -> anyhow::Result<Self> {
        match a.synthetic {
            Some(seed) => {
                let cfg = SynthConfig {
                    seed,
                    houses: a.houses,
                    paths_per_house: a.paths_per_house,
                    unseen_every: a.unseen_every,
                };
                Ok(Source::Synthetic(Box::new(World::generate(&cfg)?)))
            }
            None => Ok(Source::Dir(resolve_data_dir(a.data.as_deref())?)),
        }
    }

    fn scans(&self) -> anyhow::Result<Vec<String>> {
        match self {
            Source::Dir(d) => Ok(vlnbound_r2r::objects::scan_ids(d)?),
            Source::Synthetic(w) => Ok(w.scans().map(str::to_string).collect()),
        }
    }

    fn graph(&self, scan: &str) -> anyhow::Result<NavGraph> {
        match self {
            Source::Dir(d) => Ok(vlnbound_r2r::connectivity::load_graph(d, scan)?),
            Source::Synthetic(w) => w.graph(scan).cloned().with_context(|| self.no_scan(scan)),
        }
    }

    fn table(&self, scan: &str) -> anyhow::Result<ObjectTable> {
        match self {
            Source::Dir(d) => Ok(vlnbound_r2r::objects::load_table(d, scan)?),
            Source::Synthetic(w) => w.objects(scan).cloned().with_context(|| self.no_scan(scan)),
        }
    }

    fn no_scan(&self, scan: &str) -> String {
        match self {
            Source::Dir(d) => format!("scan `{scan}` is not in {}", d.display()),
            Source::Synthetic(w) => {
                let c = w.config();
                format!("scan `{scan}` is not a house of the synthetic world (seed {}, {} houses)", c.seed, c.houses)
            }
        }
    }

    /// The episodes of every split present (or of `only`), in split order.
    fn episodes(&self, only: Option<Split>) -> anyhow::Result<Vec<(Split, Vec<Episode>)>> {
        let splits: Vec<Split> = only.map_or_else(|| Split::ALL.to_vec(), |s| vec![s]);
        let mut out = Vec::new();
        for split in splits {
            match self {
                Source::Dir(d) => {
                    let path = vlnbound_r2r::episodes::split_path(d, split);
                    if path.is_file() {
                        out.push((split, vlnbound_r2r::episodes::read_split(&path)?));
                    } else if only.is_some() {
                        anyhow::bail!("no {split} split in {} ({} is missing)", d.display(), path.display());
                    }
                }
                Source::Synthetic(w) if WRITTEN_SPLITS.contains(&split) => out.push((split, w.episodes(split))),
                Source::Synthetic(_) if only.is_some() => anyhow::bail!("the synthetic world has no {split} split"),
                Source::Synthetic(_) => {}
            }
        }
        Ok(out)
    }

    /// How to pass what is listed to `perceive`.
    fn hint(&self) -> String {
        match self {
            Source::Dir(d) => format!(
                "ids for `vlnbound perceive --data {} --scan SCAN --viewpoint VIEWPOINT [--episode INSTR_ID]`",
                d.display()
            ),
            Source::Synthetic(w) => {
                let c = w.config();
                format!(
                    "the synthetic world is generated, not read: `vlnbound synth --seed {} --houses {} --paths-per-house {} \
                     --unseen-every {} --out DIR` writes it with these ids, then `vlnbound perceive --data DIR --scan SCAN \
                     --viewpoint VIEWPOINT` (add `--synth-seed {} --synth-houses {}` for sensor frames)",
                    c.seed, c.houses, c.paths_per_house, c.unseen_every, c.seed, c.houses
                )
            }
        }
    }
}

/// One scan in the overview.
#[derive(Serialize)]
struct ScanRow {
    scan: String,
    viewpoints: usize,
    /// `None` when the scan's object table cannot be loaded (the reason goes to stderr).
    viewpoints_with_objects: Option<usize>,
    objects: Option<usize>,
    episodes: BTreeMap<String, usize>,
}

/// One viewpoint of a scan.
#[derive(Serialize)]
struct ViewpointRow {
    viewpoint: String,
    objects: usize,
    names: Vec<String>,
}

/// One episode.
#[derive(Serialize)]
struct EpisodeRow {
    instr_id: String,
    split: Split,
    scan: String,
    start_viewpoint: String,
    path_viewpoints: usize,
}

fn episode_rows(episodes: &[(Split, Vec<Episode>)], scan: Option<&str>) -> Vec<EpisodeRow> {
    episodes
        .iter()
        .flat_map(|(split, eps)| eps.iter().map(move |e| (*split, e)))
        .filter(|(_, e)| scan.is_none_or(|s| e.scan == s))
        .map(|(split, e)| EpisodeRow {
            instr_id: e.instr_id.clone(),
            split,
            scan: e.scan.clone(),
            start_viewpoint: e.start().to_string(),
            path_viewpoints: e.path.len(),
        })
        .collect()
}

fn viewpoint_rows(graph: &NavGraph, table: &ObjectTable) -> Vec<ViewpointRow> {
    graph
        .ids()
        .iter()
        .map(|v| {
            let mut names: Vec<String> = table.visible_from(v).map(|o| o.raw_name.clone()).collect();
            names.sort();
            ViewpointRow { viewpoint: v.clone(), objects: names.len(), names }
        })
        .collect()
}

fn scan_rows(src: &Source, episodes: &[(Split, Vec<Episode>)]) -> anyhow::Result<Vec<ScanRow>> {
    let scans = src.scans()?;
    let rows = vlnbound_io::par::map(&scans, |scan| -> anyhow::Result<ScanRow> {
        let graph = src.graph(scan)?;
        // A scan without objects can still be listed; `perceive` on it names the problem.
        let table = src.table(scan).map_err(|e| eprintln!("warning: scan `{scan}`: {e:#}")).ok();
        let with_objects =
            table.as_ref().map(|t| graph.ids().iter().filter(|v| !t.visible_indices(v).is_empty()).count());
        let mut counts = BTreeMap::new();
        for (split, eps) in episodes {
            counts.insert(split.to_string(), eps.iter().filter(|e| e.scan == *scan).count());
        }
        Ok(ScanRow {
            scan: scan.clone(),
            viewpoints: graph.len(),
            viewpoints_with_objects: with_objects,
            objects: table.as_ref().map(|t| t.objects().len()),
            episodes: counts,
        })
    });
    rows.into_iter().collect()
}

fn list(a: &ListArgs) -> anyhow::Result<()> {
    let src = Source::open(a)?;
    let episodes = src.episodes(a.split)?;
    let splits: Vec<String> = episodes.iter().map(|(s, _)| s.to_string()).collect();
    let text = match (&a.scan, a.split) {
        (Some(scan), _) => {
            let graph = src.graph(scan).with_context(|| src.no_scan(scan))?;
            let table = src.table(scan)?;
            let viewpoints = viewpoint_rows(&graph, &table);
            let eps = episode_rows(&episodes, Some(scan));
            if a.json {
                let v = serde_json::json!({ "scan": scan, "viewpoints": viewpoints, "episodes": eps });
                serde_json::to_string_pretty(&v)? + "\n"
            } else {
                format!("{}\n{}", fmt_viewpoints(&viewpoints), fmt_episodes(&eps))
            }
        }
        (None, Some(_)) => {
            let eps = episode_rows(&episodes, None);
            if a.json { serde_json::to_string_pretty(&eps)? + "\n" } else { fmt_episodes(&eps) }
        }
        (None, None) => {
            let rows = scan_rows(&src, &episodes)?;
            if a.json { serde_json::to_string_pretty(&rows)? + "\n" } else { fmt_scans(&rows, &splits) }
        }
    };
    emit(&text)?;
    if !a.json {
        eprintln!("{}", src.hint());
    }
    Ok(())
}

/// Writes `text` to stdout; a reader that stops early (`| head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

fn fmt_scans(rows: &[ScanRow], splits: &[String]) -> String {
    let mut out = String::new();
    let w = rows.iter().map(|r| r.scan.len()).max().unwrap_or(4).max(4);
    let mut head = format!("{:<w$}  {:>10}  {:>12}  {:>7}", "SCAN", "VIEWPOINTS", "WITH_OBJECTS", "OBJECTS");
    for s in splits {
        head.push_str(&format!("  {:>10}", s.to_uppercase()));
    }
    let _ = writeln!(out, "{head}");
    let opt = |v: Option<usize>| v.map_or_else(|| "-".to_string(), |n| n.to_string());
    for r in rows {
        let (with, objects) = (opt(r.viewpoints_with_objects), opt(r.objects));
        let mut line = format!("{:<w$}  {:>10}  {with:>12}  {objects:>7}", r.scan, r.viewpoints);
        for s in splits {
            line.push_str(&format!("  {:>10}", r.episodes.get(s).copied().unwrap_or(0)));
        }
        let _ = writeln!(out, "{line}");
    }
    out
}

fn fmt_viewpoints(rows: &[ViewpointRow]) -> String {
    let mut out = String::new();
    let w = rows.iter().map(|r| r.viewpoint.len()).max().unwrap_or(9).max(9);
    let _ = writeln!(out, "{:<w$}  {:>7}  SEES", "VIEWPOINT", "OBJECTS");
    for r in rows {
        // Names are sorted: equal ones are adjacent, shown once with their count.
        let mut grouped: Vec<(&str, usize)> = Vec::new();
        for n in &r.names {
            match grouped.last_mut() {
                Some((last, k)) if *last == n.as_str() => *k += 1,
                _ => grouped.push((n, 1)),
            }
        }
        let mut shown: Vec<String> = grouped
            .iter()
            .take(NAMES_SHOWN)
            .map(|(n, k)| if *k > 1 { format!("{n} x{k}") } else { n.to_string() })
            .collect();
        if grouped.len() > NAMES_SHOWN {
            shown.push(format!("+{} more", grouped.len() - NAMES_SHOWN));
        }
        if shown.is_empty() {
            shown.push("-".into());
        }
        let _ = writeln!(out, "{:<w$}  {:>7}  {}", r.viewpoint, r.objects, shown.join(", "));
    }
    out
}

fn fmt_episodes(rows: &[EpisodeRow]) -> String {
    let mut out = String::new();
    let w = rows.iter().map(|r| r.instr_id.len()).max().unwrap_or(8).max(8);
    let sw = rows.iter().map(|r| r.scan.len()).max().unwrap_or(4).max(4);
    let _ = writeln!(out, "{:<w$}  {:<10}  {:<sw$}  {:<32}  PATH", "INSTR_ID", "SPLIT", "SCAN", "START_VIEWPOINT");
    for r in rows {
        let _ = writeln!(
            out,
            "{:<w$}  {:<10}  {:<sw$}  {:<32}  {}",
            r.instr_id,
            r.split.as_str(),
            r.scan,
            r.start_viewpoint,
            r.path_viewpoints
        );
    }
    out
}
