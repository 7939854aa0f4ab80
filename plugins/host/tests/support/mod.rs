//! Shared helpers of the host's integration tests: where the built plugin libraries are.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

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
