//! Sensor frames across the boundary: a perception plugin receives exactly the frames the host
//! was given, on a first visit, on a revisit (when the host sends none: the plugin's slot keeps
//! them), after new frames at a known viewpoint, and past the end of the frame-slot pool.

mod support;

use nalgebra::{Isometry3, Point3, Translation3};
use serde_json::json;
use vlnbound_core::{EpisodeContext, Frames, Observation, PerceptionInput, SensorFrame};
use vlnbound_fixture_misbehaving::frame_fingerprint;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{InstanceOptions, PluginLibrary, PluginPerception};

fn instance(frame_slots: u32) -> PluginPerception {
    let library = PluginLibrary::load(&support::cdylib("vlnbound_fixture_misbehaving")).unwrap();
    let options = InstanceOptions { frame_slots, ..InstanceOptions::default() };
    let mut p = PluginPerception::new(&library, &json!({"output": "frames"}), &options).unwrap();
    let ctx = EpisodeContext {
        instr_id: "1_0".into(),
        scan: "conformance-room".into(),
        instruction: "go".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed: 0,
    };
    p.try_reset(&ctx).unwrap();
    p
}

fn input(viewpoint: usize, t: u32, frames: &Frames) -> PerceptionInput {
    let mut input = Scene::room(4).input(viewpoint, t, 0.0);
    input.frames = frames.clone();
    input
}

/// What the plugin must have seen: one label per frame, in order.
fn expected(frames: &Frames) -> Vec<String> {
    frames.iter().enumerate().map(|(i, f)| format!("frame {i}: {:016x}", frame_fingerprint(f))).collect()
}

fn labels(o: &Observation) -> Vec<String> {
    o.detections.iter().map(|d| d.label.clone()).collect()
}

#[test]
fn revisits_see_the_stored_frames_and_new_frames_replace_them() {
    let mut p = instance(4);
    let a = support::turn(40, 1);
    let first = p.try_observe(&input(0, 0, &a)).unwrap();
    assert_eq!(labels(&first), expected(&a));
    // A revisit with the same turn: nothing is re-sent, the plugin rebuilds the same frames.
    let again = p.try_observe(&input(0, 3, &a)).unwrap();
    assert_eq!(labels(&again), expected(&a));
    // The same pixels in another allocation (a re-rendered turn) are still recognised.
    let a_copy = Frames::new(a.to_vec());
    assert!(!a_copy.same_as(&a));
    assert_eq!(labels(&p.try_observe(&input(0, 4, &a_copy)).unwrap()), expected(&a));
    // Different frames at a known viewpoint are sent and replace the slot's.
    let b = support::turn(40, 2);
    assert_eq!(labels(&p.try_observe(&input(0, 5, &b)).unwrap()), expected(&b));
    assert_eq!(labels(&p.try_observe(&input(0, 6, &b)).unwrap()), expected(&b));
    // A viewpoint without frames at the same instance sees none.
    assert!(p.try_observe(&input(1, 7, &Frames::default())).unwrap().detections.is_empty());
}

#[test]
fn the_frame_pool_is_bounded_and_evicted_viewpoints_are_sent_again() {
    let mut p = instance(2);
    let turns: Vec<Frames> = (0..4).map(|k| support::turn(8, 10 + k)).collect();
    for round in 0..3u32 {
        for (v, f) in turns.iter().enumerate() {
            let o = p.try_observe(&input(v, round * 4 + v as u32, f)).unwrap();
            assert_eq!(labels(&o), expected(f), "viewpoint {v}, round {round}");
        }
    }
    // Two slots of 8 frames of 16x12 (depth 4 bytes + colour 3 bytes a pixel).
    assert_eq!(p.cached_frame_bytes(), 2 * 8 * 16 * 12 * 7);
    // Without frame slots, frames are sent whole on every call and nothing is kept.
    let mut q = instance(0);
    for (v, f) in turns.iter().enumerate() {
        assert_eq!(labels(&q.try_observe(&input(v, 0, f)).unwrap()), expected(f));
        assert_eq!(labels(&q.try_observe(&input(v, 1, f)).unwrap()), expected(f));
    }
    assert_eq!(q.cached_frame_bytes(), 0);
}

#[test]
fn positions_still_change_on_a_revisit() {
    let mut p = instance(4);
    let a = support::turn(3, 5);
    p.try_observe(&input(2, 0, &a)).unwrap();
    let mut moved = input(2, 1, &a);
    moved.position_in_world = Point3::new(9.0, 8.0, 1.5);
    let o = p.try_observe(&moved).unwrap();
    // The fixture puts its boxes at the camera: the revisit carried the new position.
    assert!((o.detections[0].bbox.center - moved.position_in_world).norm() < 1e-12);
}

#[test]
fn a_frames_only_plugin_says_so_and_refuses_an_input_without_frames() {
    let dir = support::temp_dir("frames-only");
    let to = dir.join(format!("{}fixture_frames{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    std::fs::copy(support::cdylib("vlnbound_fixture_misbehaving"), &to).unwrap();
    let library = PluginLibrary::load(&to).unwrap();
    assert_eq!(library.inputs(), vlnbound_plugin_host::Inputs::Frames);
    assert!(library.inputs().needs_frames());
    let mut p = PluginPerception::new(&library, &json!({"frames": 40}), &InstanceOptions::default()).unwrap();
    let e = p.try_observe(&input(0, 0, &Frames::default())).unwrap_err();
    assert!(e.to_string().contains("needs sensor frames (40 expected), got 0"), "{e}");
    // Frames taken at the viewpoint's camera pass its checks.
    let mut at_camera = input(0, 0, &Frames::default());
    let frames: Vec<SensorFrame> = support::turn(40, 3)
        .iter()
        .map(|f| SensorFrame {
            world_from_camera: Isometry3::from_parts(
                Translation3::from(at_camera.position_in_world.coords),
                f.world_from_camera.rotation,
            ),
            ..f.clone()
        })
        .collect();
    at_camera.frames = Frames::new(frames);
    let o = p.try_observe(&at_camera).unwrap();
    assert_eq!(o.detections.len(), 1);
    // A turn of the wrong size is refused.
    let mut short = at_camera.clone();
    short.frames = Frames::new(at_camera.frames[..10].to_vec());
    assert!(p.try_observe(&short).is_err());
}
