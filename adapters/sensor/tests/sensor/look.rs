//! Renders a synthetic viewpoint and one of 5q7pvUzZiYa to PNGs for a person to look at:
//! `VLNBOUND_SENSOR_LOOK=/tmp/sensor-look cargo test -p vlnbound-sensor -- --ignored look`.

use std::path::PathBuf;

use vlnbound_sensor::real::load_annotated_scene;
use vlnbound_sensor::{Sensor, SensorConfig, SensorScene, write_npz, write_pngs};

use crate::common::house;

#[test]
#[ignore = "writes PNGs for inspection; set VLNBOUND_SENSOR_LOOK"]
fn look() {
    let Some(out) = std::env::var_os("VLNBOUND_SENSOR_LOOK").map(PathBuf::from) else {
        eprintln!("notice: VLNBOUND_SENSOR_LOOK is not set; nothing written");
        return;
    };
    let sensor = Sensor::new(SensorConfig::default()).unwrap();
    let h = house();
    let scene = SensorScene::from_synth_house(h).unwrap();
    let k: usize = std::env::var("VLNBOUND_SENSOR_LOOK_VP").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let vp = &h.viewpoints()[k % h.viewpoints().len()];
    let turn = sensor.render_turn(&scene, h.scan(), &vp.id, &vp.position_in_world).unwrap();
    write_pngs(&out.join("synth"), &turn).unwrap();
    write_npz(&out.join("synth.npz"), &turn).unwrap();
    let Some(data) = vlnbound_testkit::data_dir() else { return };
    let scan = "5q7pvUzZiYa";
    let graph = vlnbound_r2r::connectivity::load_graph(&data, scan).unwrap();
    let i = (k % graph.len()) as u32;
    for (walls, name) in [(true, "real"), (false, "real-nowalls")] {
        let (scene, _) = load_annotated_scene(&data, scan, walls).unwrap();
        let turn = sensor.render_turn(&scene, scan, graph.id(i), &graph.position(i)).unwrap();
        write_pngs(&out.join(name), &turn).unwrap();
        write_npz(&out.join(format!("{name}.npz")), &turn).unwrap();
    }
}
