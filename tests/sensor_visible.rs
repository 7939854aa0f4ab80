//! Sensor-visible ideal observations (`dataset.ideal = "sensor"`): every viewpoint's ideal set
//! is exactly what its turn sees (at least N instance pixels), openings keep the table's
//! visibility, the comparison counts add up, and a run with it goes through.

use std::collections::BTreeSet;

use vlnbound::config::DatasetSpec;
use vlnbound::run::{ExperimentEpisodes, Geometry};
use vlnbound_core::Split;
use vlnbound_sensor::{Sensor, SensorConfig, SensorScene, is_open_class, visible_objects};

fn small_sensor() -> SensorConfig {
    SensorConfig { width: 48, height: 36, frames_per_turn: 12, ..SensorConfig::default() }
}

fn episodes() -> ExperimentEpisodes {
    let spec = DatasetSpec::Synthetic {
        seed: 5,
        world_seeds: vec![],
        houses: 3,
        split: Split::ValUnseen,
        episodes: vec![],
        sample: None,
        sample_seed: 0,
    };
    ExperimentEpisodes::load(&spec, None).unwrap()
}

#[test]
fn every_ideal_set_is_what_the_turn_sees() {
    let table_mode = episodes();
    let Geometry::Synthetic(world) = &table_mode.geometry else { panic!("synthetic geometry expected") };
    let world = world.clone();
    let min_pixels = 30;
    let (sensed, cmp) = episodes().with_sensor_visible(&small_sensor(), min_pixels, None).unwrap();
    let sensor = Sensor::new(small_sensor()).unwrap();
    let (mut table_pairs, mut sensor_pairs, mut viewpoints, mut changed) = (0, 0, 0, 0);
    for (scan, scene) in &sensed.scenes {
        let before = &table_mode.scenes[scan];
        let solids = SensorScene::from_synth_house(world.house(scan).unwrap()).unwrap();
        let objects = scene.objects().objects();
        for node in 0..scene.graph().len() as u32 {
            let vp = scene.graph().id(node);
            let turn = sensor.render_turn(&solids, scan, vp, &scene.graph().position(node)).unwrap();
            let listed: BTreeSet<u32> = before.objects().visible_indices(vp).iter().copied().collect();
            let mut expected: BTreeSet<u32> = visible_objects(&turn, min_pixels)
                .into_iter()
                .filter(|&i| !is_open_class(&objects[i as usize].raw_name))
                .collect();
            expected.extend(listed.iter().copied().filter(|&i| is_open_class(&objects[i as usize].raw_name)));
            let got: BTreeSet<u32> = scene.objects().visible_indices(vp).iter().copied().collect();
            assert_eq!(got, expected, "{scan} {vp}");
            assert_eq!(scene.visible_count(node), got.len());
            changed += usize::from(got != listed);
            table_pairs += listed.len();
            sensor_pairs += got.len();
            viewpoints += 1;
        }
    }
    assert_eq!((cmp.viewpoints, cmp.table_pairs, cmp.sensor_pairs), (viewpoints, table_pairs, sensor_pairs));
    assert!(cmp.common_pairs <= table_pairs.min(sensor_pairs));
    assert!(changed > 0, "the sensor's sets equal the table's everywhere: nothing was measured");
    // The sensor sees farther than the table's 3 m rule.
    assert!(cmp.sensor_distances_m.last().unwrap() > &3.0);
    assert!(cmp.table_distances_m.iter().all(|d| *d <= 3.0 + 1e-9));
}

#[test]
fn a_run_with_sensor_visible_ideal_objects_goes_through() {
    let dir = vlnbound_testkit::TempDir::new("harness", "sensor-visible");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"sv\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 3\nsplit = \"val_unseen\"\n\
         sample = 9\nideal = \"sensor\"\nideal_min_pixels = 30\n[sensor]\nwidth = 48\nheight = 36\nframes_per_turn = 12\n\
         [[arms]]\nname = \"mask\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    let o = std::process::Command::new(vlnbound_testkit::vlnbound_bin!())
        .args(["run", &exp.to_string_lossy(), "--out", &out.to_string_lossy(), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert_eq!(results.lines().count(), 9);
    assert!(results.lines().all(|l| !l.contains("\"outcome\":\"failed\"")));
}

#[test]
fn the_turns_rendered_for_visibility_serve_the_detector_arms_without_rendering_again() {
    use vlnbound_core::FrameSource as _;
    let world = episodes();
    let frames = vlnbound::run::frames::SensorFrames::new(&small_sensor(), 1 << 30, &world, "test").unwrap();
    let (sensed, cmp) = world.with_sensor_visible(&small_sensor(), 30, Some(&frames)).unwrap();
    let s = frames.stats();
    assert_eq!((s.renders, s.cached_turns), (0, cmp.viewpoints), "{s:?}");
    // A viewpoint's frames come from the cache, and are the turn the sensor renders there.
    let (scan, scene) = sensed.scenes.iter().next().unwrap();
    let (vp, at) = (scene.graph().id(0), scene.graph().position(0));
    let got = frames.frames(scan, vp, &at).unwrap();
    let Geometry::Synthetic(w) = &sensed.geometry else { panic!("synthetic geometry expected") };
    let solids = SensorScene::from_synth_house(w.house(scan).unwrap()).unwrap();
    let fresh = Sensor::new(small_sensor()).unwrap().render_turn(&solids, scan, vp, &at).unwrap();
    assert_eq!(&got[..], &fresh.frames[..]);
    let s = frames.stats();
    assert_eq!((s.renders, s.hits), (0, 1), "{s:?}");
}
