//! The annotated scan 5q7pvUzZiYa: VLA-3D's box convention, and the box estimator checked
//! against the annotations.

mod eval_support;
mod objects_support;

use std::collections::BTreeMap;

use eval_support::data_dir;
use nalgebra::Point3;
use objects_support::median_and_percentile;
use vlnbound_core::BoxProvenance;
use vlnbound_r2r::objects::annotated::{read_vla3d_objects, vla3d_csv_path};
use vlnbound_r2r::objects::{ANNOTATED_SCAN, ObjectSources, TableOptions, load_table};

#[test]
fn vla3d_heading_is_a_counter_clockwise_yaw_that_reproduces_the_json_corners() {
    let Some(data) = data_dir() else { return };
    let objects = read_vla3d_objects(&vla3d_csv_path(&data, ANNOTATED_SCAN)).unwrap();
    assert_eq!(objects.len(), 411);
    let json_path = data.join("vla3d/Matterport/5q7pvUzZiYa/5q7pvUzZiYa_objects.json");
    let json: BTreeMap<String, BTreeMap<String, serde_json::Value>> =
        serde_json::from_slice(&std::fs::read(json_path).unwrap()).unwrap();
    let corners_by_id: BTreeMap<&str, Vec<Point3<f64>>> = json
        .values()
        .flat_map(|region| region.iter())
        .map(|(id, o)| {
            let corners = o["bbox"].as_array().unwrap().iter().map(|c| {
                let c: Vec<f64> = c.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
                Point3::new(c[0], c[1], c[2])
            });
            (id.as_str(), corners.collect())
        })
        .collect();
    let mut checked = 0;
    let mut worst_mirrored: f64 = 0.0;
    for o in &objects {
        let Some(expected) = corners_by_id.get(o.id.as_str()) else { continue };
        let ours = o.bbox.corners();
        // The JSON orders corners differently: compare as sets (each JSON corner has one of ours).
        for c in expected {
            let d = ours.iter().map(|p| (p - c).norm()).fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "object {} ({}): JSON corner {c} is {d} m from our nearest corner", o.id, o.raw_label);
        }
        // The clockwise reading of the heading would not reproduce them.
        let r = o.bbox.rotation.matrix();
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let mirrored = vlnbound_core::OrientedBox::from_yaw(o.bbox.center, o.bbox.size, -yaw);
        let m = expected
            .iter()
            .map(|c| mirrored.corners().iter().map(|p| (p - c).norm()).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        worst_mirrored = worst_mirrored.max(m);
        checked += 1;
    }
    assert_eq!(checked, 336, "every object of the JSON is in the CSV");
    assert!(worst_mirrored > 1.0, "a clockwise heading should misplace some corner by metres, got {worst_mirrored}");
}

#[test]
fn annotated_table_takes_vla3d_boxes_for_reverie_objects() {
    let Some(data) = data_dir() else { return };
    let table = load_table(&data, ANNOTATED_SCAN).unwrap();
    let vla: BTreeMap<String, _> = read_vla3d_objects(&vla3d_csv_path(&data, ANNOTATED_SCAN))
        .unwrap()
        .into_iter()
        .map(|o| (o.id.clone(), o))
        .collect();
    assert!(table.objects().len() > 100, "{} objects", table.objects().len());
    for o in table.objects() {
        assert_eq!(o.provenance, BoxProvenance::Annotated, "object {}", o.id);
        assert_eq!(o.bbox, vla[&o.id].bbox, "object {}", o.id);
        assert!(!o.visible_from.is_empty() && o.visible_from.windows(2).all(|w| w[0] < w[1]), "object {}", o.id);
        assert!(!o.raw_name.contains('#'));
        assert_ne!(o.category, "unknown", "object {} `{}`", o.id, o.raw_name);
    }
    let ids: Vec<u64> = table.objects().iter().map(|o| o.id.parse().unwrap()).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "objects are in numeric id order");
    // REVERIE's `sofa` is VLA-3D's `couch`: the table keeps REVERIE's name, the mapping its category.
    let sofa = table.objects().iter().find(|o| o.id == "317").unwrap();
    assert_eq!((sofa.raw_name.as_str(), sofa.category.as_str()), ("sofa", "sofa"));
    let viewpoint = &sofa.visible_from[0];
    assert!(table.visible_from(viewpoint).any(|o| o.id == "317"));
}

/// The estimator on the one scan where the truth is known. The bounds: REVERIE's objects are
/// within about 2 m of the camera and typically 0.5 m across (median long side 0.6 m); a median
/// error under 0.15 m keeps the estimated centre inside the true box for most objects, and
/// the 90th percentile under 0.5 m keeps even large, once-seen objects (whole counter runs,
/// cabinets of 4 m) within a box width. The naive estimate (the camera of a viewpoint that sees
/// the object) is printed as the baseline.
#[test]
fn estimated_centroids_match_the_annotated_boxes() {
    let Some(data) = data_dir() else { return };
    let sources = ObjectSources::load(&data).unwrap();
    let (estimated, stats) = sources
        .build(&data, ANNOTATED_SCAN, &TableOptions { annotated_boxes: false, ..TableOptions::default() })
        .unwrap();
    let (annotated, _) = sources.build(&data, ANNOTATED_SCAN, &TableOptions::default()).unwrap();
    assert_eq!(stats.estimated, stats.objects);
    assert_eq!(estimated.objects().len(), annotated.objects().len());
    let positions = vlnbound_r2r::objects::sources::read_positions(&vlnbound_r2r::connectivity::connectivity_path(
        &data,
        ANNOTATED_SCAN,
    ))
    .unwrap();
    let (mut errors, mut baseline, mut inside) = (Vec::new(), Vec::new(), 0usize);
    let mut yaw_errors_deg = Vec::new();
    for (e, a) in estimated.objects().iter().zip(annotated.objects()) {
        assert_eq!(e.id, a.id);
        assert_eq!(e.visible_from, a.visible_from);
        assert_eq!(e.provenance, BoxProvenance::Estimated);
        let err = (e.bbox.center - a.bbox.center).norm();
        errors.push(err);
        inside += usize::from(a.bbox.contains(&e.bbox.center));
        baseline.push((positions[&e.visible_from[0]] - a.bbox.center).norm());
        // Yaw of the long horizontal side, for elongated annotated boxes (modulo 180 degrees).
        let s = a.bbox.size;
        if s.x.max(s.y) > 1.5 * s.x.min(s.y) {
            let long = if s.x >= s.y { a.bbox.axis(0) } else { a.bbox.axis(1) };
            let est = e.bbox.axis(0);
            let cos = (long.x * est.x + long.y * est.y).abs() / (long.xy().norm() * est.xy().norm());
            yaw_errors_deg.push(cos.clamp(0.0, 1.0).acos().to_degrees());
        }
    }
    let n = errors.len();
    let (median, p90) = median_and_percentile(errors, 90.0);
    let (base_median, _) = median_and_percentile(baseline, 90.0);
    let (yaw_median, _) = median_and_percentile(yaw_errors_deg.clone(), 90.0);
    println!(
        "5q7pvUzZiYa: {n} objects, centroid error median {median:.3} m, p90 {p90:.3} m; centre inside the true box for {inside} ({:.0}%); \
         baseline (camera position) median {base_median:.2} m; yaw error of {} elongated boxes median {yaw_median:.1} deg; \
         {} of {} sightings without a NavGPT distance",
        100.0 * inside as f64 / n as f64,
        yaw_errors_deg.len(),
        stats.sightings_without_distance,
        stats.sightings
    );
    assert!(n > 100);
    assert!(median < 0.15, "median centroid error {median} m");
    assert!(p90 < 0.5, "90th percentile centroid error {p90} m");
    assert!(median < 0.2 * base_median, "the estimate must beat the camera position by far");
    assert!(yaw_median < 35.0, "median yaw error {yaw_median} deg (random: 45)");
}

/// REVERIE lists no doors; on the annotated scan the option adds them from VLA-3D.
#[test]
fn unlisted_annotated_objects_add_the_doors_reverie_leaves_out() {
    let Some(data) = data_dir() else { return };
    let sources = ObjectSources::load(&data).unwrap();
    let (plain, plain_stats) = sources.build(&data, ANNOTATED_SCAN, &TableOptions::default()).unwrap();
    let options = TableOptions { unlisted_annotated: true, ..TableOptions::default() };
    let (with, stats) = sources.build(&data, ANNOTATED_SCAN, &options).unwrap();
    assert_eq!(plain_stats.unlisted_annotated, 0);
    assert!(
        plain.objects().iter().all(|o| o.category != "door" || o.raw_name.contains("sliding")),
        "REVERIE has no plain doors"
    );
    assert_eq!(with.objects().len(), plain.objects().len() + stats.unlisted_annotated);
    let doors: Vec<_> = with
        .objects()
        .iter()
        .filter(|o| o.category == "door" && !plain.objects().iter().any(|p| p.id == o.id))
        .collect();
    println!(
        "5q7pvUzZiYa: {} unlisted annotated objects added, {} of them doors or door frames",
        stats.unlisted_annotated,
        doors.len()
    );
    assert!(doors.len() >= 10, "{} doors", doors.len());
    let graph = vlnbound_r2r::connectivity::load_graph(&data, ANNOTATED_SCAN).unwrap();
    for o in with.objects() {
        assert_eq!(o.provenance, BoxProvenance::Annotated);
        assert!(!o.visible_from.is_empty() && o.visible_from.windows(2).all(|w| w[0] < w[1]));
        if plain.objects().iter().any(|p| p.id == o.id) {
            continue;
        }
        // Added objects are landmarks, near every viewpoint said to see them.
        assert!(
            !["wall", "floor", "ceiling", "objects", "misc", "unlabeled"].contains(&o.category.as_str()),
            "{} {}",
            o.id,
            o.raw_name
        );
        for v in &o.visible_from {
            let camera = graph.position(graph.index_of(v).unwrap());
            let d = o.bbox.distance_to(&camera);
            assert!(d <= 2.0, "{} {}: viewpoint {v} is {d} m away", o.id, o.raw_name);
        }
    }
    let ids: Vec<u64> = with.objects().iter().map(|o| o.id.parse().unwrap()).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]));
}
