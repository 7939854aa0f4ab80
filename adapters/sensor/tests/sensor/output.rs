//! Writers: NPZ round trip (in Rust, and with numpy when available) and PNGs.

use std::process::Command;

use vlnbound_sensor::{DepthNoise, RedwoodNoise, SensorConfig, read_npz, write_npz, write_pngs};
use vlnbound_testkit::TempDir;

use crate::common::{house_turn, small_config};

#[test]
fn npz_round_trips_in_rust() {
    let dir = TempDir::new("sensor", "npz");
    let config = SensorConfig { noise: DepthNoise::Redwood(RedwoodNoise::default()), ..small_config() };
    let turn = house_turn(config, 0);
    let path = dir.0.join("turn.npz");
    write_npz(&path, &turn).unwrap();
    let a = read_npz(&path).unwrap();
    let (n, h, w) = (turn.frames.len(), 60, 80);
    assert_eq!(a["depth_m"].shape, vec![n, h, w]);
    assert_eq!(a["rgb"].shape, vec![n, h, w, 3]);
    let depth = a["depth_m"].to_f32().unwrap();
    assert_eq!(depth, turn.frames.iter().flat_map(|f| f.depth_m.clone()).collect::<Vec<_>>());
    let clean = a["depth_clean_m"].to_f32().unwrap();
    assert_eq!(clean, turn.truth.iter().flat_map(|t| t.depth_m.clone()).collect::<Vec<_>>());
    assert_eq!(a["rgb"].data, turn.frames.iter().flat_map(|f| f.rgb.clone().unwrap()).collect::<Vec<_>>());
    assert_eq!(a["instance"].to_i32().unwrap(), turn.truth.iter().flat_map(|t| t.instance.clone()).collect::<Vec<_>>());
    assert_eq!(a["class"].to_i32().unwrap(), turn.truth.iter().flat_map(|t| t.class_id.clone()).collect::<Vec<_>>());
    let poses = a["world_from_camera"].to_f64().unwrap();
    let m = turn.frames[3].world_from_camera.to_homogeneous();
    assert_eq!(&poses[48..64], (0..16).map(|i| m[(i / 4, i % 4)]).collect::<Vec<_>>().as_slice());
    let k = a["intrinsics"].to_f64().unwrap();
    assert!((k[0] - 40.0).abs() < 1e-9 && k[2] == 40.0 && k[5] == 30.0 && k[8] == 1.0, "{k:?}");
    let names: Vec<String> = serde_json::from_slice(&a["class_names_json"].data).unwrap();
    assert_eq!(names, turn.class_names);
    let meta: serde_json::Value = serde_json::from_slice(&a["meta_json"].data).unwrap();
    assert_eq!(meta["viewpoint_id"], turn.viewpoint_id.as_str());
    // Equal turns give equal files.
    let again = dir.0.join("again.npz");
    write_npz(&again, &turn).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&again).unwrap());
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn npz_loads_with_numpy() {
    let python = std::env::var("VLNBOUND_PYTHON").unwrap_or_else(|_| "python3".into());
    let has_numpy = Command::new(&python).args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success());
    if !has_numpy {
        eprintln!("notice: `{python}` has no numpy (set VLNBOUND_PYTHON); skipping the numpy NPZ check");
        return;
    }
    let dir = TempDir::new("sensor", "npz-numpy");
    let turn = house_turn(small_config(), 0);
    let path = dir.0.join("turn.npz");
    write_npz(&path, &turn).unwrap();
    let script = r#"
import json, sys
import numpy as np
z = np.load(sys.argv[1])
n = int(sys.argv[2])
assert z["depth_m"].shape == (n, 60, 80) and z["depth_m"].dtype == np.float32
assert z["rgb"].shape == (n, 60, 80, 3) and z["rgb"].dtype == np.uint8
assert z["instance"].dtype == np.int32 and z["class"].shape == (n, 60, 80)
assert z["world_from_camera"].shape == (n, 4, 4)
assert np.allclose(z["world_from_camera"][:, 3], [0, 0, 0, 1])
names = json.loads(bytes(z["class_names_json"]))
assert "wall" in names and "floor" in names
inst, cls = z["instance"], z["class"]
assert ((inst < 0) == (cls < 0)).all()
assert float(z["depth_m"].max()) <= 10.0
print(float(z["depth_m"].sum()), int((inst >= 0).sum()))
"#;
    let out =
        Command::new(&python).arg("-c").arg(script).arg(&path).arg(turn.frames.len().to_string()).output().unwrap();
    assert!(out.status.success(), "numpy check failed: {}", String::from_utf8_lossy(&out.stderr));
    let printed = String::from_utf8_lossy(&out.stdout);
    let mut parts = printed.split_whitespace();
    let sum: f64 = parts.next().unwrap().parse().unwrap();
    let hits: usize = parts.next().unwrap().parse().unwrap();
    let rust_sum: f64 = turn.frames.iter().flat_map(|f| &f.depth_m).map(|&d| f64::from(d)).sum();
    assert!((sum - rust_sum).abs() < 1e-3 * rust_sum.max(1.0), "{sum} vs {rust_sum}");
    assert_eq!(hits, turn.truth.iter().flat_map(|t| &t.instance).filter(|&&i| i >= 0).count());
}

#[test]
fn pngs_are_written_and_decode() {
    let dir = TempDir::new("sensor", "png");
    let turn = house_turn(small_config(), 0);
    let written = write_pngs(&dir.0, &turn).unwrap();
    assert_eq!(written.len(), 3 * turn.frames.len() + 3);
    for (name, w, h) in [("f000_rgb.png", 80, 60), ("f007_instance.png", 80, 60), ("sheet_depth.png", 640, 60)] {
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(dir.0.join(name)).unwrap()));
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (w, h), "{name}");
    }
}
