//! The mapping rules on the embedded tables: coverage of the detector vocabularies, synonyms,
//! unknown labels and parameters. No data directory needed.

use serde_json::json;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::VocabularyMapper;
use vlnbound_vocab_mapper::tables::{Verdict, key, terms_reached};
use vlnbound_vocab_mapper::{Params, Unknown, VOCABULARIES, VocabMapper};

fn mapper() -> VocabMapper {
    VocabMapper::new(Params::default()).unwrap()
}

fn dropped_labels(m: &VocabMapper, vocabulary: &str) -> Vec<String> {
    m.tables()
        .table(vocabulary)
        .unwrap()
        .into_iter()
        .filter(|(_, v)| *v == Verdict::Dropped)
        .map(|(k, _)| k.to_string())
        .collect()
}

#[test]
fn every_scannet20_class_maps_except_structure_and_otherfurniture() {
    let m = mapper();
    let table = m.tables().table("scannet20").unwrap();
    assert_eq!(table.len(), 20);
    assert_eq!(dropped_labels(&m, "scannet20"), ["floor", "otherfurniture", "wall"]);
    for (label, expected) in [
        ("cabinet", "cabinet"),
        ("bookshelf", "bookshelf"),
        ("sofa", "sofa"),
        ("refrigerator", "refrigerator"),
        ("showercurtrain", "shower curtain"),
        ("counter", "counter"),
        ("desk", "desk"),
        ("door", "door"),
    ] {
        assert_eq!(m.map("scannet20", label).as_deref(), Some(expected), "{label}");
    }
    // ESAM's 20-class model speaks the same names.
    assert_eq!(m.map("scannet20", "bathtub").as_deref(), Some("bathtub"));
}

#[test]
fn every_mpcat40_category_maps_or_is_deliberately_dropped() {
    let m = mapper();
    let table = m.tables().table("mpcat40").unwrap();
    assert_eq!(table.len(), 42, "all 42 mpcat40 names, void and unlabeled included");
    let mut dropped = dropped_labels(&m, "mpcat40");
    dropped.sort();
    assert_eq!(
        dropped,
        ["appliance", "beam", "ceiling", "floor", "furniture", "misc", "object", "unlabeled", "void", "wall"]
    );
    assert_eq!(m.map("mpcat40", "chest_of_drawers").as_deref(), Some("dresser"));
    assert_eq!(m.map("mpcat40", "tv_monitor").as_deref(), Some("tv"));
    assert_eq!(m.map("mpcat40", "cushion").as_deref(), Some("pillow"));
    assert_eq!(m.map("mpcat40", "gym_equipment").as_deref(), Some("exercise equipment"));
}

#[test]
fn synonyms_and_instruction_phrases_reach_one_term() {
    let m = mapper();
    for (phrase, term) in [
        ("couch", "sofa"),
        ("Couches", "sofa"),
        ("fridge", "refrigerator"),
        ("stairway", "stairs"),
        ("staircase", "stairs"),
        ("steps", "stairs"),
        ("stairs", "stairs"),
        ("doorway", "door"),
        ("archway", "door"),
        ("sliding glass doors", "door"),
        ("bar stool", "stool"),
        ("bar", "bar"),
        ("island", "kitchen island"),
        ("end table", "side table"),
        ("night stand", "nightstand"),
        ("bookshelves", "bookshelf"),
        ("paintings", "picture"),
        ("banister", "railing"),
        ("tub", "bathtub"),
        ("television", "tv"),
        ("potted plants", "plant"),
        // Not an alias itself: its last words are.
        ("big white couch", "sofa"),
        ("living room rug", "rug"),
    ] {
        assert_eq!(m.map("instruction", phrase).as_deref(), Some(term), "instruction `{phrase}`");
    }
    for word in ["wall", "floor", "the ceiling", "kitchen wall", "door knob"] {
        assert_eq!(m.map("instruction", word), None, "`{word}` is not a landmark");
    }
    // Detector names that are synonyms reach the same terms as the instructions.
    assert_eq!(m.map("scannet200", "couch"), m.map("instruction", "sofa"));
    assert_eq!(m.map("scannet200", "mini fridge").as_deref(), Some("refrigerator"));
    assert_eq!(m.map("matterport-raw", "sofa#chair").as_deref(), Some("armchair"));
    assert_eq!(m.map("matterport-raw", "sliding#doors").as_deref(), Some("door"));
    assert_eq!(m.map("matterport-raw", "window#frame").as_deref(), Some("window"));
    assert_eq!(m.map("matterport-raw", "basket of towels").as_deref(), Some("basket"));
    assert_eq!(m.map("matterport-raw", "wall behind stove"), None);
    assert_eq!(m.map("nyu40", "refrigerator").as_deref(), Some("refrigerator"));
    assert_eq!(m.map("nyu40", "night stand").as_deref(), Some("nightstand"));
    assert_eq!(m.map("nyu40", "otherprop"), None);
}

#[test]
fn nav_is_the_identity_on_the_navigation_vocabulary() {
    let m = mapper();
    let terms: Vec<&str> = m.tables().terms().collect();
    assert!((100..=200).contains(&terms.len()), "{} terms", terms.len());
    for t in &terms {
        assert_eq!(m.map("nav", t).as_deref(), Some(*t), "term `{t}`");
        assert_eq!(m.map("instruction", t).as_deref(), Some(*t), "a term is its own alias: `{t}`");
    }
    // Aliases are not terms.
    assert_eq!(m.map("nav", "couch"), None);
    // Each detector table reaches only terms, and the big ones reach many.
    assert!(terms_reached(m.tables(), "matterport-raw").len() > 80);
    assert!(terms_reached(m.tables(), "scannet200").len() > 60);
}

#[test]
fn unknown_labels_are_dropped_or_passed_normalised() {
    let drop = mapper();
    let pass = VocabMapper::new(Params { unknown: Unknown::Pass, core_k: None }).unwrap();
    assert_eq!(drop.map("scannet200", "gizmo"), None);
    assert_eq!(pass.map("scannet200", "Gizmo_2").as_deref(), Some("gizmo"));
    assert_eq!(pass.map("instruction", "kitchen").as_deref(), Some("kitchen"));
    // Deliberately dropped labels stay dropped, and empty labels give nothing.
    assert_eq!(pass.map("scannet20", "otherfurniture"), None);
    assert_eq!(pass.map("matterport-raw", "wall"), None);
    assert_eq!(pass.map("nav", "  "), None);
    // An unknown vocabulary name falls back on the alias rules.
    assert!(!VocabMapper::knows_vocabulary("yolo-world"));
    assert!(VocabMapper::knows_vocabulary("Matterport_Raw"));
    assert_eq!(drop.map("yolo-world", "couch").as_deref(), Some("sofa"));
    assert_eq!(drop.map("Matterport_Raw", "couch").as_deref(), Some("sofa"));
    assert_eq!(VOCABULARIES.len(), 7);
}

#[test]
fn parameters_are_strict_and_errors_name_plugin_and_key() {
    assert_eq!(VocabMapper::from_params(&serde_json::Value::Null).unwrap().params(), Params::default());
    assert_eq!(VocabMapper::from_params(&json!({"unknown": "pass"})).unwrap().params().unknown, Unknown::Pass);
    let e = VocabMapper::from_params(&json!({"unknwon": "pass"})).err().unwrap().message;
    assert!(e.contains("plugin `vocab-mapper`") && e.contains("`unknwon`"), "{e}");
    let e = VocabMapper::from_params(&json!({"unknown": "keep"})).err().unwrap().message;
    assert!(e.contains("plugin `vocab-mapper`") && e.contains("keep") && e.contains("drop"), "{e}");
    let manifest = VocabMapper::manifest();
    assert_eq!(manifest.name, "vocab-mapper");
    assert_eq!(manifest.defaults().get("unknown"), Some(&json!("drop")));
}

#[test]
fn keys_follow_the_core_normalisation() {
    assert_eq!(key("Sliding#Doors_2"), "sliding door");
    assert_eq!(key("  Kitchen  Cabinets "), "kitchen cabinet");
    assert_eq!(key("stairs"), "stairs");
}

/// The derived tables agree with the runtime alias rules: a row derived by an alias, head or
/// drop rule gets the same answer from `Tables::by_alias`, and a row derived from a label
/// table's columns is one the alias rules know nothing about. Fails when the script and the
/// plugin diverge, or when nav_vocabulary.tsv / dropped.tsv changed without rerunning
/// `scripts/derive_vocab_tables.py`.
#[test]
fn derived_rows_agree_with_the_runtime_alias_rules() {
    let m = mapper();
    let files = [
        ("scannet20", include_str!("../data/scannet20.tsv")),
        ("scannet200", include_str!("../data/scannet200.tsv")),
        ("nyu40", include_str!("../data/nyu40.tsv")),
        ("matterport-raw", include_str!("../data/matterport_raw.tsv")),
    ];
    let mut checked = 0;
    for (vocabulary, text) in files {
        for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
            let f: Vec<&str> = line.split('\t').collect();
            let (label, nav, rule) = (f[0], f[1], f[2]);
            let runtime = m.tables().by_alias(&key(label));
            match rule {
                "alias" | "head" | "dropped" => {
                    let expected = if nav.is_empty() { Verdict::Dropped } else { Verdict::Term(nav) };
                    assert_eq!(runtime, Some(expected), "{vocabulary} `{label}` ({rule})");
                }
                _ => assert_eq!(
                    runtime, None,
                    "{vocabulary} `{label}` ({rule}): the alias rules now apply; rerun the script"
                ),
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 20 + 200 + 40 + 1659);
}

#[test]
fn core_k_keeps_the_top_terms_for_detectors_and_every_term_for_instructions() {
    let core = VocabMapper::new(Params { core_k: Some(3), ..Params::default() }).unwrap();
    let all = VocabMapper::new(Params::default()).unwrap();
    // The top three of R2R train: door, stairs, table.
    assert_eq!(core.map("matterport-raw", "door"), Some("door".into()));
    assert_eq!(core.map("scannet200", "table"), Some("table".into()));
    assert_eq!(core.map("matterport-raw", "sofa"), None, "sofa ranks sixth");
    assert_eq!(all.map("matterport-raw", "sofa"), Some("sofa".into()));
    assert_eq!(core.map("instruction", "couch"), Some("sofa".into()), "instructions keep every term");
    let e = VocabMapper::new(Params { core_k: Some(0), ..Params::default() }).unwrap_err();
    assert!(e.message.contains("`core_k`") && e.message.contains("expected 1 to"), "{}", e.message);
}
