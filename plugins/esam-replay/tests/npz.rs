//! The NPZ reader: on archives built here (always), and on files numpy itself writes
//! (`np.savez`, `np.savez_compressed`, `np.save`: every dtype, both memory orders, empty arrays,
//! and a whole recording against its JSON twin), which need `VLNBOUND_PYTHON` (a Python with
//! numpy) and are skipped with a notice without it, unless `VLNBOUND_REQUIRE_PYTHON=1`.

mod replay_common;

use replay_common::*;
use serde_json::{Value, json};
use vlnbound_esam_replay::npy::{NpyData, parse_npy};
use vlnbound_esam_replay::read_arrays;
use vlnbound_plugin_sdk::core::Perception;
use vlnbound_testkit::TempDir;

#[test]
fn hand_built_archives_are_read_without_python() {
    let tmp = TempDir::new("esam-replay", "npz-hand");
    let path = tmp.0.join("a.npz");
    let arrays = [
        ("viewpoint", i64s(vec![3], vec![2, 0, 1])),
        ("pred_bbox", f32s(vec![3, 6], (0..18).map(|v| v as f32 * 0.5).collect())),
        ("scores", f64s(vec![0], vec![])),
    ];
    for compressed in [false, true] {
        let mut bytes = npz_bytes(&arrays, compressed);
        // An entry that is not an array at all: never read unless asked for.
        let mut w = zip::ZipWriter::new_append(std::io::Cursor::new(std::mem::take(&mut bytes))).unwrap();
        w.start_file("notes.txt", zip::write::SimpleFileOptions::default()).unwrap();
        std::io::Write::write_all(&mut w, b"free text").unwrap();
        let bytes = w.finish().unwrap().into_inner();
        let got = read_arrays(&path, &bytes, &["viewpoint", "pred_bbox", "scores", "labels"]).unwrap();
        assert_eq!(got.keys().collect::<Vec<_>>(), ["pred_bbox", "scores", "viewpoint"], "absent names are left out");
        for (name, a) in &arrays {
            assert_eq!(&got[*name], a, "compressed {compressed}: {name}");
        }
        let e = read_arrays(&path, &bytes, &["notes.txt"]).unwrap();
        assert!(e.is_empty(), "entries are looked up as <name>.npy");
    }
}

/// Writes seeded random arrays of every dtype, in both orders, with both savez flavours, and
/// the values (`tolist()`, floats widened exactly to float64) to `<dir>/expected.json`.
const WRITER: &str = r#"
import json, sys
import numpy as np
d = sys.argv[1]
rng = np.random.default_rng(7)
arrays = {
    "f4": rng.standard_normal((5, 6)).astype(np.float32),
    "f8": rng.standard_normal((3, 6)) * 1e3,
    "i8": rng.integers(-2**62, 2**62, size=7, dtype=np.int64),
    "i4": rng.integers(-2**31, 2**31 - 1, size=4, dtype=np.int32),
    "fortran": np.asfortranarray(rng.standard_normal((3, 4))),
    "fortran3": np.asfortranarray(np.arange(24, dtype=np.int64).reshape(2, 3, 4)),
    "empty": np.zeros((0, 6)),
    "scalar": np.float64(2.5),
    "names": np.array(["chair", "door"]),
}
assert not arrays["fortran"].flags.c_contiguous
np.savez(f"{d}/stored.npz", **arrays)
np.savez_compressed(f"{d}/deflated.npz", **arrays)
np.save(f"{d}/single.npy", arrays["f4"])
expected = {k: {"shape": list(np.shape(v)), "values": np.asarray(v).ravel(order="C").tolist(),
                "descr": np.lib.format.dtype_to_descr(np.asarray(v).dtype)}
            for k, v in arrays.items() if k != "names"}
json.dump(expected, open(f"{d}/expected.json", "w"))
"#;

#[test]
fn arrays_numpy_writes_are_read_exactly() {
    let Some(python) = python("the numpy NPZ test") else { return };
    let tmp = TempDir::new("esam-replay", "numpy-arrays");
    run_python(&python, WRITER, &[tmp.0.as_os_str()]);
    let expected: Value = serde_json::from_slice(&std::fs::read(tmp.0.join("expected.json")).unwrap()).unwrap();
    let names: Vec<&str> = expected.as_object().unwrap().keys().map(String::as_str).collect();
    for file in ["stored.npz", "deflated.npz"] {
        let path = tmp.0.join(file);
        let arrays = read_arrays(&path, &std::fs::read(&path).unwrap(), &names).unwrap();
        assert_eq!(arrays.len(), names.len(), "{file}");
        for name in &names {
            let (a, e) = (&arrays[*name], &expected[*name]);
            let shape: Vec<usize> = serde_json::from_value(e["shape"].clone()).unwrap();
            assert_eq!(a.shape, shape, "{file} {name}");
            let descr = e["descr"].as_str().unwrap();
            assert_eq!(a.descr(), descr, "{file} {name}");
            match &a.data {
                NpyData::F32(_) | NpyData::F64(_) => {
                    let want: Vec<f64> = serde_json::from_value(e["values"].clone()).unwrap();
                    assert_eq!(a.floats().unwrap(), want, "{file} {name}");
                }
                NpyData::I32(_) | NpyData::I64(_) => {
                    let want: Vec<i64> = serde_json::from_value(e["values"].clone()).unwrap();
                    assert_eq!(a.ints().unwrap(), want, "{file} {name}");
                }
            }
        }
        // A unicode array is refused with a pointer to the sidecar.
        let e = read_arrays(&path, &std::fs::read(&path).unwrap(), &["names"]).unwrap_err().to_string();
        assert!(e.contains(file) && e.contains("array `names`") && e.contains("sidecar"), "{e}");
    }
    let single = tmp.0.join("single.npy");
    let a = parse_npy(&single, "single", &std::fs::read(&single).unwrap()).unwrap();
    let want: Vec<f64> = serde_json::from_value(expected["f4"]["values"].clone()).unwrap();
    assert_eq!((a.shape.as_slice(), a.floats().unwrap()), (&[5, 6][..], want));
}

/// A recording written by numpy (float32 boxes and scores, deflated) and its JSON twin
/// (written by Python's json from the same float32 values) replay the same detections.
const RECORDING: &str = r#"
import json, sys
import numpy as np
d = sys.argv[1]
rng = np.random.default_rng(3)
vps = ["v0", "v1", "v2", "v_none"]
classes = ["chair", "table", "door", "sofa"]
n = 50
lo = rng.uniform(-4, 4, size=(n, 3))
box = np.concatenate([lo, lo + rng.uniform(0, 2, size=(n, 3))], axis=1).astype(np.float32)
vp = rng.integers(0, 3, size=n)
labels = rng.integers(0, len(classes), size=n)
scores = rng.uniform(0, 1, size=n).astype(np.float32)
instance = np.arange(n, dtype=np.int64) * 7
np.savez_compressed(f"{d}/npz/s.npz", viewpoint=vp, pred_bbox=box, labels=labels, scores=scores, instance=instance)
json.dump({"format": "vlnbound-detections/1", "viewpoints": vps, "classes": classes, "vocabulary": "scannet200"},
          open(f"{d}/npz/s.npz.json", "w"))
doc = {"format": "vlnbound-detections/1", "vocabulary": "scannet200", "viewpoints": {v: [] for v in vps}}
for i in range(n):
    doc["viewpoints"][vps[vp[i]]].append({"label": classes[labels[i]], "score": float(scores[i]),
                                          "bbox": [float(x) for x in box[i]], "instance": int(instance[i])})
json.dump(doc, open(f"{d}/json/s.json", "w"), allow_nan=False)
print(n)
"#;

#[test]
fn a_numpy_recording_replays_like_its_json_twin() {
    let Some(python) = python("the numpy NPZ test") else { return };
    let tmp = TempDir::new("esam-replay", "numpy-recording");
    std::fs::create_dir_all(tmp.0.join("npz")).unwrap();
    std::fs::create_dir_all(tmp.0.join("json")).unwrap();
    let n: usize = run_python(&python, RECORDING, &[tmp.0.as_os_str()]).trim().parse().unwrap();
    let mut from_npz = module(&tmp.0.join("npz"), json!({}));
    let mut from_json = module(&tmp.0.join("json"), json!({"missing": "error"}));
    let mut total = 0;
    let sevens: Vec<String> = (0..2000).map(|k| (7 * k).to_string()).collect();
    let ids: Vec<&str> = sevens.iter().map(String::as_str).collect();
    for vp in ["v0", "v1", "v2", "v_none"] {
        let a = from_npz.observe(&input_with_objects("s", vp, &ids)).unwrap();
        assert_eq!(a, from_json.observe(&input_with_objects("s", vp, &ids)).unwrap(), "{vp}");
        assert!(a.detections.windows(2).all(|w| w[0].score >= w[1].score));
        assert!(
            a.detections.iter().all(|d| d.object_id.as_ref().is_some_and(|id| id.parse::<i64>().unwrap() % 7 == 0))
        );
        total += a.detections.len();
    }
    assert_eq!(total, n);
}
