//! Every scan of the real data: the tables load, their viewpoints exist, their names map.

mod eval_support;

use eval_support::data_dir;
use vlnbound_core::BoxProvenance;
use vlnbound_r2r::connectivity::load_graph;
use vlnbound_r2r::objects::{ANNOTATED_SCAN, TableOptions, load_all_tables, load_all_tables_with_stats, load_table};

#[test]
fn all_ninety_scans_load_with_consistent_tables() {
    let Some(data) = data_dir() else { return };
    let tables = load_all_tables_with_stats(&data, &TableOptions::default()).unwrap();
    assert_eq!(tables.len(), 90);
    let (mut objects, mut never_visible, mut sightings, mut no_distance, mut unknown) = (0, 0, 0, 0, 0);
    for (table, stats) in &tables {
        let graph = load_graph(&data, table.scan()).unwrap();
        assert!(!table.objects().is_empty(), "scan {}", table.scan());
        for o in table.objects() {
            assert!(!o.visible_from.is_empty(), "{} object {}", table.scan(), o.id);
            assert!(
                o.visible_from.windows(2).all(|w| w[0] < w[1]),
                "{} object {}: visible_from sorted",
                table.scan(),
                o.id
            );
            for v in &o.visible_from {
                assert!(
                    graph.index_of(v).is_some(),
                    "{} object {}: viewpoint {v} is not in the graph",
                    table.scan(),
                    o.id
                );
            }
            o.bbox.validate().unwrap();
            let expected =
                if table.scan() == ANNOTATED_SCAN { BoxProvenance::Annotated } else { BoxProvenance::Estimated };
            assert_eq!(o.provenance, expected, "{} object {}", table.scan(), o.id);
            // REVERIE's objects are within about 2 m of a camera that sees them; an estimate
            // far beyond that is a broken bearing or distance.
            let nearest =
                o.visible_from.iter().map(|v| (graph.position(graph.index_of(v).unwrap()) - o.bbox.center).norm());
            let nearest = nearest.fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 4.5,
                "{} object {} ({}) is {nearest:.2} m from its nearest viewpoint",
                table.scan(),
                o.id,
                o.raw_name
            );
        }
        objects += stats.objects;
        never_visible += stats.never_visible;
        sightings += stats.sightings;
        no_distance += stats.sightings_without_distance;
        unknown += stats.unknown_category;
    }
    println!(
        "90 scans: {objects} objects, {never_visible} REVERIE objects never visible (left out), \
         {sightings} sightings, {no_distance} without a NavGPT distance, {unknown} with an unknown category"
    );
    assert!(objects > 10_000, "{objects}");
    // Every REVERIE name is a raw Matterport category.
    assert_eq!(unknown, 0);
    // NavGPT lists the objects REVERIE sees; a few merged duplicates aside, every sighting has a distance.
    assert!((no_distance as f64) < 0.01 * sightings as f64, "{no_distance} of {sightings}");
}

#[test]
fn load_all_tables_is_sorted_and_agrees_with_load_table() {
    let Some(data) = data_dir() else { return };
    let tables = load_all_tables(&data).unwrap();
    let scans: Vec<&str> = tables.iter().map(|t| t.scan()).collect();
    assert!(scans.windows(2).all(|w| w[0] < w[1]));
    // Built again one by one (fresh label tables and priors), a few scans come out identical.
    for table in tables.iter().step_by(30) {
        assert_eq!(&load_table(&data, table.scan()).unwrap(), table, "scan {}", table.scan());
    }
}
