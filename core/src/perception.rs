//! What a perception module receives and what it returns.
//!
//! Architecture Invariant: [`PerceptionInput`] carries either the ideal object set of the
//! viewpoint (simulated perception), or sensor frames (a real detector), or both; a module
//! reads what it needs and ignores the rest. That is how real detectors and simulated
//! perception run through one harness on identical episodes.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::geometry::OrientedBox;
use crate::objects::SceneObject;

/// One perception call: the agent stands at `viewpoint` at time step `t`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerceptionInput {
    /// Scan id.
    pub scan: String,
    /// Current viewpoint id.
    pub viewpoint: String,
    /// Time node index (0 at the start viewpoint).
    pub t: u32,
    /// Camera position in the world frame (metres).
    pub position_in_world: Point3<f64>,
    /// Agent heading in radians.
    pub heading_rad: f64,
    /// The ideal observation: every object the viewpoint sees, in the object table's order.
    /// Empty when the source provides only frames.
    pub ideal: Vec<SceneObject>,
    /// Sensor frames of a full turn at this viewpoint (empty for simulated perception).
    pub frames: Frames,
}

/// The sensor frames of one viewpoint's turn, shared: a turn is rendered once and every call at
/// that viewpoint (every arm, every revisit) holds the same allocation, so passing it on is a
/// reference count, and the plugin host can tell a revisit by identity ([`Frames::same_as`])
/// without comparing megabytes of pixels. Serialized exactly as a sequence of [`SensorFrame`].
#[derive(Debug, Clone, Default)]
pub struct Frames(Arc<[SensorFrame]>);

impl Frames {
    /// Frames from a rendered (or recorded) turn.
    pub fn new(frames: Vec<SensorFrame>) -> Self {
        Frames(frames.into())
    }

    /// Whether both hold the very same allocation (a revisit of a cached turn). Two empty
    /// sets are the same.
    pub fn same_as(&self, other: &Frames) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || (self.0.is_empty() && other.0.is_empty())
    }

    /// Bytes of pixel data held (depth and colour), for cache accounting.
    pub fn pixel_bytes(&self) -> usize {
        self.0.iter().map(|f| f.depth_m.len() * 4 + f.rgb.as_ref().map_or(0, Vec::len)).sum()
    }
}

impl std::ops::Deref for Frames {
    type Target = [SensorFrame];

    fn deref(&self) -> &[SensorFrame] {
        &self.0
    }
}

impl From<Vec<SensorFrame>> for Frames {
    fn from(frames: Vec<SensorFrame>) -> Self {
        Frames::new(frames)
    }
}

impl PartialEq for Frames {
    fn eq(&self, other: &Frames) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0[..] == other.0[..]
    }
}

impl Serialize for Frames {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0[..].serialize(s)
    }
}

impl<'de> Deserialize<'de> for Frames {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Vec::<SensorFrame>::deserialize(d).map(Frames::new)
    }
}

/// One depth (and optionally colour) frame from a simulated or real sensor. Pinhole camera:
/// the principal point is the image centre and pixels are square, so `vfov_rad` and the size
/// give the intrinsics (`fy = height / 2 / tan(vfov / 2)`, `fx = fy`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorFrame {
    /// Heading of the camera in radians.
    pub heading_rad: f64,
    /// Elevation of the camera in radians.
    pub elevation_rad: f64,
    /// Camera pose: `world_from_camera` (camera looks along +z, x right, y down).
    pub world_from_camera: Isometry3<f64>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Vertical field of view in radians.
    pub vfov_rad: f64,
    /// Depth in metres along the optical axis, row-major; 0 means no return.
    #[serde(with = "pixels::depth")]
    pub depth_m: Vec<f32>,
    /// Optional RGB8, row-major, `3 * width * height` bytes.
    #[serde(with = "pixels::rgb")]
    pub rgb: Option<Vec<u8>>,
}

/// Pixel arrays in binary formats (the plugin wire) as one byte string each, little-endian,
/// not one serde element per value: a 40-frame turn is 5 MB, and element-wise encoding made
/// every first visit of a viewpoint cost about 10 ms per plugin call. Human-readable formats
/// (JSON) keep the numbers.
mod pixels {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// A byte string, borrowed or owned (what binary deserializers hand out).
    struct Bytes(Vec<u8>);

    impl<'de> Deserialize<'de> for Bytes {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = Bytes;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a byte string")
                }
                fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<Bytes, E> {
                    Ok(Bytes(v.to_vec()))
                }
                fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<Bytes, E> {
                    Ok(Bytes(v))
                }
            }
            d.deserialize_bytes(V)
        }
    }

    pub mod depth {
        use super::*;

        pub fn serialize<S: Serializer>(v: &[f32], s: S) -> Result<S::Ok, S::Error> {
            if s.is_human_readable() {
                return v.serialize(s);
            }
            let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
            s.serialize_bytes(&bytes)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f32>, D::Error> {
            if d.is_human_readable() {
                return Vec::<f32>::deserialize(d);
            }
            let Bytes(b) = Bytes::deserialize(d)?;
            if b.len() % 4 != 0 {
                return Err(D::Error::custom(format!("depth: {} bytes is not a whole number of f32", b.len())));
            }
            Ok(b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
        }
    }

    pub mod rgb {
        use super::*;

        pub fn serialize<S: Serializer>(v: &Option<Vec<u8>>, s: S) -> Result<S::Ok, S::Error> {
            if s.is_human_readable() {
                return v.serialize(s);
            }
            match v {
                Some(b) => s.serialize_some(&RawBytes(b)),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<u8>>, D::Error> {
            if d.is_human_readable() {
                return Option::<Vec<u8>>::deserialize(d);
            }
            Ok(Option::<Bytes>::deserialize(d)?.map(|Bytes(b)| b))
        }

        struct RawBytes<'a>(&'a [u8]);

        impl Serialize for RawBytes<'_> {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_bytes(self.0)
            }
        }
    }
}

/// One detected (or ideal) object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Ground-truth object id when the module knows it (simulated perception, replay).
    pub object_id: Option<String>,
    /// The label in the module's vocabulary.
    pub label: String,
    /// Confidence in `[0, 1]` (1 for ideal objects).
    pub score: f32,
    /// Box in the world frame.
    pub bbox: OrientedBox,
    /// For drifted boxes: the IoU actually achieved against the ideal box, for audit.
    pub achieved_iou: Option<f64>,
}

/// The output of one perception call.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// The vocabulary the labels are in (`"matterport-raw"`, `"scannet20"`, `"nav"`, ...).
    pub vocabulary: String,
    /// Detections in the module's order (for ideal masking: the fixed ideal ordering).
    pub detections: Vec<Detection>,
}

impl Detection {
    /// An ideal detection of a scene object, labelled with its raw name.
    pub fn ideal(o: &SceneObject) -> Self {
        Self { object_id: Some(o.id.clone()), label: o.raw_name.clone(), score: 1.0, bbox: o.bbox, achieved_iou: None }
    }
}
