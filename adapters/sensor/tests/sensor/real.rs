//! The annotated real scan 5q7pvUzZiYa (runs when `VLNBOUND_DATA` is set; skipped otherwise).

use vlnbound_r2r::connectivity::load_graph;
use vlnbound_sensor::real::load_annotated_scene;
use vlnbound_sensor::{Sensor, SensorConfig, instance_pixel_counts, visible_objects};

#[test]
fn annotated_scan_renders_objects_floor_and_walls() {
    let Some(data) = vlnbound_testkit::data_dir() else { return };
    let scan = "5q7pvUzZiYa";
    let (scene, table) = load_annotated_scene(&data, scan, true).unwrap();
    assert_eq!(scene.object_count() as usize, table.objects().len());
    assert!(scene.planes().len() >= 4, "at least two levels");
    let graph = load_graph(&data, scan).unwrap();
    let sensor =
        Sensor::new(SensorConfig { width: 80, height: 60, frames_per_turn: 12, ..SensorConfig::default() }).unwrap();
    let (mut agree, mut listed) = (0usize, 0usize);
    for i in (0..graph.len()).step_by(10) {
        let vp = graph.id(i as u32);
        let turn = sensor.render_turn(&scene, scan, vp, &graph.position(i as u32)).unwrap();
        let floor = turn.class_names.iter().position(|c| c == "floor").unwrap() as i32;
        // Below the horizon (a staircase viewpoint may see only walls and steps' boxes there).
        let floor_px =
            turn.truth.iter().flat_map(|t| &t.class_id[t.class_id.len() / 2..]).filter(|&&c| c == floor).count();
        assert!(floor_px > 0, "viewpoint {vp}: no floor below the horizon");
        assert!(instance_pixel_counts(&turn).iter().any(|c| c.object_index.is_none()), "viewpoint {vp}: no structure");
        let seen = visible_objects(&turn, 20);
        let ideal = table.visible_indices(vp);
        listed += ideal.len();
        agree += ideal.iter().filter(|i| seen.contains(i)).count();
    }
    eprintln!("REVERIE-visible objects also seen by the sensor (>= 20 px at 80 x 60): {agree} of {listed}");
    assert!(listed > 0 && agree * 3 >= listed, "{agree} of {listed}");
}
