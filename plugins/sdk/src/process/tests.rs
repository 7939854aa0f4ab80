use nalgebra::{Isometry3, Point3};

use super::*;
use crate::core::Frames;
use crate::core::modules::ModuleErrorKind;

fn frame(w: u32, h: u32, rgb: bool) -> SensorFrame {
    let n = (w * h) as usize;
    SensorFrame {
        heading_rad: 0.5,
        elevation_rad: -0.1,
        world_from_camera: Isometry3::translation(1.0, 2.0, 1.5),
        width: w,
        height: h,
        vfov_rad: 1.0,
        depth_m: (0..n).map(|i| i as f32 * 0.25).collect(),
        rgb: rgb.then(|| (0..n * 3).map(|i| (i % 251) as u8).collect()),
    }
}

#[test]
fn frames_round_trip_and_a_stream_ends_between_frames_only() {
    let mut bytes = Vec::new();
    write_frame(&mut bytes, br#"{"type":"describe"}"#, b"").unwrap();
    write_frame(&mut bytes, br#"{"type":"call"}"#, &[1, 2, 3]).unwrap();
    let mut r = &bytes[..];
    assert_eq!(read_frame(&mut r).unwrap(), Some((br#"{"type":"describe"}"#.to_vec(), vec![])));
    assert_eq!(read_frame(&mut r).unwrap(), Some((br#"{"type":"call"}"#.to_vec(), vec![1, 2, 3])));
    assert_eq!(read_frame(&mut r).unwrap(), None);
    // Cut inside the second frame: an error, not a clean end.
    let mut cut = &bytes[..bytes.len() - 1];
    read_frame(&mut cut).unwrap();
    assert!(matches!(read_frame(&mut cut), Err(FrameError::Io(_))));
}

#[test]
fn a_prefix_beyond_the_limits_is_refused_before_anything_is_allocated() {
    let mut prefix = frame_prefix(10, 0);
    prefix[..4].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = parse_prefix(prefix).unwrap_err().to_string();
    assert!(e.contains("header of 4294967295 bytes"), "{e}");
    assert!(parse_prefix(frame_prefix(10, 20)).is_ok());
}

#[test]
fn messages_have_the_documented_json_shapes() {
    let hello = HostMessage::Hello {
        protocol: PROTOCOL_VERSION,
        host: "vlnbound".into(),
        version: "0.1.0".into(),
        encodings: vec![Encoding::Json, Encoding::Postcard],
    };
    assert_eq!(
        serde_json::to_string(&hello).unwrap(),
        r#"{"type":"hello","protocol":1,"host":"vlnbound","version":"0.1.0","encodings":["json","postcard"]}"#
    );
    assert_eq!(serde_json::to_string(&HostMessage::Describe).unwrap(), r#"{"type":"describe"}"#);
    let reply: PluginMessage = serde_json::from_str(
        r#"{"type":"error","status":"module","error":{"kind":"BadParameters","message":"no"},"extra":1}"#,
    )
    .unwrap();
    assert_eq!(
        reply,
        PluginMessage::Error {
            status: ErrorStatus::Module,
            error: Some(ModuleError { kind: ModuleErrorKind::BadParameters, message: "no".into() }),
            message: None
        }
    );
    let ok: PluginMessage = serde_json::from_str(r#"{"type":"ok","value":null}"#).unwrap();
    assert_eq!(ok, PluginMessage::Ok { value: None });
}

#[test]
fn observe_requests_carry_pixels_as_blobs_that_decode_to_the_frames() {
    let frames = vec![frame(4, 3, true), frame(2, 2, false)];
    let input = PerceptionInput {
        scan: "s".into(),
        viewpoint: "v".into(),
        t: 2,
        position_in_world: Point3::new(1.0, 2.0, 1.5),
        heading_rad: 0.5,
        ideal: vec![],
        frames: Frames::new(frames.clone()),
    };
    let mut payload = Vec::new();
    let req = JsonObserveRequest::new(&ObserveRequestRef::Store { slot: 3, input: &input }, &mut payload);
    let json = serde_json::to_value(&req).unwrap();
    let store = &json["Store"];
    assert_eq!(store["slot"], 3);
    let jf = &store["input"]["frames"];
    assert_eq!(jf.as_array().unwrap().len(), 2);
    for (f, j) in frames.iter().zip(jf.as_array().unwrap()) {
        let depth: BlobRef = serde_json::from_value(j["depth_m"].clone()).unwrap();
        assert_eq!(depth.dtype, "<f4");
        assert_eq!(depth.shape, vec![f.height, f.width]);
        assert_eq!(depth.blob[0] % BLOB_ALIGN as u64, 0, "aligned");
        let back: Vec<f32> =
            depth.slice(&payload).unwrap().chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(back, f.depth_m);
        match &f.rgb {
            Some(rgb) => {
                let r: BlobRef = serde_json::from_value(j["rgb"].clone()).unwrap();
                assert_eq!(r.slice(&payload).unwrap(), &rgb[..]);
                assert_eq!(r.shape, vec![f.height, f.width, 3]);
            }
            None => assert!(j["rgb"].is_null()),
        }
        assert_eq!(j["world_from_camera"]["translation"], serde_json::json!([1.0, 2.0, 1.5]));
    }
    let p = Point3::new(0.0, 1.0, 2.0);
    let kept = ObserveRequestRef::Cached {
        slot: 3,
        t: 4,
        position_in_world: &p,
        heading_rad: 0.1,
        frames: CachedFramesRef::Kept,
    };
    let mut none = Vec::new();
    let json = serde_json::to_value(JsonObserveRequest::new(&kept, &mut none)).unwrap();
    assert_eq!(json["Cached"]["frames"], "Kept");
    assert!(none.is_empty());
}

#[test]
fn a_blob_outside_the_payload_is_none() {
    let b = BlobRef { blob: [4, 10], dtype: "|u1".into(), shape: vec![10] };
    assert!(b.slice(&[0u8; 13]).is_none());
    assert_eq!(b.slice(&[7u8; 14]).unwrap().len(), 10);
    let b = BlobRef { blob: [u64::MAX, 2], dtype: "|u1".into(), shape: vec![2] };
    assert!(b.slice(&[0u8; 4]).is_none());
}

/// Issue 25: stray text on a plugin's stdout was reported as "a header of 1969382756 bytes";
/// now the error says it is text and shows it.
#[test]
fn text_where_a_frame_should_start_is_named_as_text() {
    let err = parse_prefix(*b"loading ").unwrap_err().to_string();
    assert!(err.contains("\"loading \"") && err.contains("printed to stdout"), "{err}");
    // A binary prefix beyond the limit keeps the size message.
    let err = parse_prefix([0xff, 0xff, 0xff, 0x7f, 0, 0, 0, 0]).unwrap_err().to_string();
    assert!(err.contains("a header of") && !err.contains("stdout"), "{err}");
}
