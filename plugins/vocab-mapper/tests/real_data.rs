//! The embedded tables against the real data: they cover the data's label lists, and they map
//! the objects of the val_unseen scans and the words of the val_unseen instructions.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use vlnbound_plugin_sdk::core::VocabularyMapper;
use vlnbound_plugin_sdk::core::text::singular_tokens;
use vlnbound_vocab_mapper::tables::key;
use vlnbound_vocab_mapper::{Params, VocabMapper};

use vlnbound_testkit::data_dir;

fn json(path: PathBuf) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn tsv_column(path: PathBuf, column: &str) -> Vec<String> {
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().map(|l| l.trim_end_matches('\r'));
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let c = header.iter().position(|h| *h == column).unwrap();
    lines.filter(|l| !l.is_empty()).map(|l| l.split('\t').nth(c).unwrap_or("").trim().to_string()).collect()
}

/// The tables were derived from these lists: every label of them has a row (the tables are
/// not stale), so none of them falls through to the alias rules or the `unknown` policy.
#[test]
fn embedded_tables_have_a_row_for_every_label_of_the_data() {
    let Some(data) = data_dir() else { return };
    let m = VocabMapper::new(Params::default()).unwrap();
    let t = m.tables();
    let lists = json(data.join("labels/label_lists.json"));
    let names = |v: &serde_json::Value| {
        v.as_array().unwrap().iter().map(|s| s.as_str().unwrap().to_string()).collect::<Vec<_>>()
    };
    let checks = [
        ("scannet20", names(&lists["scannet_seg20_mmdet3d_esam"]["classes"])),
        ("scannet200", names(&lists["scannet200_official"]["CLASS_LABELS_200"])),
        ("mpcat40", names(&lists["mpcat40"]["names"])),
        (
            "nyu40",
            std::fs::read_to_string(data.join("labels/nyu_40_classes_enumerated.txt"))
                .unwrap()
                .lines()
                .map(str::to_string)
                .collect(),
        ),
        ("matterport-raw", tsv_column(data.join("labels/matterport_category_mappings.tsv"), "raw_category")),
    ];
    for (vocabulary, labels) in checks {
        assert!(!labels.is_empty());
        for label in labels.iter().filter(|l| !l.is_empty()) {
            assert!(
                t.in_table(vocabulary, &key(label)).is_some(),
                "{vocabulary}: `{label}` has no row; rerun scripts/derive_vocab_tables.py"
            );
        }
    }
    // ESAM's 200-class names are ScanNet200's.
    let esam = json(data.join("labels/esam_scannet_label_lists.json"));
    for label in names(&esam["ESAM_online_scannet200_CA.class_names"]) {
        assert!(t.in_table("scannet200", &key(&label)).is_some(), "ESAM `{label}`");
    }
}

/// The bound: an ideal observation of the navigation vocabulary should keep most objects.
/// What the tables drop on purpose are structure and catch-all names (`decoration`, `object`,
/// `toiletry`, small items of mpcat40 `objects`/`misc`), about one object in eight over all 90
/// scans; a floor of 80% of the objects leaves room for that and fails if a table goes stale
/// or an alias rule breaks.
#[test]
fn most_reverie_objects_of_val_unseen_map_to_a_navigation_term() {
    let Some(data) = data_dir() else { return };
    let m = VocabMapper::new(Params::default()).unwrap();
    let episodes = json(data.join("r2r/R2R_val_unseen.json"));
    let scans: BTreeSet<String> =
        episodes.as_array().unwrap().iter().map(|e| e["scan"].as_str().unwrap().to_string()).collect();
    assert_eq!(scans.len(), 11);
    let (mut objects, mut mapped) = (0usize, 0usize);
    let mut unmapped: BTreeMap<String, usize> = BTreeMap::new();
    let mut names: BTreeSet<String> = BTreeSet::new();
    let mut names_mapped = 0usize;
    for scan in &scans {
        let reverie = json(data.join(format!("reverie_bbox/{scan}.json")));
        let mut by_id: BTreeMap<&str, &str> = BTreeMap::new();
        for listings in reverie.as_object().unwrap().values() {
            for (id, o) in listings.as_object().unwrap() {
                if !o["visible_pos"].as_array().unwrap().is_empty() {
                    by_id.insert(id, o["name"].as_str().unwrap());
                }
            }
        }
        for name in by_id.values() {
            objects += 1;
            match m.map("matterport-raw", name) {
                Some(_) => mapped += 1,
                None => *unmapped.entry(name.to_string()).or_default() += 1,
            }
            if names.insert(name.to_string()) && m.map("matterport-raw", name).is_some() {
                names_mapped += 1;
            }
        }
    }
    let fraction = mapped as f64 / objects as f64;
    let mut top: Vec<(usize, String)> = unmapped.into_iter().map(|(n, c)| (c, n)).collect();
    top.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    println!(
        "val_unseen (11 scans): {mapped} of {objects} REVERIE objects ({:.1}%) map to a navigation term; {names_mapped} of {} distinct names ({:.1}%); most frequent unmapped: {:?}",
        100.0 * fraction,
        names.len(),
        100.0 * names_mapped as f64 / names.len() as f64,
        &top[..top.len().min(12)]
    );
    assert!(fraction >= 0.80, "{:.3}", fraction);
}

/// Nearly every instruction names at least one landmark the navigation vocabulary knows
/// (a door, the stairs, a table...). About one in twenty names only rooms and directions
/// ("Exit the bedroom, turn left and wait in the hall"), which are not object terms by design;
/// the floor is 93% of the val_unseen instructions.
#[test]
fn val_unseen_instructions_mention_navigation_terms() {
    let Some(data) = data_dir() else { return };
    let m = VocabMapper::new(Params::default()).unwrap();
    let episodes = json(data.join("r2r/R2R_val_unseen.json"));
    let (mut instructions, mut with_term) = (0usize, 0usize);
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for e in episodes.as_array().unwrap() {
        for text in e["instructions"].as_array().unwrap() {
            instructions += 1;
            let words = singular_tokens(text.as_str().unwrap());
            // Terms and aliases of up to three words, longest first.
            let mut terms = BTreeSet::new();
            let mut i = 0;
            while i < words.len() {
                let hit = (1..=3.min(words.len() - i))
                    .rev()
                    .find_map(|n| m.tables().alias(&key(&words[i..i + n].join(" "))).map(|t| (n, t)));
                match hit {
                    Some((n, t)) => {
                        terms.insert(t.to_string());
                        i += n;
                    }
                    None => i += 1,
                }
            }
            with_term += usize::from(!terms.is_empty());
            for t in terms {
                *counts.entry(t).or_default() += 1;
            }
        }
    }
    let mut top: Vec<(usize, String)> = counts.into_iter().map(|(t, c)| (c, t)).collect();
    top.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let fraction = with_term as f64 / instructions as f64;
    println!(
        "val_unseen: {with_term} of {instructions} instructions ({:.1}%) mention a navigation term; most frequent: {:?}",
        100.0 * fraction,
        &top[..10]
    );
    assert_eq!(instructions, 2349);
    assert!(fraction >= 0.93, "{fraction:.3}");
}

/// The tables and the core-vocabulary ranking are data derived from the label tables and the
/// R2R training split: the derive script, run again into a scratch directory, writes the same
/// bytes as the committed files.
#[test]
fn the_derived_tables_and_the_core_ranking_reproduce_from_the_training_split() {
    let Some(data) = data_dir() else { return };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scratch = vlnbound_testkit::TempDir::new("vocab-mapper", "derive");
    let out = std::process::Command::new("python3")
        .arg(root.join("../../scripts/derive_vocab_tables.py"))
        .arg(&data)
        .arg("--out")
        .arg(&scratch.0)
        .output()
        .expect("python3 runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for file in [
        "scannet20.tsv",
        "scannet200.tsv",
        "nyu40.tsv",
        "matterport_raw.tsv",
        "nav_term_counts.tsv",
        "nav_term_ranking.tsv",
    ] {
        let derived = std::fs::read_to_string(scratch.0.join(file)).unwrap();
        let committed = std::fs::read_to_string(root.join("data").join(file)).unwrap();
        assert!(derived == committed, "{file} differs from a fresh derivation; rerun scripts/derive_vocab_tables.py");
    }
}
