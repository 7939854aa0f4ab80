//! PNG output of a turn: colour, colour-mapped depth and coloured instance ids per frame, plus
//! one contact sheet of each (all frames tiled, for looking at a viewpoint at a glance).

use std::path::{Path, PathBuf};

use crate::color::{depth_colour, instance_colour};
use crate::{SensorError, Turn};

/// Frames per row of a contact sheet.
const SHEET_COLUMNS: usize = 8;

/// Encodes an RGB8 image.
fn encode_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, SensorError> {
    let png_err = |e: png::EncodingError| SensorError::Png { detail: e.to_string(), path: path.to_path_buf() };
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
    }
    Ok(bytes)
}

/// The three images of frame `i`: colour, depth, instance (RGB8 each).
fn images(turn: &Turn, i: usize) -> Result<[Vec<u8>; 3], SensorError> {
    let frame = &turn.frames[i];
    let pixels = frame.width as usize * frame.height as usize;
    let truth = turn.truth.get(i).ok_or_else(|| SensorError::Data(format!("frame {i} has no truth")))?;
    let rgb = frame.rgb.clone().unwrap_or_else(|| vec![0; 3 * pixels]);
    if rgb.len() != 3 * pixels || frame.depth_m.len() != pixels || truth.instance.len() != pixels {
        return Err(SensorError::Data(format!(
            "frame {i}: image sizes do not match {} x {}",
            frame.width, frame.height
        )));
    }
    let depth: Vec<u8> = frame.depth_m.iter().flat_map(|&d| depth_colour(d, turn.range_m)).collect();
    let instance: Vec<u8> = truth.instance.iter().flat_map(|&id| instance_colour(id)).collect();
    Ok([rgb, depth, instance])
}

/// Writes `f<iii>_rgb.png`, `f<iii>_depth.png` and `f<iii>_instance.png` for every frame and
/// `sheet_rgb.png`, `sheet_depth.png`, `sheet_instance.png` (frames tiled 8 to a row, in frame
/// order) into `dir` (created if missing). Depth is the detector-facing (noisy) depth, red near to
/// blue at `range_m`, black without a return. Returns the paths written.
pub fn write_pngs(dir: &Path, turn: &Turn) -> Result<Vec<PathBuf>, SensorError> {
    std::fs::create_dir_all(dir).map_err(|e| SensorError::write(dir, e))?;
    let Some(first) = turn.frames.first() else { return Ok(Vec::new()) };
    let (w, h) = (first.width as usize, first.height as usize);
    let columns = SHEET_COLUMNS.min(turn.frames.len());
    let rows = turn.frames.len().div_ceil(columns);
    let (sheet_w, sheet_h) = (columns * w, rows * h);
    let mut sheets =
        [vec![0u8; 3 * sheet_w * sheet_h], vec![0u8; 3 * sheet_w * sheet_h], vec![0u8; 3 * sheet_w * sheet_h]];
    let mut written = Vec::new();
    for i in 0..turn.frames.len() {
        let f = &turn.frames[i];
        if (f.width as usize, f.height as usize) != (w, h) {
            return Err(SensorError::Data(format!("frame {i} is {} x {}, frame 0 is {w} x {h}", f.width, f.height)));
        }
        let imgs = images(turn, i)?;
        let (x0, y0) = ((i % columns) * w, (i / columns) * h);
        for (k, (img, kind)) in imgs.iter().zip(["rgb", "depth", "instance"]).enumerate() {
            let path = dir.join(format!("f{i:03}_{kind}.png"));
            vlnbound_io::write_atomic(&path, &encode_rgb(&path, w as u32, h as u32, img)?)?;
            written.push(path);
            for y in 0..h {
                let dst = 3 * ((y0 + y) * sheet_w + x0);
                sheets[k][dst..dst + 3 * w].copy_from_slice(&img[3 * y * w..3 * (y + 1) * w]);
            }
        }
    }
    for (sheet, kind) in sheets.iter().zip(["rgb", "depth", "instance"]) {
        let path = dir.join(format!("sheet_{kind}.png"));
        vlnbound_io::write_atomic(&path, &encode_rgb(&path, sheet_w as u32, sheet_h as u32, sheet)?)?;
        written.push(path);
    }
    Ok(written)
}
