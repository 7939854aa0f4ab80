//! The process plugin protocol (`plugins/PROTOCOL.md`): framing, the header messages, and the
//! JSON encoding of observe requests with their pixels as binary blobs. No process handling:
//! the host crate spawns and talks, this module only says what the bytes are.
//!
//! A frame is `u32le header_len, u32le payload_len, header (a JSON object), payload`.

use std::io::{Read, Write};

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

use crate::core::{ModuleError, PerceptionInput, SceneObject, SensorFrame};
use crate::wire::{CachedFramesRef, ObserveRequestRef};

/// The protocol version this SDK speaks (`plugins/PROTOCOL.md`). Bumped on any change to the
/// framing, a message or the meaning of a field; new optional header fields do not bump it.
pub const PROTOCOL_VERSION: u32 = 1;

/// Largest header accepted (a planner input with a long temporal graph is a few MB).
pub const MAX_HEADER_BYTES: usize = 256 << 20;

/// Largest payload accepted (a turn of full-resolution frames is tens of MB).
pub const MAX_PAYLOAD_BYTES: usize = 2 << 30;

/// Features the host announces in `create`.
pub const HOST_PROCESS_FEATURES: &[&str] = &["process-protocol", "blobs"];

/// How call requests and responses are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// serde's JSON of the payload types, in the header; pixels as blobs (every SDK).
    Json,
    /// The C ABI's postcard bytes, in the payload (the host's own library worker).
    Postcard,
}

/// A message of the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum HostMessage {
    /// Opens the conversation.
    Hello {
        /// [`PROTOCOL_VERSION`].
        protocol: u32,
        /// `"vlnbound"`.
        host: String,
        /// The host's version.
        version: String,
        /// The encodings the host can speak.
        encodings: Vec<Encoding>,
    },
    /// Asks for the kind and the manifest.
    Describe,
    /// Creates the process's one instance.
    Create {
        /// The parameter table, checked against the manifest.
        params: serde_json::Value,
        /// [`HOST_PROCESS_FEATURES`].
        #[serde(default)]
        features: Vec<String>,
    },
    /// A call of the kind's method (in the JSON encoding the request is here; in postcard it
    /// is the payload).
    Call {
        /// `reset`, `observe`, `plan`, `step` or `map`.
        method: String,
        /// The request (JSON encoding only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        request: Option<serde_json::Value>,
    },
    /// Ends the process.
    Shutdown,
}

/// The status of an error reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorStatus {
    /// The module returned an error (`error` holds it).
    Module,
    /// An exception or panic escaped the module's code.
    Panic,
    /// The request could not be decoded or came out of order.
    BadRequest,
    /// The method is not one of the kind's.
    BadMethod,
}

/// A message of the plugin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum PluginMessage {
    /// Answers the host's hello.
    Hello {
        /// The plugin's protocol version.
        protocol: u32,
        /// The encoding it chose among the host's.
        encoding: Encoding,
        /// The SDK that speaks for it (`vlnbound-python`, `vlnbound-worker`).
        #[serde(default)]
        sdk: String,
        /// That SDK's version.
        #[serde(default)]
        version: String,
    },
    /// Success; `value` is the JSON response (absent in postcard, where the payload holds it).
    Ok {
        /// The response.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        value: Option<serde_json::Value>,
    },
    /// Failure of a `create` or a call.
    Error {
        /// What kind of failure.
        status: ErrorStatus,
        /// The module's error (status `module`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        error: Option<ModuleError>,
        /// The message (the other statuses).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        message: Option<String>,
    },
    /// A log line.
    Log {
        /// `error`, `warn`, `info`, `debug` or `trace`.
        level: String,
        /// The line.
        message: String,
    },
}

/// The value of the `ok` answering `describe`: a library's descriptor without the ABI hello.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessDescriptor {
    /// The kind of module.
    pub kind: crate::PluginKind,
    /// The manifest.
    pub manifest: crate::Manifest,
}

/// What went wrong reading a frame.
#[derive(Debug)]
pub enum FrameError {
    /// The stream failed or ended inside a frame.
    Io(std::io::Error),
    /// A length beyond the limits.
    TooLarge(String),
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameError::Io(e) => write!(f, "{e}"),
            FrameError::TooLarge(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for FrameError {}

/// The 8-byte prefix of a frame.
pub fn frame_prefix(header_len: usize, payload_len: usize) -> [u8; 8] {
    let mut p = [0u8; 8];
    p[..4].copy_from_slice(&(header_len as u32).to_le_bytes());
    p[4..].copy_from_slice(&(payload_len as u32).to_le_bytes());
    p
}

/// The lengths of a frame's prefix, checked against the limits.
pub fn parse_prefix(prefix: [u8; 8]) -> Result<(usize, usize), FrameError> {
    let header = u32::from_le_bytes([prefix[0], prefix[1], prefix[2], prefix[3]]) as usize;
    let payload = u32::from_le_bytes([prefix[4], prefix[5], prefix[6], prefix[7]]) as usize;
    if header > MAX_HEADER_BYTES {
        // Text where a frame should start is a print to stdout, which the protocol owns
        // (issue 25: it read as "a header of 1969382756 bytes"): say so and show the text.
        if prefix.iter().all(|b| b.is_ascii_graphic() || b.is_ascii_whitespace()) {
            let text: String = prefix.iter().map(|&b| char::from(b)).collect();
            return Err(FrameError::TooLarge(format!(
                "the stream holds text where a frame should start ({text:?}...): the plugin printed to stdout, \
                 which carries the protocol; write logs to stderr"
            )));
        }
        return Err(FrameError::TooLarge(format!("a header of {header} bytes (at most {MAX_HEADER_BYTES})")));
    }
    if payload > MAX_PAYLOAD_BYTES {
        return Err(FrameError::TooLarge(format!("a payload of {payload} bytes (at most {MAX_PAYLOAD_BYTES})")));
    }
    Ok((header, payload))
}

/// Writes one frame (and flushes).
pub fn write_frame(w: &mut impl Write, header: &[u8], payload: &[u8]) -> std::io::Result<()> {
    if header.len() > MAX_HEADER_BYTES || payload.len() > MAX_PAYLOAD_BYTES {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "frame beyond the protocol's limits"));
    }
    w.write_all(&frame_prefix(header.len(), payload.len()))?;
    w.write_all(header)?;
    w.write_all(payload)?;
    w.flush()
}

/// One frame's bytes: `(header, payload)`.
pub type FrameBytes = (Vec<u8>, Vec<u8>);

/// Reads one frame, or `None` at the end of the stream between frames.
pub fn read_frame(r: &mut impl Read) -> Result<Option<FrameBytes>, FrameError> {
    let mut prefix = [0u8; 8];
    let mut got = 0;
    while got < prefix.len() {
        match r.read(&mut prefix[got..]) {
            Ok(0) if got == 0 => return Ok(None),
            Ok(0) => return Err(FrameError::Io(std::io::ErrorKind::UnexpectedEof.into())),
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(FrameError::Io(e)),
        }
    }
    let (h, p) = parse_prefix(prefix)?;
    let mut header = vec![0u8; h];
    r.read_exact(&mut header).map_err(FrameError::Io)?;
    let mut payload = vec![0u8; p];
    r.read_exact(&mut payload).map_err(FrameError::Io)?;
    Ok(Some((header, payload)))
}

/// Blob offsets are multiples of this.
pub const BLOB_ALIGN: usize = 8;

/// A reference to bytes of the payload, as the header writes it:
/// `{"$blob": [offset, length], "dtype": "<f4", "shape": [h, w]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlobRef {
    /// `[offset, length]` in bytes within the payload.
    #[serde(rename = "$blob")]
    pub blob: [u64; 2],
    /// NumPy type string: `<f4` (little-endian float32) or `|u1` (bytes).
    pub dtype: String,
    /// Shape in C order.
    pub shape: Vec<u32>,
}

impl BlobRef {
    /// Appends `bytes` to `payload` at an offset aligned to 8 bytes (so a zero-copy array of
    /// any element type is aligned) and refers to them.
    pub fn append(payload: &mut Vec<u8>, bytes: impl IntoIterator<Item = u8>, dtype: &str, shape: Vec<u32>) -> Self {
        payload.resize(payload.len().next_multiple_of(BLOB_ALIGN), 0);
        let offset = payload.len() as u64;
        payload.extend(bytes);
        Self { blob: [offset, payload.len() as u64 - offset], dtype: dtype.into(), shape }
    }

    /// The bytes referred to, if they lie within `payload`.
    pub fn slice<'a>(&self, payload: &'a [u8]) -> Option<&'a [u8]> {
        let [offset, len] = self.blob;
        let start = usize::try_from(offset).ok()?;
        let end = start.checked_add(usize::try_from(len).ok()?)?;
        payload.get(start..end)
    }
}

/// A sensor frame in the JSON encoding: its pixels are blobs of the payload.
#[derive(Debug, Clone, Serialize)]
pub struct JsonFrame<'a> {
    /// See [`SensorFrame::heading_rad`].
    pub heading_rad: f64,
    /// See [`SensorFrame::elevation_rad`].
    pub elevation_rad: f64,
    /// See [`SensorFrame::world_from_camera`].
    pub world_from_camera: &'a Isometry3<f64>,
    /// See [`SensorFrame::width`].
    pub width: u32,
    /// See [`SensorFrame::height`].
    pub height: u32,
    /// See [`SensorFrame::vfov_rad`].
    pub vfov_rad: f64,
    /// Depth, `<f4` of shape `[height, width]`.
    pub depth_m: BlobRef,
    /// Colour, `|u1` of shape `[height, width, 3]`.
    pub rgb: Option<BlobRef>,
}

/// The frames of a turn in the JSON encoding, their pixels appended to `payload`.
pub fn json_frames<'a>(frames: &'a [SensorFrame], payload: &mut Vec<u8>) -> Vec<JsonFrame<'a>> {
    let pixels: usize = frames.iter().map(|f| f.depth_m.len() * 4 + f.rgb.as_ref().map_or(0, Vec::len)).sum();
    payload.reserve(pixels);
    frames
        .iter()
        .map(|f| {
            let depth = f.depth_m.iter().flat_map(|d| d.to_le_bytes());
            let depth_m = BlobRef::append(payload, depth, "<f4", vec![f.height, f.width]);
            let rgb =
                f.rgb.as_ref().map(|c| BlobRef::append(payload, c.iter().copied(), "|u1", vec![f.height, f.width, 3]));
            JsonFrame {
                heading_rad: f.heading_rad,
                elevation_rad: f.elevation_rad,
                world_from_camera: &f.world_from_camera,
                width: f.width,
                height: f.height,
                vfov_rad: f.vfov_rad,
                depth_m,
                rgb,
            }
        })
        .collect()
}

/// A [`PerceptionInput`] in the JSON encoding.
#[derive(Debug, Clone, Serialize)]
pub struct JsonInput<'a> {
    /// Scan id.
    pub scan: &'a str,
    /// Viewpoint id.
    pub viewpoint: &'a str,
    /// Time step.
    pub t: u32,
    /// Camera position, world frame, metres.
    pub position_in_world: &'a Point3<f64>,
    /// Heading, radians.
    pub heading_rad: f64,
    /// The ideal objects.
    pub ideal: &'a [SceneObject],
    /// The frames, pixels in the payload.
    pub frames: Vec<JsonFrame<'a>>,
}

impl<'a> JsonInput<'a> {
    /// `input` in the JSON encoding, its pixels appended to `payload`.
    pub fn new(input: &'a PerceptionInput, payload: &mut Vec<u8>) -> Self {
        Self {
            scan: &input.scan,
            viewpoint: &input.viewpoint,
            t: input.t,
            position_in_world: &input.position_in_world,
            heading_rad: input.heading_rad,
            ideal: &input.ideal,
            frames: json_frames(&input.frames, payload),
        }
    }
}

/// The frames of a cached observe request in the JSON encoding.
#[derive(Debug, Clone, Serialize)]
pub enum JsonCachedFrames<'a> {
    /// The slot's frames.
    Kept,
    /// New frames replacing the slot's.
    New(Vec<JsonFrame<'a>>),
}

/// An observe request in the JSON encoding (the same variants as [`ObserveRequestRef`]).
#[derive(Debug, Clone, Serialize)]
pub enum JsonObserveRequest<'a> {
    /// The whole input; nothing kept.
    Full(JsonInput<'a>),
    /// The whole input, kept in `slot`.
    Store {
        /// Cache slot.
        slot: u32,
        /// The input.
        input: JsonInput<'a>,
    },
    /// The input kept in `slot`, with what changes replaced.
    Cached {
        /// Cache slot.
        slot: u32,
        /// Time step.
        t: u32,
        /// Camera position.
        position_in_world: &'a Point3<f64>,
        /// Heading, radians.
        heading_rad: f64,
        /// The slot's frames or new ones.
        frames: JsonCachedFrames<'a>,
    },
}

impl<'a> JsonObserveRequest<'a> {
    /// `request` in the JSON encoding, its pixels appended to `payload`.
    pub fn new(request: &ObserveRequestRef<'a>, payload: &mut Vec<u8>) -> Self {
        match *request {
            ObserveRequestRef::Full(input) => JsonObserveRequest::Full(JsonInput::new(input, payload)),
            ObserveRequestRef::Store { slot, input } => {
                JsonObserveRequest::Store { slot, input: JsonInput::new(input, payload) }
            }
            ObserveRequestRef::Cached { slot, t, position_in_world, heading_rad, frames } => {
                JsonObserveRequest::Cached {
                    slot,
                    t,
                    position_in_world,
                    heading_rad,
                    frames: match frames {
                        CachedFramesRef::Kept => JsonCachedFrames::Kept,
                        CachedFramesRef::New(f) => JsonCachedFrames::New(json_frames(f, payload)),
                    },
                }
            }
        }
    }
}

/// The header of a call in the JSON encoding, written without building a JSON tree.
#[derive(Debug, Serialize)]
pub struct CallRef<'a, T: Serialize> {
    /// Always `"call"`.
    #[serde(rename = "type")]
    pub ty: &'static str,
    /// The method.
    pub method: &'a str,
    /// The request.
    pub request: &'a T,
}

impl<'a, T: Serialize> CallRef<'a, T> {
    /// A call of `method` with `request`.
    pub fn new(method: &'a str, request: &'a T) -> Self {
        Self { ty: "call", method, request }
    }
}

#[cfg(test)]
mod tests;
