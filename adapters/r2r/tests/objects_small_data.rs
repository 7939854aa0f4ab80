//! Object tables from small hand-made data directories: the estimator's geometry, the
//! `objects/<scan>.json` path, and errors that name the file and the item at fault.

mod eval_support;

use std::path::Path;

use eval_support::{scratch_dir, write};
use nalgebra::{Point3, Vector3};
use vlnbound_core::{BoxProvenance, ObjectTable, OrientedBox, SceneObject};
use vlnbound_r2r::objects::{ObjectSources, TableOptions, load_all_tables, load_table, scan_ids, table_path};

const LABELS: &str = "index\traw_category\tcategory\tcount\tnyuId\tnyu40id\tnyu40class\tmpcat40index\tmpcat40\n\
                      1\tchair\tchair\t9\t5\t5\tchair\t3\tchair\n\
                      2\tpicture\tpicture\t9\t64\t11\tpicture\t6\tpicture\n\
                      3\twall\twall\t9\t21\t1\twall\t1\twall\n";

/// Three annotated chairs (0.6 x 0.5 x 0.9 m, one of them rotated) and a wall give the priors.
const VLA: &str = "object_id,region_id,raw_label,object_bbox_cx,object_bbox_cy,object_bbox_cz,object_bbox_xlength,object_bbox_ylength,object_bbox_zlength,object_bbox_heading\n\
                   0,0,chair,0,0,0,0.6,0.5,0.9,0\n\
                   1,0,chair,1,0,0,0.5,0.6,0.9,1.57\n\
                   2,0,chair,2,0,0,0.6,0.5,0.9,0\n\
                   3,0,wall,0,0,0,5,0.1,3,0\n";

fn pose(x: f64, y: f64, z: f64) -> String {
    format!("[1,0,0,{x}, 0,1,0,{y}, 0,0,1,{z}, 0,0,0,1]")
}

/// Viewpoint `a` at (0, 0, 1.5) and `b` at (2, 2, 1.5); a chair at (0, 2, 1.5) seen straight
/// ahead from `a` (heading 0: view 12) and from `b` (heading 270: view 21), 2 m away from both;
/// a picture listed at `a` but visible in no view; a `gizmo` the label table does not know.
fn small_data_dir(name: &str) -> std::path::PathBuf {
    let d = scratch_dir(name);
    write(&d, "labels/matterport_category_mappings.tsv", LABELS);
    write(&d, "vla3d/Matterport/5q7pvUzZiYa/5q7pvUzZiYa_object_result.csv", VLA);
    let record = |id: &str, p: String| {
        format!(
            r#"{{"image_id":"{id}","pose":{p},"included":true,"visible":[true,true],"unobstructed":[true,true],"height":1.5}}"#
        )
    };
    write(
        &d,
        "mp3d/connectivity/tiny_connectivity.json",
        &format!("[{},{}]", record("a", pose(0.0, 0.0, 1.5)), record("b", pose(2.0, 2.0, 1.5))),
    );
    write(&d, "mp3d/connectivity/scans.txt", "tiny\n");
    let centred = "[300, 220, 40, 40]";
    write(
        &d,
        "reverie_bbox/tiny.json",
        &format!(
            r#"{{"b": {{"7": {{"name": "chair", "visible_pos": [21], "bbox2d": [{centred}]}}}},
                "a": {{"7": {{"name": "chair", "visible_pos": [12], "bbox2d": [{centred}]}},
                       "9": {{"name": "picture", "visible_pos": [], "bbox2d": []}},
                       "12": {{"name": "gizmo", "visible_pos": [12], "bbox2d": [[0, 0, 10, 10]]}}}}}}"#
        ),
    );
    let sectors = |entries: &str| format!("[{entries}, {{}}, {{}}, {{}}, {{}}, {{}}, {{}}, {{}}]");
    write(
        &d,
        "navgpt/objects_list/tiny.json",
        &format!(
            r#"{{"a": {}, "b": {}}}"#,
            sectors(r#"{"chair": {"heading": 1.0, "distance": 2.0}, "gizmo": {"heading": -40.0, "distance": 1.0}}"#),
            sectors(r#"{"chair": {"heading": 271.0, "distance": 2.0}}"#)
        ),
    );
    d
}

#[test]
fn estimated_box_lies_where_both_sightings_point() {
    let d = small_data_dir("estimate");
    let sources = ObjectSources::load(&d).unwrap();
    let (table, stats) = sources.build(&d, "tiny", &TableOptions::default()).unwrap();
    assert_eq!((stats.objects, stats.never_visible, stats.sightings, stats.sightings_without_distance), (2, 1, 3, 0));
    let ids: Vec<&str> = table.objects().iter().map(|o| o.id.as_str()).collect();
    assert_eq!(ids, ["7", "12"], "numeric id order");
    let chair = &table.objects()[0];
    assert_eq!(chair.visible_from, ["a", "b"]);
    assert_eq!(
        (chair.category.as_str(), chair.nyu40.as_deref(), chair.provenance),
        ("chair", Some("chair"), BoxProvenance::Estimated)
    );
    assert!((chair.bbox.center - Point3::new(0.0, 2.0, 1.5)).norm() < 1e-9, "{}", chair.bbox.center);
    // Size: the median chair (long side, short side, height), whatever the annotated yaw.
    assert!((chair.bbox.size - Vector3::new(0.6, 0.5, 0.9)).norm() < 1e-12, "{}", chair.bbox.size);
    // Seen along +y and along -x: the mean line of sight is diagonal, the long side across it.
    let long = chair.bbox.axis(0);
    assert!(
        (-long.x + long.y).abs() < 1e-9 && (long.x + long.y).abs() > 1.0,
        "long side {long} must be across (-1, 1)"
    );
    assert!(long.z.abs() < 1e-12, "upright");
    // The unknown name keeps its raw name, gets `unknown`, and the global (non-wall) median size.
    let gizmo = &table.objects()[1];
    assert_eq!((gizmo.category.as_str(), gizmo.nyu40.as_deref()), ("unknown", None));
    assert!((gizmo.bbox.size - Vector3::new(0.6, 0.5, 0.9)).norm() < 1e-12);
    assert_eq!(table.visible_from("a").count(), 2);
    assert_eq!(table.visible_from("b").map(|o| o.id.as_str()).collect::<Vec<_>>(), ["7"]);
}

#[test]
fn table_file_replaces_the_real_sources_and_must_name_its_scan() {
    let d = scratch_dir("table-file");
    let object = SceneObject {
        id: "1".into(),
        raw_name: "door".into(),
        category: "door".into(),
        nyu40: Some("door".into()),
        bbox: OrientedBox::from_yaw(Point3::new(1.0, 2.0, 1.0), Vector3::new(0.9, 0.1, 2.0), 0.5),
        provenance: BoxProvenance::Synthetic,
        visible_from: vec!["v0".into(), "v1".into()],
    };
    let table = ObjectTable::new("synth_0", vec![object]);
    write(&d, "objects/synth_0.json", &serde_json::to_string(&table).unwrap());
    // No labels, no REVERIE, no connectivity: the table file is all that is needed.
    assert_eq!(load_table(&d, "synth_0").unwrap(), table);
    assert_eq!(scan_ids(&d).unwrap(), ["synth_0"]);
    assert_eq!(load_all_tables(&d).unwrap(), vec![table.clone()]);
    let moved = serde_json::to_string(&table).unwrap().replace("synth_0", "synth_1");
    write(&d, "objects/synth_1.json", &moved.replacen("synth_1", "synth_9", 1));
    let e = load_table(&d, "synth_1").unwrap_err().to_string();
    assert!(e.contains(&table_path(&d, "synth_1").display().to_string()) && e.contains("synth_9"), "{e}");
}

fn error_of(d: &Path) -> String {
    let sources = ObjectSources::load(d).unwrap();
    sources.build(d, "tiny", &TableOptions::default()).unwrap_err().to_string()
}

#[test]
fn errors_name_the_file_the_viewpoint_and_the_object() {
    let d = small_data_dir("errors");
    let reverie = d.join("reverie_bbox/tiny.json");
    let original = std::fs::read_to_string(&reverie).unwrap();

    std::fs::write(&reverie, original.replace(r#""b": {"#, r#""zz": {"#)).unwrap();
    let e = error_of(&d);
    assert!(e.contains("reverie_bbox/tiny.json") && e.contains("`zz`") && e.contains("tiny_connectivity.json"), "{e}");

    std::fs::write(&reverie, original.replace(r#""visible_pos": [21]"#, r#""visible_pos": [21, 22]"#)).unwrap();
    let e = error_of(&d);
    assert!(e.contains("reverie_bbox/tiny.json") && e.contains("viewpoint `b`") && e.contains("object `7`"), "{e}");

    std::fs::write(&reverie, original.replace(r#""visible_pos": [21]"#, r#""visible_pos": [36]"#)).unwrap();
    assert!(error_of(&d).contains("view index 36"));

    let renamed = original.replacen(r#""name": "chair""#, r#""name": "sofa""#, 1);
    std::fs::write(&reverie, renamed).unwrap();
    let e = error_of(&d);
    assert!(e.contains("object `7`") && e.contains("`sofa`") && e.contains("`chair`"), "{e}");

    std::fs::write(&reverie, &original[..original.len() - 3]).unwrap();
    let e = error_of(&d);
    assert!(e.contains("reverie_bbox/tiny.json:"), "JSON errors carry file:line:column: {e}");
    std::fs::write(&reverie, &original).unwrap();

    let navgpt = d.join("navgpt/objects_list/tiny.json");
    let n = std::fs::read_to_string(&navgpt).unwrap();
    std::fs::write(&navgpt, n.replace(r#""distance": 1.0"#, r#""distance": -1.0"#)).unwrap();
    let e = error_of(&d);
    assert!(e.contains("objects_list/tiny.json") && e.contains("viewpoint `a`") && e.contains("`gizmo`"), "{e}");
    std::fs::write(&navgpt, n).unwrap();

    let vla = d.join("vla3d/Matterport/5q7pvUzZiYa/5q7pvUzZiYa_object_result.csv");
    std::fs::write(&vla, VLA.replace("2,0,chair,2,0,0,0.6", "2,0,chair,2,0,0,wide")).unwrap();
    let e = ObjectSources::load(&d).unwrap_err().to_string();
    assert!(
        e.contains("5q7pvUzZiYa_object_result.csv") && e.contains("line 4") && e.contains("object_bbox_xlength"),
        "{e}"
    );
}

#[test]
fn a_scan_without_navgpt_uses_the_default_distance() {
    let d = small_data_dir("no-navgpt");
    std::fs::remove_file(d.join("navgpt/objects_list/tiny.json")).unwrap();
    let (table, stats) = ObjectSources::load(&d).unwrap().build(&d, "tiny", &TableOptions::default()).unwrap();
    assert_eq!(stats.sightings_without_distance, stats.sightings);
    // Both sightings fall 1.54 m along their rays: the mean is off the true 2 m position.
    let c = table.objects()[0].bbox.center;
    let expected = (Point3::new(0.0, 1.54, 1.5).coords + Point3::new(0.46, 2.0, 1.5).coords) / 2.0;
    assert!((c.coords - expected).norm() < 1e-9, "{c}");
}
