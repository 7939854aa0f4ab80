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

/// Whether a file name is one of [`temporary_path`]'s (from any process; also the older
/// `.<name>.tmp.<pid>` form).
pub fn is_temporary(file_name: &str) -> bool {
    file_name.starts_with('.')
        && file_name.rsplit_once(".tmp.").is_some_and(|(_, tail)| {
            (1..=2).contains(&tail.split('.').count())
                && tail.split('.').all(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        })
}

/// Removes the temporary files that a process killed between create and rename left in `dir`
/// (not recursive); returns how many. A missing directory has none.
pub fn remove_stale_temporaries(dir: &Path) -> Result<usize, IoError> {
    remove_files_where(dir, is_temporary)
}

/// Removes the files of `dir` (not recursive) whose name `doomed` accepts; returns how many. A
/// missing directory has none.
fn remove_files_where(dir: &Path, doomed: impl Fn(&str) -> bool) -> Result<usize, IoError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(error) => return Err(IoError::Read { path: dir.to_path_buf(), error }),
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_file() && doomed(&entry.file_name().to_string_lossy()) {
            std::fs::remove_file(&path).map_err(|error| IoError::Write { path: path.clone(), error })?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// The process id a temporary file name carries: `.<name>.tmp.<pid>[.<n>]` ([`temporary_path`])
/// or `.<name>.tmp-<pid>[.<ext>]` (the report's figures); `None` for other names.
pub fn temporary_pid(file_name: &str) -> Option<u32> {
    if !file_name.starts_with('.') {
        return None;
    }
    let (_, tail) = file_name.rsplit_once(".tmp.").or_else(|| file_name.rsplit_once(".tmp-"))?;
    let digits = tail.split('.').next()?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Removes the temporary files in `dir` (not recursive) whose process is gone: a `report` or a
/// `merge` killed between create and rename leaves them, and the next one cleans up (issue 25)
/// without touching those of a process still writing. A process counts as alive while
/// `/proc/<pid>` exists; where there is no `/proc` nothing is removed. Returns how many.
pub fn remove_temporaries_of_dead_processes(dir: &Path) -> Result<usize, IoError> {
    if !Path::new("/proc/self").exists() {
        return Ok(0);
    }
    remove_files_where(dir, |name| {
        temporary_pid(name).is_some_and(|pid| !Path::new("/proc").join(pid.to_string()).exists())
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
    fn temporaries_of_dead_processes_are_removed_and_a_live_ones_kept() {
        let dir = vlnbound_testkit::TempDir::new("io", "dead");
        // A process that has exited: its pid names no /proc entry (unless reused at once).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let live = std::process::id();
        let names = [
            format!(".README.md.tmp.{dead}.3"),
            format!(".run.json.tmp.{dead}.0"),
            format!(".fig_a.tmp-{dead}.png"),
            format!(".README.md.tmp.{live}.1"),
            "README.md".to_string(),
        ];
        for n in &names {
            std::fs::write(dir.0.join(n), b"x").unwrap();
        }
        assert_eq!(remove_temporaries_of_dead_processes(&dir.0).unwrap(), 3);
        let mut left: Vec<String> =
            std::fs::read_dir(&dir.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, [names[3].clone(), "README.md".to_string()]);
        assert_eq!(temporary_pid(".x.tmp.12.4"), Some(12));
        assert_eq!(temporary_pid(".x.tmp-12.svg"), Some(12));
        assert_eq!(temporary_pid("x.tmp.12"), None);
        assert_eq!(temporary_pid(".x.tmp.ab"), None);
    }

    #[test]
    fn stale_temporaries_are_removed_and_nothing_else() {
        let dir = vlnbound_testkit::TempDir::new("io", "stale");
        for name in [".a.json.tmp.12", ".b.json.tmp.12.3", "a.json", ".hidden"] {
            std::fs::write(dir.0.join(name), b"x").unwrap();
        }
        assert_eq!(remove_stale_temporaries(&dir.0).unwrap(), 2);
        let mut left: Vec<String> =
            std::fs::read_dir(&dir.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, [".hidden", "a.json"]);
        assert_eq!(remove_stale_temporaries(&dir.0.join("missing")).unwrap(), 0);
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
                && is_temporary(".a.tmp.12")
        );
    }
}
