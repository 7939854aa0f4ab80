//! Fuzzing the real-data parsers of `vlnbound-r2r` on the stable toolchain: R2R split files
//! (read, then validated against the graphs), Matterport connectivity files and submissions
//! (read, then scored). Seeds are a small synthetic world written in the real formats, plus
//! the real files' first records when `VLNBOUND_DATA` is set (the testkit data rule); inputs
//! are mutated by `vlnbound_testkit::fuzz`. No input may panic or hang; every rejection names
//! the file, and every rejection of an item names the item. `VLNBOUND_FUZZ_SECS=600` runs
//! each target for ten minutes.

use std::path::{Path, PathBuf};

use vlnbound_core::{Prediction, Split, TrajectoryPoint};
use vlnbound_r2r::connectivity::{connectivity_path, graph_from_records, load_graph, read_records};
use vlnbound_r2r::episodes::{read_split, split_path};
use vlnbound_r2r::predictions::write_predictions;
use vlnbound_r2r::{Dataset, R2rError, evaluate, read_predictions, read_submission};
use vlnbound_synth::{SynthConfig, World};
use vlnbound_testkit::fuzz::{self, Seed, Verdict, json_array, json_array_elements};

/// The scan whose connectivity file the connectivity target rewrites on every case.
const FUZZ_SCAN: &str = "fuzzscan";

/// Field names and values of the three formats, so mutations reach the checks behind parsing.
const TOKENS: &[&[u8]] = &[
    b"\"path_id\": ",
    b"\"path\": []",
    b"\"instructions\": []",
    b"\"heading\": ",
    b"\"distance\": -1",
    b"\"image_id\": ",
    b"\"pose\": [1, 2]",
    b"\"included\": false",
    b"\"unobstructed\": [true]",
    b"\"instr_id\": ",
    b"\"trajectory\": ",
    b"[\"x\", 0, 0]",
    b"{}",
    b"[]",
];

/// A data directory with a small synthetic world (and, with real data, the connectivity files
/// of the scans the real seeds name), and its files.
struct World3 {
    dir: vlnbound_testkit::TempDir,
    real: Option<PathBuf>,
}

impl World3 {
    fn new(name: &str) -> Self {
        let dir = vlnbound_testkit::TempDir::new("fuzz", name);
        let config = SynthConfig { seed: 5, houses: 3, paths_per_house: 4, unseen_every: 2 };
        World::generate(&config).expect("synthetic world").write(&dir.0).expect("write the world");
        World3 { dir, real: vlnbound_testkit::data_dir() }
    }

    fn path(&self) -> &Path {
        &self.dir.0
    }

    fn file_seed(&self, path: &Path) -> Seed {
        Seed::new(path.display().to_string(), std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
    }

    /// Split seeds: the synthetic splits, then from each real split the paths (at most three)
    /// of its scan with the smallest graph, whose connectivity file is copied into the world's
    /// directory so that they validate against the real graph (a big graph would make every
    /// case slow).
    fn split_seeds(&self) -> Vec<Seed> {
        let splits = [Split::Train, Split::ValSeen, Split::ValUnseen];
        let mut seeds: Vec<Seed> = splits.iter().map(|&s| self.file_seed(&split_path(self.path(), s))).collect();
        let Some(real) = &self.real else { return seeds };
        for split in splits {
            let file = split_path(real, split);
            let bytes = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let elements = json_array_elements(&bytes);
            let scan_of = |e: &[u8]| -> String {
                let v: serde_json::Value = serde_json::from_slice(e).expect("a real path record");
                v["scan"].as_str().unwrap_or_default().to_string()
            };
            let size = |scan: &str| std::fs::metadata(connectivity_path(real, scan)).map_or(u64::MAX, |m| m.len());
            let scans: Vec<String> = elements.iter().map(|e| scan_of(e)).collect();
            let Some(smallest) = scans.iter().min_by_key(|s| (size(s), s.as_str())) else { continue };
            let chosen: Vec<&[u8]> =
                elements.iter().zip(&scans).filter(|(_, s)| *s == smallest).map(|(e, _)| *e).take(3).collect();
            std::fs::copy(connectivity_path(real, smallest), connectivity_path(self.path(), smallest))
                .expect("copy a real graph");
            seeds.push(Seed::new(format!("{} (scan {smallest})", file.display()), json_array(&chosen)));
        }
        seeds
    }

    /// Connectivity seeds: the synthetic houses' files and two small real ones.
    fn connectivity_seeds(&self) -> Vec<Seed> {
        let mut seeds: Vec<Seed> =
            (0..3).map(|k| self.file_seed(&connectivity_path(self.path(), &format!("synth-s5-h{k:03}")))).collect();
        if let Some(real) = &self.real {
            for scan in ["8194nk5LbLH", "2t7WUuJeko7"] {
                seeds.push(self.file_seed(&connectivity_path(real, scan)));
            }
        }
        seeds
    }
}

/// Whether an error says which item is at fault (beyond the file and position that every
/// error names): a semantic error names its path_id, instr_id or viewpoint.
fn names_item(e: &R2rError) -> bool {
    match e {
        R2rError::Invalid { message, .. } => {
            ["path_id ", "instr_id ", "viewpoint `", "`unobstructed`"].iter().any(|m| message.contains(m))
        }
        R2rError::Trajectory { .. } => e.to_string().contains('`'),
        R2rError::UnknownScan { item, .. } | R2rError::UnknownViewpoint { item, .. } => !item.is_empty(),
        R2rError::MissingInstrIds { examples, .. } => !examples.is_empty(),
        _ => true,
    }
}

/// The verdict on a rejection of `file`.
fn judge_error(file: &Path, e: &R2rError) -> Verdict {
    let text = e.to_string();
    let name = file.file_name().and_then(|n| n.to_str()).expect("file name");
    if !text.contains(name) {
        return Verdict::Violation(format!("the error does not name {name}: {text}"));
    }
    if !names_item(e) {
        return Verdict::Violation(format!("the error does not name the item: {text}"));
    }
    Verdict::Rejected
}

#[test]
fn fuzzed_split_files_never_panic_and_rejections_name_the_file_and_path() {
    let world = World3::new("r2r-split");
    let seeds = world.split_seeds();
    let file = world.path().join("r2r").join("R2R_fuzzed.json");
    fuzz::run("r2r-split", seeds, TOKENS, 2000, move |bytes| {
        std::fs::write(&file, bytes).expect("write the fuzzed split");
        let episodes = match read_split(&file) {
            Ok(e) => e,
            Err(e) => return judge_error(&file, &e),
        };
        match Dataset::from_episodes(world.path(), Split::ValUnseen, file.clone(), episodes) {
            Ok(_) => Verdict::Accepted,
            Err(e) => judge_error(&file, &e),
        }
    });
}

#[test]
fn fuzzed_connectivity_files_never_panic_and_rejections_name_the_file_and_viewpoint() {
    let world = World3::new("r2r-connectivity");
    let seeds = world.connectivity_seeds();
    let file = connectivity_path(world.path(), FUZZ_SCAN);
    fuzz::run("r2r-connectivity", seeds, TOKENS, 1000, move |bytes| {
        std::fs::write(&file, bytes).expect("write the fuzzed graph");
        // The graph loader reads fewer fields than `read_records`: whatever the full reader
        // accepts, it must accept too, with the same graph.
        let graph = load_graph(world.path(), FUZZ_SCAN);
        let full = read_records(&file).and_then(|r| graph_from_records(FUZZ_SCAN, &file, &r));
        match (full, graph) {
            (Ok(a), Ok(b)) if (a.len(), a.edge_count()) == (b.len(), b.edge_count()) => Verdict::Accepted,
            (Ok(_), Ok(_)) => Verdict::Violation("the two readers build different graphs".into()),
            (Ok(_), Err(e)) => Verdict::Violation(format!("read_records accepts what load_graph rejects: {e}")),
            (Err(e), Ok(_)) => judge_error(&file, &e),
            (Err(a), Err(b)) => match judge_error(&file, &a) {
                Verdict::Rejected => judge_error(&file, &b),
                other => other,
            },
        }
    });
}

/// The oracle submission of the world's val_unseen split (every reference path, headings as
/// a real agent writes them), whole and cut to its first entries.
fn submission_seeds(dataset: &Dataset, dir: &Path) -> Vec<Seed> {
    let predictions: Vec<Prediction> = dataset
        .episodes()
        .iter()
        .map(|e| Prediction {
            instr_id: e.instr_id.clone(),
            trajectory: e
                .path
                .iter()
                .enumerate()
                .map(|(k, vp)| TrajectoryPoint {
                    viewpoint: vp.clone(),
                    heading_rad: 0.5 * k as f64,
                    elevation_rad: 0.0,
                })
                .collect(),
        })
        .collect();
    let file = dir.join("oracle.json");
    write_predictions(&file, &predictions).expect("write the oracle submission");
    let bytes = std::fs::read(&file).expect("read it back");
    vec![
        Seed::new("oracle.json", bytes.clone()),
        Seed::new("oracle.json[0..2]", json_array(&json_array_elements(&bytes)[..2])),
    ]
}

#[test]
fn fuzzed_submissions_never_panic_and_rejections_name_the_file_and_instr_id() {
    let world = World3::new("r2r-submission");
    let dataset = Dataset::load(world.path(), Split::ValUnseen).expect("the synthetic split loads");
    let seeds = submission_seeds(&dataset, world.path());
    let file = world.path().join("preds.json");
    fuzz::run("r2r-submission", seeds, TOKENS, 2000, move |bytes| {
        std::fs::write(&file, bytes).expect("write the fuzzed submission");
        // The strict reader must never panic either; its rejections name the file.
        if let Err(e) = read_predictions(&file)
            && let v @ Verdict::Violation(_) = judge_error(&file, &e)
        {
            return v;
        }
        let submission = match read_submission(&file) {
            Ok(s) => s,
            Err(e) => return judge_error(&file, &e),
        };
        match evaluate(&dataset, &file, &submission) {
            Ok(_) => Verdict::Accepted,
            Err(e) => judge_error(&file, &e),
        }
    });
}
