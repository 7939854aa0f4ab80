//! The encodings of the per-call payloads (postcard) and of the errors that cross the ABI.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::core::ModuleError;

/// The request of [`crate::abi::Method::Map`]; borrows its strings so the hot path does not
/// allocate on the plugin side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapRequest<'a> {
    /// The label's vocabulary.
    pub vocabulary: &'a str,
    /// The label.
    pub label: &'a str,
}

/// Encodes a request or response with postcard.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, String> {
    postcard::to_allocvec(value).map_err(|e| format!("postcard encoding failed: {e}"))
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
    use nalgebra::{Point3, Vector3};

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
    fn map_request_borrows_and_garbage_is_an_error() {
        let bytes = encode(&MapRequest { vocabulary: "scannet20", label: "chair" }).unwrap();
        let req: MapRequest<'_> = decode_borrowed(&bytes).unwrap();
        assert_eq!(req.label, "chair");
        assert!(decode::<Observation>(&[0xff, 0xff, 0xff]).is_err());
    }
}
