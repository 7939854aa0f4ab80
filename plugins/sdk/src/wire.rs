//! The encodings of the per-call payloads (postcard) and of the errors that cross the ABI.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::core::{Frames, ModuleError, PerceptionInput, SensorFrame};
use nalgebra::Point3;

/// The request of [`crate::abi::Method::Map`]; borrows its strings so the hot path does not
/// allocate on the plugin side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapRequest<'a> {
    /// The label's vocabulary.
    pub vocabulary: &'a str,
    /// The label.
    pub label: &'a str,
}

/// The request of [`crate::abi::Method::Observe`].
///
/// The ideal objects and the sensor frames of a viewpoint are the bulk of an input and repeat
/// on every visit, so the host sends them once per viewpoint ([`ObserveRequest::Store`]) and
/// afterwards only what changes ([`ObserveRequest::Cached`]); the plugin rebuilds the identical
/// [`PerceptionInput`]. The host checks that the ideal objects (and the frames, unless it sends
/// new ones) are equal before it sends `Cached`, so the plugin always sees exactly the input the
/// harness passed. Slots from 1024 up hold inputs with frames; the host reuses a few of them,
/// so a plugin holds only a few turns.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum ObserveRequest {
    /// The whole input; nothing is kept.
    Full(PerceptionInput),
    /// The whole input, kept in cache slot `slot` (replacing what was there).
    Store {
        /// Cache slot.
        slot: u32,
        /// The input.
        input: PerceptionInput,
    },
    /// The input kept in `slot`, with the fields that change between visits replaced.
    Cached {
        /// Cache slot (filled by an earlier `Store`).
        slot: u32,
        /// Time step.
        t: u32,
        /// Camera position.
        position_in_world: Point3<f64>,
        /// Heading, radians.
        heading_rad: f64,
        /// The slot's frames, or new ones that replace them.
        frames: CachedFrames,
    },
}

/// The frames of a [`ObserveRequest::Cached`] request.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum CachedFrames {
    /// The frames stored in the slot (a revisit of the same turn).
    Kept,
    /// New frames for this viewpoint; they replace the slot's.
    New(Frames),
}

/// The host's borrowed mirror of [`CachedFrames`].
#[derive(Debug, Clone, Copy, Serialize)]
pub enum CachedFramesRef<'a> {
    /// See [`CachedFrames::Kept`].
    Kept,
    /// See [`CachedFrames::New`].
    New(&'a [SensorFrame]),
}

/// The host's borrowed mirror of [`ObserveRequest`]: same variants and fields in the same
/// order, so it encodes to the same bytes without cloning the input.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum ObserveRequestRef<'a> {
    /// See [`ObserveRequest::Full`].
    Full(&'a PerceptionInput),
    /// See [`ObserveRequest::Store`].
    Store {
        /// Cache slot.
        slot: u32,
        /// The input.
        input: &'a PerceptionInput,
    },
    /// See [`ObserveRequest::Cached`].
    Cached {
        /// Cache slot.
        slot: u32,
        /// Time step.
        t: u32,
        /// Camera position.
        position_in_world: &'a Point3<f64>,
        /// Heading, radians.
        heading_rad: f64,
        /// See [`CachedFrames`].
        frames: CachedFramesRef<'a>,
    },
}

/// Encodes a request or response with postcard.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, String> {
    encode_with_capacity(value, 0)
}

/// Encodes with postcard into a buffer of `capacity` bytes to start with, which saves the
/// reallocations of a growing buffer when the size is about known.
pub fn encode_with_capacity<T: Serialize + ?Sized>(value: &T, capacity: usize) -> Result<Vec<u8>, String> {
    postcard::to_extend(value, Vec::with_capacity(capacity)).map_err(|e| format!("postcard encoding failed: {e}"))
}

/// Decodes a postcard request or response that owns its data.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    postcard::from_bytes(bytes).map_err(|e| format!("postcard decoding failed: {e}"))
}

/// Decodes a postcard value that may borrow from `bytes` (such as [`MapRequest`]).
pub fn decode_borrowed<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, String> {
    postcard::from_bytes(bytes).map_err(|e| format!("postcard decoding failed: {e}"))
}

/// How a call failed on the plugin side, before it is turned into a status and a buffer.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The module returned an error.
    Module(ModuleError),
    /// The request could not be decoded.
    BadRequest(String),
    /// The method is not one of this kind's.
    BadMethod(u32),
}

impl Failure {
    /// The status code and the payload bytes written for this failure.
    pub fn into_status(self) -> (i32, Vec<u8>) {
        use crate::abi::status;
        match self {
            // A ModuleError always encodes; fall back to its message if it somehow does not.
            Failure::Module(e) => match encode(&e) {
                Ok(bytes) => (status::MODULE_ERROR, bytes),
                Err(_) => (status::BAD_REQUEST, e.message.into_bytes()),
            },
            Failure::BadRequest(m) => (status::BAD_REQUEST, m.into_bytes()),
            Failure::BadMethod(code) => (status::BAD_METHOD, format!("unknown method code {code}").into_bytes()),
        }
    }
}

/// The text of a panic payload (`&str` or `String`; other payloads get a generic text).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{Detection, Observation, OrientedBox};
    use nalgebra::Vector3;

    #[test]
    fn observation_round_trips_through_postcard() {
        let obs = Observation {
            vocabulary: "matterport-raw".into(),
            detections: vec![Detection {
                object_id: Some("12".into()),
                label: "sliding door".into(),
                score: 0.75,
                bbox: OrientedBox::from_yaw(Point3::new(1.0, -2.0, 0.5), Vector3::new(1.0, 0.1, 2.0), 0.3),
                achieved_iou: Some(0.5),
            }],
        };
        let back: Observation = decode(&encode(&obs).unwrap()).unwrap();
        assert_eq!(back, obs);
    }

    #[test]
    fn the_borrowed_observe_request_encodes_like_the_owned_one() {
        let input = PerceptionInput {
            scan: "s".into(),
            viewpoint: "v".into(),
            t: 3,
            position_in_world: Point3::new(1.0, 2.0, 3.0),
            heading_rad: 0.5,
            ideal: vec![],
            frames: Frames::default(),
        };
        let full: ObserveRequest = decode(&encode(&ObserveRequestRef::Full(&input)).unwrap()).unwrap();
        assert_eq!(full, ObserveRequest::Full(input.clone()));
        let store: ObserveRequest =
            decode(&encode(&ObserveRequestRef::Store { slot: 4, input: &input }).unwrap()).unwrap();
        assert_eq!(store, ObserveRequest::Store { slot: 4, input: input.clone() });
        let p = Point3::new(0.0, -1.0, 2.0);
        let cached = ObserveRequestRef::Cached {
            slot: 4,
            t: 9,
            position_in_world: &p,
            heading_rad: 1.5,
            frames: CachedFramesRef::Kept,
        };
        let back: ObserveRequest = decode(&encode(&cached).unwrap()).unwrap();
        assert_eq!(
            back,
            ObserveRequest::Cached {
                slot: 4,
                t: 9,
                position_in_world: p,
                heading_rad: 1.5,
                frames: CachedFrames::Kept
            }
        );
    }

    #[test]
    fn map_request_borrows_and_garbage_is_an_error() {
        let bytes = encode(&MapRequest { vocabulary: "scannet20", label: "chair" }).unwrap();
        let req: MapRequest<'_> = decode_borrowed(&bytes).unwrap();
        assert_eq!(req.label, "chair");
        assert!(decode::<Observation>(&[0xff, 0xff, 0xff]).is_err());
    }
}
