//! Test helpers shared by vlnbound's crates (a dev-dependency only).
//!
//! The real-data rule: tests that need the real data read `VLNBOUND_DATA`; when it is not a
//! directory they print a notice and skip, unless `VLNBOUND_REQUIRE_DATA=1` (CI), which makes
//! a missing data directory a failure.
//!
//! Fuzzing ([`fuzz`]): the parser tests (`tests/fuzz_config.rs`, `tests/fuzz_r2r.rs`,
//! `plugins/ideal-masking/tests/fuzz_wire.rs`) feed seeded mutations of the real files to the
//! parsers on the stable toolchain; by default a fixed number of cases (CI), with
//! `VLNBOUND_FUZZ_SECS=600` ten minutes per target (by hand, with `--nocapture` for the report).
#![deny(missing_docs)]

pub mod bench;
pub mod fuzz;

use std::path::PathBuf;

/// The real data directory from `VLNBOUND_DATA`; `None` with a notice when unset, unless
/// `VLNBOUND_REQUIRE_DATA=1`, which makes a missing data directory a failure.
pub fn data_dir() -> Option<PathBuf> {
    let required = std::env::var("VLNBOUND_REQUIRE_DATA").is_ok_and(|v| v == "1");
    match std::env::var_os("VLNBOUND_DATA").map(PathBuf::from) {
        Some(d) if d.is_dir() => Some(d),
        other => {
            assert!(!required, "VLNBOUND_REQUIRE_DATA=1 but VLNBOUND_DATA is {other:?}, not a directory");
            eprintln!("notice: VLNBOUND_DATA is not set; skipping this real-data test");
            None
        }
    }
}

/// `$VLNBOUND_PYTHON` (the venv of `scripts/setup/python.sh`: numpy, mmdet3d's metric code,
/// onnx, onnxruntime); `None` with a notice naming `what` is skipped, unless
/// `VLNBOUND_REQUIRE_PYTHON=1`, which makes a missing Python a failure.
pub fn python(what: &str) -> Option<PathBuf> {
    required_file("VLNBOUND_PYTHON", "VLNBOUND_REQUIRE_PYTHON", "run scripts/setup/python.sh", what)
}

/// `$ORT_DYLIB_PATH` (the ONNX Runtime library of `scripts/setup.sh ort`); `None` with a notice
/// naming `what` is skipped, unless `VLNBOUND_REQUIRE_ORT=1`, which makes it a failure.
pub fn ort_library(what: &str) -> Option<PathBuf> {
    required_file("ORT_DYLIB_PATH", "VLNBOUND_REQUIRE_ORT", "eval \"$(bash scripts/setup.sh ort)\"", what)
}

fn required_file(var: &str, require: &str, how: &str, what: &str) -> Option<PathBuf> {
    let required = std::env::var(require).is_ok_and(|v| v == "1");
    match std::env::var_os(var).map(PathBuf::from) {
        Some(p) if p.is_file() => Some(p),
        other => {
            assert!(!required, "{require}=1 but {var} is {other:?}, not a file; {how}");
            eprintln!("notice: {var} is not set; skipping {what}");
            None
        }
    }
}

/// A fresh empty directory `vlnbound-<prefix>-<name>-<pid>` under the system temp dir.
pub fn scratch_dir(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vlnbound-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("cannot create {}: {e}", d.display()));
    d
}

/// A [`scratch_dir`] that is removed when dropped (for tests whose output is large).
#[derive(Debug)]
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A fresh empty `vlnbound-<prefix>-<name>-<pid>` under the system temp dir.
    pub fn new(prefix: &str, name: &str) -> Self {
        TempDir(scratch_dir(prefix, name))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The path of the `vlnbound` binary, for the root package's integration tests and benches:
/// the one way tests start the CLI (`Command::new(vlnbound_testkit::vlnbound_bin!())`).
/// A macro because `CARGO_BIN_EXE_vlnbound` exists only while the calling crate compiles.
#[macro_export]
macro_rules! vlnbound_bin {
    () => {
        ::std::path::PathBuf::from(env!("CARGO_BIN_EXE_vlnbound"))
    };
}
