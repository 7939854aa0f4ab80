//! README.md's worked example, replayed: the JSON block as written, and (with `VLNBOUND_PYTHON`)
//! the NPZ snippet run by numpy, give the detections the README says they give.

mod replay_common;

use replay_common::*;
use serde_json::json;
use vlnbound_plugin_sdk::core::{Observation, Perception};
use vlnbound_testkit::TempDir;

const README: &str = include_str!("../README.md");
const VP: &str = "10c252c90fa24ef3b698c6f54d984c5c";
const SCAN: &str = "17DRP5sb8fy";

/// The body of the first fenced block of `lang` after the line containing `after`.
fn block(after: &str, lang: &str) -> String {
    let start = README.find(after).unwrap_or_else(|| panic!("README has no {after:?}"));
    let fence = format!("```{lang}\n");
    let open = start + README[start..].find(&fence).unwrap() + fence.len();
    let close = open + README[open..].find("```").unwrap();
    README[open..close].to_string()
}

fn labels(o: &Observation) -> Vec<&str> {
    o.detections.iter().map(|d| d.label.as_str()).collect()
}

/// What the README says the example replays.
fn check(dir: &std::path::Path, door_id: &str) {
    // Recorded instance ids pass on as object ids when they name the viewpoint's objects...
    let obs = module(dir, json!({})).observe(&input_with_objects(SCAN, VP, &[door_id, "17"])).unwrap();
    assert_eq!(labels(&obs), ["door", "chair", "table"]);
    let near = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    let (door, chair) = (&obs.detections[0], &obs.detections[1]);
    assert_eq!((door.score, door.object_id.as_deref()), (0.95, Some(door_id)));
    assert!(near(door.bbox.center.coords.into(), [3.05, 1.35, 1.025]) && near(door.bbox.size.into(), [0.1, 0.9, 2.05]));
    assert_eq!((chair.score, chair.object_id.as_deref()), (0.83, Some("17")));
    assert!(
        near(chair.bbox.center.coords.into(), [1.5, -0.15, 0.475]) && near(chair.bbox.size.into(), [0.6, 0.6, 0.95])
    );
    assert_eq!(obs.detections[2].object_id, None);
    // ... and are dropped when they name nothing there (ESAM's own instance numbers).
    let bare = module(dir, json!({})).observe(&input(SCAN, VP)).unwrap();
    assert!(bare.detections.iter().all(|d| d.object_id.is_none()));
    let kept = module(dir, json!({"score_threshold": 0.7})).observe(&input(SCAN, VP)).unwrap();
    assert_eq!(labels(&kept), ["door", "chair"]);
    assert_eq!(labels(&module(dir, json!({"top_k": 1})).observe(&input(SCAN, VP)).unwrap()), ["door"]);
    let other = "7c6c2a5a8f2b4c0a9f0f2d8c4e1b3a77";
    assert!(module(dir, json!({"missing": "error"})).observe(&input(SCAN, other)).unwrap().detections.is_empty());
    assert!(module(dir, json!({})).observe(&input(SCAN, "elsewhere")).unwrap().detections.is_empty());
    let e = module(dir, json!({"missing": "error"})).observe(&input(SCAN, "elsewhere")).unwrap_err();
    assert!(e.message.contains("viewpoint `elsewhere`"), "{}", e.message);
}

#[test]
fn the_json_example_replays_as_documented() {
    let tmp = TempDir::new("esam-replay", "docs-json");
    std::fs::write(tmp.0.join(format!("{SCAN}.json")), block("### JSON", "json")).unwrap();
    check(&tmp.0, "door_2");
}

#[test]
fn the_npz_example_replays_as_documented() {
    let Some(python) = python("the README's NPZ example") else { return };
    let tmp = TempDir::new("esam-replay", "docs-npz");
    let script = block("The JSON example above, as NPZ", "python").replace("\"recordings/", "DIR + \"/");
    run_python(&python, &format!("import sys\nDIR = sys.argv[1]\n{script}"), &[tmp.0.as_os_str()]);
    check(&tmp.0, "2");
}
