//! Atomic writes: a temporary file in the same directory (so the rename never crosses a file
//! system), synced, then renamed over the target, so a reader never sees a half-written file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;

use crate::IoError;

/// Distinguishes temporary files of one process, so threads writing the same target (two
/// workers caching one LLM response) never share a temporary file.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary name for `path`: `.<name>.tmp.<pid>.<n>` beside it. A crash between create
/// and rename leaves one; [`is_temporary`] recognises it for clean-up.
pub fn temporary_path(path: &Path) -> PathBuf {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.tmp.{}.{n}", std::process::id()))
}

/// Whether a file name is one of [`temporary_path`]'s (from any process).
pub fn is_temporary(file_name: &str) -> bool {
    file_name.starts_with('.')
        && file_name.rsplit_once(".tmp.").is_some_and(|(_, tail)| {
            tail.split('.').count() == 2
                && tail.split('.').all(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        })
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let tmp = temporary_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|error| {
        let _ = std::fs::remove_file(&tmp);
        IoError::Write { path: path.to_path_buf(), error }
    })
}

/// Writes `value` as pretty JSON to `path` atomically.
pub fn write_json_atomic<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), IoError> {
    let text = serde_json::to_vec_pretty(value)
        .map_err(|e| IoError::Serialize { path: path.to_path_buf(), message: e.to_string() })?;
    write_atomic(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = vlnbound_testkit::TempDir::new("io", "atomic");
        let p = dir.0.join("out.json");
        write_json_atomic(&p, &vec![1, 2]).unwrap();
        write_json_atomic(&p, &vec![3]).unwrap();
        let back: Vec<u32> = crate::read_json(&p).unwrap();
        assert_eq!(back, vec![3]);
        assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 1);
    }

    #[test]
    fn write_failure_says_write() {
        let dir = vlnbound_testkit::TempDir::new("io", "atomic-fail");
        let e = write_atomic(&dir.0.join("missing-dir/out.json"), b"x").unwrap_err();
        assert!(e.to_string().starts_with("cannot write "), "{e}");
    }

    #[test]
    fn temporary_names_are_recognised() {
        let t = temporary_path(Path::new("runs/x/summary.json"));
        assert!(is_temporary(&t.file_name().unwrap().to_string_lossy()));
        assert_ne!(t, temporary_path(Path::new("runs/x/summary.json")), "each call is fresh");
        assert!(
            !is_temporary("summary.json")
                && !is_temporary(".hidden")
                && !is_temporary(".a.tmp.x1")
                && !is_temporary(".a.tmp.12")
        );
    }
}
