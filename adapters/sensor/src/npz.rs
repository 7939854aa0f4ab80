//! A turn as one NPZ file for Python tools: a stored (uncompressed) zip of `.npy` arrays, read
//! with `numpy.load(path)`.
//!
//! | entry | dtype | shape | what |
//! |---|---|---|---|
//! | `depth_m` | float32 | (N, H, W) | detector-facing z-depth, metres, 0 = no return (noisy if noise is on) |
//! | `depth_clean_m` | float32 | (N, H, W) | noise-free z-depth (ground truth) |
//! | `rgb` | uint8 | (N, H, W, 3) | colour |
//! | `instance` | int32 | (N, H, W) | instance id: object-table index below `object_count`, else structural; -1 = none |
//! | `class` | int32 | (N, H, W) | index into `class_names`; -1 = none |
//! | `intrinsics` | float64 | (3, 3) | `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`, pixel centres at `u + 0.5` |
//! | `world_from_camera` | float64 | (N, 4, 4) | camera pose (camera looks +z, x right, y down) |
//! | `heading_elevation_rad` | float64 | (N, 2) | heading (clockwise from +y) and elevation per frame |
//! | `class_names_json` | uint8 | (L,) | UTF-8 JSON array of class names: `json.loads(bytes(a))` |
//! | `meta_json` | uint8 | (L,) | UTF-8 JSON object: scan, viewpoint_id, position_in_world, range_m, object_count |
//!
//! Entries are written in this order with fixed timestamps, so equal turns give equal files.
//! No zip64: a turn must stay below 4 GiB (a default turn is about 5.5 MB).

use std::collections::BTreeMap;
use std::path::Path;

use crate::{SensorError, Turn};

/// One array of an NPZ file, as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// The numpy dtype string (`"<f4"`, `"|u1"`, `"<i4"`, `"<f8"`).
    pub descr: String,
    /// The shape (row-major).
    pub shape: Vec<usize>,
    /// The raw little-endian data.
    pub data: Vec<u8>,
}

impl NpyArray {
    /// An array of dtype `descr` (`"<f4"`, `"<i8"`, ...), `shape`, and little-endian `data`.
    pub fn new(descr: &str, shape: Vec<usize>, data: Vec<u8>) -> Self {
        Self { descr: descr.to_string(), shape, data }
    }

    /// The data as `f32` values (`None` unless the dtype is `<f4`).
    pub fn to_f32(&self) -> Option<Vec<f32>> {
        (self.descr == "<f4")
            .then(|| self.data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    /// The data as `f64` values (`None` unless the dtype is `<f8`).
    pub fn to_f64(&self) -> Option<Vec<f64>> {
        (self.descr == "<f8").then(|| {
            self.data
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                .collect()
        })
    }

    /// The data as `i32` values (`None` unless the dtype is `<i4`).
    pub fn to_i32(&self) -> Option<Vec<i32>> {
        (self.descr == "<i4")
            .then(|| self.data.chunks_exact(4).map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    /// The `.npy` bytes: format 1.0, header padded so that the data starts at a multiple of 64.
    fn to_npy(&self) -> Vec<u8> {
        let shape = match self.shape.as_slice() {
            [n] => format!("({n},)"),
            s => format!("({})", s.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
        };
        let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}", self.descr);
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + self.data.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&self.data);
        out
    }
}

fn bytes_of<T: Copy, const N: usize>(values: impl Iterator<Item = T>, to_le: fn(T) -> [u8; N]) -> Vec<u8> {
    values.flat_map(to_le).collect()
}

/// The arrays of a turn, in file order.
fn arrays(turn: &Turn) -> Result<Vec<(&'static str, NpyArray)>, SensorError> {
    let n = turn.frames.len();
    let (w, h) = (turn.intrinsics.width as usize, turn.intrinsics.height as usize);
    let pixels = w * h;
    for (i, f) in turn.frames.iter().enumerate() {
        let t = turn.truth.get(i).ok_or_else(|| SensorError::Data(format!("frame {i} has no truth")))?;
        let rgb_ok = f.rgb.as_ref().is_none_or(|c| c.len() == 3 * pixels);
        if f.depth_m.len() != pixels
            || t.depth_m.len() != pixels
            || t.instance.len() != pixels
            || t.class_id.len() != pixels
            || !rgb_ok
        {
            return Err(SensorError::Data(format!("frame {i}: image sizes do not match {w} x {h}")));
        }
    }
    let k = turn.intrinsics.matrix();
    let json = |v: &serde_json::Value| serde_json::to_vec(v).map_err(|e| SensorError::Data(e.to_string()));
    let meta = serde_json::json!({
        "scan": turn.scan,
        "viewpoint_id": turn.viewpoint_id,
        "position_in_world": [turn.position_in_world.x, turn.position_in_world.y, turn.position_in_world.z],
        "range_m": turn.range_m,
        "object_count": turn.object_count,
    });
    let names = json(&serde_json::json!(turn.class_names))?;
    let meta = json(&meta)?;
    Ok(vec![
        (
            "depth_m",
            NpyArray::new(
                "<f4",
                vec![n, h, w],
                bytes_of(turn.frames.iter().flat_map(|f| f.depth_m.iter().copied()), f32::to_le_bytes),
            ),
        ),
        (
            "depth_clean_m",
            NpyArray::new(
                "<f4",
                vec![n, h, w],
                bytes_of(turn.truth.iter().flat_map(|t| t.depth_m.iter().copied()), f32::to_le_bytes),
            ),
        ),
        (
            "rgb",
            NpyArray::new(
                "|u1",
                vec![n, h, w, 3],
                turn.frames.iter().flat_map(|f| f.rgb.clone().unwrap_or_else(|| vec![0; 3 * pixels])).collect(),
            ),
        ),
        (
            "instance",
            NpyArray::new(
                "<i4",
                vec![n, h, w],
                bytes_of(turn.truth.iter().flat_map(|t| t.instance.iter().copied()), i32::to_le_bytes),
            ),
        ),
        (
            "class",
            NpyArray::new(
                "<i4",
                vec![n, h, w],
                bytes_of(turn.truth.iter().flat_map(|t| t.class_id.iter().copied()), i32::to_le_bytes),
            ),
        ),
        ("intrinsics", NpyArray::new("<f8", vec![3, 3], bytes_of((0..9).map(|i| k[(i / 3, i % 3)]), f64::to_le_bytes))),
        (
            "world_from_camera",
            NpyArray::new(
                "<f8",
                vec![n, 4, 4],
                bytes_of(
                    turn.frames.iter().flat_map(|f| {
                        let m = f.world_from_camera.to_homogeneous();
                        (0..16).map(move |i| m[(i / 4, i % 4)])
                    }),
                    f64::to_le_bytes,
                ),
            ),
        ),
        (
            "heading_elevation_rad",
            NpyArray::new(
                "<f8",
                vec![n, 2],
                bytes_of(turn.frames.iter().flat_map(|f| [f.heading_rad, f.elevation_rad]), f64::to_le_bytes),
            ),
        ),
        ("class_names_json", NpyArray::new("|u1", vec![names.len()], names)),
        ("meta_json", NpyArray::new("|u1", vec![meta.len()], meta)),
    ])
}

/// Writes `turn` to `path` as NPZ (see the module docs for the entries), atomically.
pub fn write_npz(path: &Path, turn: &Turn) -> Result<(), SensorError> {
    let entries: Vec<(String, Vec<u8>)> =
        arrays(turn)?.into_iter().map(|(name, a)| (format!("{name}.npy"), a.to_npy())).collect();
    let bytes =
        crate::zip::stored_zip(&entries).map_err(|detail| SensorError::Npz { detail, path: path.to_path_buf() })?;
    Ok(vlnbound_io::write_atomic(path, &bytes)?)
}

/// Writes named arrays to `path` as an NPZ file (stored entries, in the given order), atomically:
/// the format of [`write_npz`] for other tools' data (training sets, say).
pub fn write_arrays_npz(path: &Path, arrays: &[(&str, NpyArray)]) -> Result<(), SensorError> {
    let entries: Vec<(String, Vec<u8>)> = arrays.iter().map(|(name, a)| (format!("{name}.npy"), a.to_npy())).collect();
    let bytes =
        crate::zip::stored_zip(&entries).map_err(|detail| SensorError::Npz { detail, path: path.to_path_buf() })?;
    Ok(vlnbound_io::write_atomic(path, &bytes)?)
}

/// Reads an NPZ file written by [`write_npz`] (stored entries only): arrays by name (without `.npy`).
pub fn read_npz(path: &Path) -> Result<BTreeMap<String, NpyArray>, SensorError> {
    let bytes = std::fs::read(path).map_err(|e| SensorError::read(path, e))?;
    let bad = |detail: String| SensorError::Npz { detail, path: path.to_path_buf() };
    let mut out = BTreeMap::new();
    for (name, data) in crate::zip::read_stored_zip(&bytes).map_err(bad)? {
        let array = parse_npy(&data).map_err(|d| bad(format!("{name}: {d}")))?;
        out.insert(name.trim_end_matches(".npy").to_string(), array);
    }
    Ok(out)
}

/// Parses a format 1.0 `.npy` of the headers [`NpyArray::to_npy`] writes.
fn parse_npy(bytes: &[u8]) -> Result<NpyArray, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an npy array".into());
    }
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header =
        std::str::from_utf8(bytes.get(10..10 + header_len).ok_or("truncated header")?).map_err(|e| e.to_string())?;
    let field = |key: &str, open: char, close: char| -> Result<&str, String> {
        let start = header.find(key).ok_or(format!("no {key} in header"))? + key.len();
        let rest = &header[start..];
        let a = rest.find(open).ok_or("bad header")? + 1;
        let b = rest[a..].find(close).ok_or("bad header")? + a;
        Ok(&rest[a..b])
    };
    let descr = field("'descr':", '\'', '\'')?.to_string();
    let shape = field("'shape':", '(', ')')?
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let data = bytes[10 + header_len..].to_vec();
    let item = match descr.as_str() {
        "|u1" => 1,
        "<f4" | "<i4" => 4,
        "<f8" => 8,
        other => return Err(format!("unsupported dtype {other}")),
    };
    if data.len() != item * shape.iter().product::<usize>() {
        return Err(format!("{} data bytes for shape {shape:?} of {descr}", data.len()));
    }
    Ok(NpyArray { descr, shape, data })
}
