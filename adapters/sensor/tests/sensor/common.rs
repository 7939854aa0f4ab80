//! Shared fixtures: a box scene with known geometry and one synthetic house.

use std::sync::OnceLock;

use nalgebra::{Point3, Vector3};
use vlnbound_core::{BoxProvenance, ObjectTable, OrientedBox, SceneObject};
use vlnbound_sensor::{Level, SensorConfig, SensorScene, Turn};
use vlnbound_synth::{House, SynthConfig, World};

/// Floor at 0, ceiling at 3 m.
pub const LEVEL: Level = Level { floor_z_m: 0.0, ceiling_z_m: 3.0 };
/// The camera of the box scene.
pub const CAMERA: Point3<f64> = Point3::new(0.0, 0.0, 1.5);

pub fn object(id: usize, raw_name: &str, bbox: OrientedBox) -> SceneObject {
    SceneObject {
        id: id.to_string(),
        raw_name: raw_name.to_string(),
        category: raw_name.to_string(),
        nyu40: None,
        bbox,
        provenance: BoxProvenance::Synthetic,
        visible_from: Vec::new(),
    }
}

/// A cabinet whose near face is the plane y = 3.5 straight ahead of [`CAMERA`] (heading 0), and
/// a chair to the right (heading 90 degrees) at 2 m.
pub fn box_scene() -> (ObjectTable, SensorScene) {
    let cabinet = OrientedBox::axis_aligned(Point3::new(0.0, 4.0, 1.5), Vector3::new(2.0, 1.0, 2.0));
    let chair = OrientedBox::from_yaw(Point3::new(2.3, 0.0, 0.5), Vector3::new(0.6, 0.6, 1.0), 0.3);
    let table = ObjectTable::new("boxes", vec![object(0, "cabinet", cabinet), object(1, "chair", chair)]);
    let scene = SensorScene::from_object_table(&table, &[LEVEL]).unwrap();
    (table, scene)
}

/// House 0 of the default synthetic world (generated once per test binary).
pub fn house() -> &'static House {
    static HOUSE: OnceLock<House> = OnceLock::new();
    HOUSE.get_or_init(|| World::generate_house(&SynthConfig::default(), 0).unwrap())
}

/// A small config for fast tests: 80 x 60, 8 frames per turn.
pub fn small_config() -> SensorConfig {
    SensorConfig { width: 80, height: 60, frames_per_turn: 8, ..SensorConfig::default() }
}

/// Renders the turn at the house's viewpoint `k`.
pub fn house_turn(config: SensorConfig, k: usize) -> Turn {
    let h = house();
    let scene = SensorScene::from_synth_house(h).unwrap();
    let vp = &h.viewpoints()[k];
    vlnbound_sensor::Sensor::new(config).unwrap().render_turn(&scene, h.scan(), &vp.id, &vp.position_in_world).unwrap()
}
