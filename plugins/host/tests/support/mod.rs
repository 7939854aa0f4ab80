//! Shared helpers of the host's integration tests: where the built plugin libraries are.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use vlnbound_core::{EpisodeContext, Frames, SensorFrame};

/// `target/<profile>/`: the directory cargo writes cdylibs into, found from the test binary
/// (`target/<profile>/deps/<test>-<hash>`), so `CARGO_TARGET_DIR` and profiles just work.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent().and_then(Path::parent).expect("target/<profile>/deps/<test>").to_path_buf()
}

/// The built library of crate `lib_name` (`vlnbound_nearest_k`). `cargo test` does not build
/// cdylibs; a missing one fails with the command that builds it.
pub fn cdylib(lib_name: &str) -> PathBuf {
    let file = format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = profile_dir().join(&file);
    assert!(
        path.is_file(),
        "{} is missing: `cargo test` does not build plugin libraries; run `cargo build --workspace` \
         (or `cargo build -p <crate>`) with the same profile first",
        path.display()
    );
    path
}

/// A fresh temporary directory for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlnbound-host-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Copies the `raw-abi` fixture under the file name of personality `lib_name` (see the
/// fixture's docs) into a fresh directory and returns the copy.
pub fn raw_abi_as(test: &str, lib_name: &str) -> PathBuf {
    let dir = temp_dir(test);
    let file = format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let to = dir.join(file);
    std::fs::copy(cdylib("vlnbound_fixture_raw_abi"), &to).expect("copy raw-abi fixture");
    to
}

/// A turn of `n` small frames whose pixels depend on `seed`, so that two turns differ.
pub fn turn(n: usize, seed: u32) -> Frames {
    let (w, h) = (16u32, 12u32);
    Frames::new(
        (0..n)
            .map(|i| {
                let heading_rad = i as f64 * std::f64::consts::TAU / n as f64;
                let depth_m = (0..w * h).map(|p| ((p * 7 + seed * 13 + i as u32) % 97) as f32 * 0.1).collect();
                let rgb = (0..w * h * 3).map(|p| ((p + seed + i as u32) % 251) as u8).collect();
                SensorFrame {
                    heading_rad,
                    elevation_rad: 0.0,
                    world_from_camera: Isometry3::from_parts(
                        Translation3::new(1.0, 2.0, 1.5),
                        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading_rad),
                    ),
                    width: w,
                    height: h,
                    vfov_rad: 1.2,
                    depth_m,
                    rgb: Some(rgb),
                }
            })
            .collect(),
    )
}

/// An episode in the conformance room (the scene of `Scene::room`).
pub fn episode() -> EpisodeContext {
    EpisodeContext {
        instr_id: "7_0".into(),
        scan: "conformance-room".into(),
        instruction: "go".into(),
        start_viewpoint: "all".into(),
        heading_rad: 0.0,
        seed: 3,
    }
}
