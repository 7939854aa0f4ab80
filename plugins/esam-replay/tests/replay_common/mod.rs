//! Helpers shared by this crate's integration tests: seeded random recordings, writers of both
//! formats (the NPZ one builds the zip by hand-picked options, as numpy does: zip64 local
//! headers, stored or deflated), the module, its inputs, and the Python rule.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use vlnbound_esam_replay::EsamReplay;
use vlnbound_esam_replay::npy::{NpyArray, NpyData};
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::PerceptionInput;
use vlnbound_plugin_sdk::nalgebra::Point3;

/// One detection as a test writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Det {
    pub viewpoint: String,
    pub label: String,
    pub score: f64,
    pub bbox: [f64; 6],
    pub instance: Option<i64>,
}

pub const CLASSES: [&str; 6] = ["chair", "table", "door", "sofa", "bed", "cabinet"];

/// `n` random detections over `viewpoints`, with instance ids when `instances`. Scores are
/// multiples of 1/64 (exact in f32), so both formats hold the same value.
pub fn random_dets(seed: u64, viewpoints: &[&str], n: usize, instances: bool) -> Vec<Det> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let lo: [f64; 3] = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
            let size: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.0..2.0));
            Det {
                viewpoint: viewpoints[rng.random_range(0..viewpoints.len())].to_string(),
                label: CLASSES[rng.random_range(0..CLASSES.len())].to_string(),
                score: f64::from(rng.random_range(0..=64u32)) / 64.0,
                bbox: [lo[0], lo[1], lo[2], lo[0] + size[0], lo[1] + size[1], lo[2] + size[2]],
                instance: instances.then_some(k as i64 * 3 + 1),
            }
        })
        .collect()
}

/// The JSON recording of `dets`, with every viewpoint of `viewpoints` present (some empty).
pub fn json_recording(vocabulary: Option<&str>, viewpoints: &[&str], dets: &[Det]) -> Value {
    let mut vps = serde_json::Map::new();
    for vp in viewpoints {
        let list: Vec<Value> = dets
            .iter()
            .filter(|d| d.viewpoint == *vp)
            .map(|d| {
                let mut o = json!({"label": d.label, "score": d.score, "bbox": d.bbox});
                if let Some(i) = d.instance {
                    o["instance"] = json!(i);
                }
                o
            })
            .collect();
        vps.insert(vp.to_string(), Value::Array(list));
    }
    let mut doc = json!({"format": "vlnbound-detections/1", "viewpoints": vps});
    if let Some(v) = vocabulary {
        doc["vocabulary"] = json!(v);
    }
    doc
}

pub fn write_json(dir: &Path, scan: &str, doc: &Value) -> PathBuf {
    let path = dir.join(format!("{scan}.json"));
    std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    path
}

/// A zip of `.npy` entries, as `np.savez` (stored) or `np.savez_compressed` (deflated) writes.
pub fn npz_bytes(arrays: &[(&str, NpyArray)], compressed: bool) -> Vec<u8> {
    let method = if compressed { zip::CompressionMethod::Deflated } else { zip::CompressionMethod::Stored };
    // numpy opens every entry with force_zip64=True: zip64 extra fields in the local headers.
    let options = zip::write::SimpleFileOptions::default().compression_method(method).large_file(true);
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, a) in arrays {
        w.start_file(format!("{name}.npy"), options).unwrap();
        w.write_all(&a.to_bytes()).unwrap();
    }
    w.finish().unwrap().into_inner()
}

pub fn f64s(shape: Vec<usize>, v: Vec<f64>) -> NpyArray {
    NpyArray { shape, data: NpyData::F64(v) }
}
pub fn f32s(shape: Vec<usize>, v: Vec<f32>) -> NpyArray {
    NpyArray { shape, data: NpyData::F32(v) }
}
pub fn i64s(shape: Vec<usize>, v: Vec<i64>) -> NpyArray {
    NpyArray { shape, data: NpyData::I64(v) }
}

/// How an NPZ recording is written.
#[derive(Debug, Clone, Copy)]
pub struct NpzStyle {
    pub compressed: bool,
    pub f32_boxes: bool,
}

/// The arrays and the sidecar of `dets` (`classes` and `viewpoints` as the string tables).
pub fn npz_recording(viewpoints: &[&str], dets: &[Det], style: NpzStyle) -> (Vec<(&'static str, NpyArray)>, Value) {
    let n = dets.len();
    let vp: Vec<i64> = dets.iter().map(|d| viewpoints.iter().position(|v| *v == d.viewpoint).unwrap() as i64).collect();
    let labels: Vec<i64> = dets.iter().map(|d| CLASSES.iter().position(|c| *c == d.label).unwrap() as i64).collect();
    let boxes: Vec<f64> = dets.iter().flat_map(|d| d.bbox).collect();
    let bbox = if style.f32_boxes {
        f32s(vec![n, 6], boxes.iter().map(|v| *v as f32).collect())
    } else {
        f64s(vec![n, 6], boxes)
    };
    let mut arrays = vec![
        ("viewpoint", i64s(vec![n], vp)),
        ("pred_bbox", bbox),
        ("labels", i64s(vec![n], labels)),
        ("scores", f32s(vec![n], dets.iter().map(|d| d.score as f32).collect())),
    ];
    if dets.iter().all(|d| d.instance.is_some()) && !dets.is_empty() {
        arrays.push(("instance", i64s(vec![n], dets.iter().filter_map(|d| d.instance).collect())));
    }
    let sidecar = json!({"format": "vlnbound-detections/1", "viewpoints": viewpoints, "classes": CLASSES});
    (arrays, sidecar)
}

pub fn write_npz(dir: &Path, scan: &str, arrays: &[(&str, NpyArray)], sidecar: &Value, compressed: bool) -> PathBuf {
    let path = dir.join(format!("{scan}.npz"));
    std::fs::write(&path, npz_bytes(arrays, compressed)).unwrap();
    std::fs::write(dir.join(format!("{scan}.npz.json")), serde_json::to_vec(sidecar).unwrap()).unwrap();
    path
}

/// The module on `dir` with `extra` parameters.
pub fn module(dir: &Path, extra: Value) -> EsamReplay {
    let mut table = json!({"dir": dir});
    if let Value::Object(m) = extra {
        table.as_object_mut().unwrap().extend(m);
    }
    EsamReplay::from_params(&table).unwrap_or_else(|e| panic!("{table}: {e}"))
}

pub fn input(scan: &str, viewpoint: &str) -> PerceptionInput {
    input_with_objects(scan, viewpoint, &[])
}

/// An input whose viewpoint sees objects `"0"` to `"999"` (every id the generated recordings
/// use), so recorded instance ids pass on as object ids.
pub fn input_seeing_ids(scan: &str, viewpoint: &str) -> PerceptionInput {
    let ids: Vec<String> = (0..1000).map(|k| k.to_string()).collect();
    input_with_objects(scan, viewpoint, &ids.iter().map(String::as_str).collect::<Vec<_>>())
}

/// An input whose viewpoint sees objects with these ids (recorded instance ids that name them
/// are passed on as `object_id`).
pub fn input_with_objects(scan: &str, viewpoint: &str, ids: &[&str]) -> PerceptionInput {
    let object = |id: &&str| vlnbound_plugin_sdk::core::SceneObject {
        id: id.to_string(),
        raw_name: "chair".into(),
        category: "chair".into(),
        nyu40: None,
        bbox: vlnbound_plugin_sdk::core::OrientedBox::axis_aligned(
            Point3::origin(),
            vlnbound_plugin_sdk::nalgebra::Vector3::repeat(0.5),
        ),
        provenance: vlnbound_plugin_sdk::core::BoxProvenance::Synthetic,
        visible_from: vec![viewpoint.to_string()],
    };
    PerceptionInput {
        scan: scan.into(),
        viewpoint: viewpoint.into(),
        t: 0,
        position_in_world: Point3::origin(),
        heading_rad: 0.0,
        ideal: ids.iter().map(object).collect(),
        frames: Default::default(),
    }
}

/// `$VLNBOUND_PYTHON` (a Python with numpy, from `scripts/setup/python.sh`); `None` with a
/// notice when unset, unless `VLNBOUND_REQUIRE_PYTHON=1`, which makes it a failure.
pub fn python(what: &str) -> Option<PathBuf> {
    vlnbound_testkit::python(what)
}

/// Runs `script` with `python`, arguments `args`; panics with its output when it fails.
pub fn run_python(python: &Path, script: &str, args: &[&std::ffi::OsStr]) -> String {
    let out = std::process::Command::new(python).arg("-c").arg(script).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "python failed: {text}");
    text
}
