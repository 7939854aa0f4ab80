//! Exclusive locks on directories, so two processes never write one run directory at once.
//!
//! The lock is an advisory `flock`-style lock (std's `File::try_lock`) on a file inside the
//! directory. The operating system drops it when the process exits, however it exits (a kill
//! included), so a crashed run never leaves a lock behind that a person has to remove.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::IoError;

/// The lock file's name inside a locked directory.
pub const LOCK_FILE: &str = ".vlnbound.lock";

/// Why a directory could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds the lock; `holder` is what it wrote into the lock file (its pid
    /// and command), when readable.
    Held {
        /// The lock file.
        path: PathBuf,
        /// The holder's description, possibly empty.
        holder: String,
    },
    /// The lock file could not be created or locked.
    Io(IoError),
}

impl std::fmt::Display for LockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LockError::Held { path, holder } => {
                let dir = path.parent().unwrap_or(path);
                write!(f, "{} is in use by another vlnbound process", dir.display())?;
                if !holder.is_empty() {
                    write!(f, " ({holder})")?;
                }
                write!(f, "; wait for it to finish, or use another output directory")
            }
            LockError::Io(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for LockError {}

/// An exclusive lock on a directory, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Locks `dir` (which must exist) without waiting; `who` describes this process for the
    /// message another process gets (e.g. `"vlnbound run exp.toml"`).
    pub fn try_acquire(dir: &Path, who: &str) -> Result<Self, LockError> {
        let path = dir.join(LOCK_FILE);
        let write_err = |error| LockError::Io(IoError::Write { path: path.clone(), error });
        let mut file =
            OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(write_err)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                return Err(LockError::Held { path, holder: holder.trim().to_string() });
            }
            Err(TryLockError::Error(error)) => return Err(write_err(error)),
        }
        // Who holds it, for the other process's message; the lock itself is what counts.
        let note = format!("pid {}: {who}\n", std::process::id());
        let _ = file.set_len(0).and_then(|()| file.rewind()).and_then(|()| file.write_all(note.as_bytes()));
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_a_locked_directory_is_refused_naming_the_holder() {
        let dir = vlnbound_testkit::TempDir::new("io", "lock");
        let first = DirLock::try_acquire(&dir.0, "first run").expect("the first lock");
        let second = DirLock::try_acquire(&dir.0, "second run").expect_err("the second must wait");
        let text = second.to_string();
        assert!(text.contains("in use by another vlnbound process"), "{text}");
        assert!(text.contains("first run") && text.contains(&std::process::id().to_string()), "{text}");
        drop(first);
        DirLock::try_acquire(&dir.0, "third run").expect("free again once dropped");
    }
}
