//! The run journal: results appended as JSON lines while a run goes on, so that a run killed
//! at any moment (even by `kill -9`) loses at most the line being written, and `--resume`
//! continues where it stopped.
//!
//! Each record is written with one `write` call of a complete line and flushed. On reopen a
//! trailing partial line (no newline, or not parseable) is cut off before appending.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::HarnessError;

/// An append-only JSON-lines file.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
    line: Vec<u8>,
}

impl Journal {
    /// Creates (truncating) a journal.
    pub fn create(path: &Path) -> Result<Self, HarnessError> {
        let file = File::create(path).map_err(|e| HarnessError::write(path, e))?;
        Ok(Self { path: path.to_path_buf(), file, line: Vec::with_capacity(4096) })
    }

    /// Opens an existing journal (or creates it), returning the records already in it. A
    /// damaged tail is cut off; damage before the tail is an error naming the line.
    pub fn reopen<T: DeserializeOwned>(path: &Path) -> Result<(Self, Vec<T>), HarnessError> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(HarnessError::read(path, e)),
        };
        let mut records = Vec::new();
        let mut good_len = 0usize;
        let mut start = 0usize;
        let mut line_no = 0usize;
        while start < bytes.len() {
            line_no += 1;
            let Some(nl) = bytes[start..].iter().position(|&b| b == b'\n') else { break };
            let line = &bytes[start..start + nl];
            match serde_json::from_slice::<T>(line) {
                Ok(r) => records.push(r),
                Err(e) => {
                    let is_last = start + nl + 1 >= bytes.len();
                    if !is_last {
                        return Err(HarnessError::Journal {
                            path: path.to_path_buf(),
                            line: line_no,
                            message: e.to_string(),
                        });
                    }
                    break;
                }
            }
            start += nl + 1;
            good_len = start;
        }
        let file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(false)
            .open(path)
            .map_err(|e| HarnessError::write(path, e))?;
        file.set_len(good_len as u64).map_err(|e| HarnessError::write(path, e))?;
        let mut j = Self { path: path.to_path_buf(), file, line: Vec::with_capacity(4096) };
        j.seek_end()?;
        Ok((j, records))
    }

    fn seek_end(&mut self) -> Result<(), HarnessError> {
        use std::io::Seek;
        self.file.seek(std::io::SeekFrom::End(0)).map(|_| ()).map_err(|e| HarnessError::write(&self.path, e))
    }

    /// Appends one record as a line and flushes it.
    pub fn append<T: Serialize>(&mut self, record: &T) -> Result<(), HarnessError> {
        self.push(record)?;
        self.flush()
    }

    /// Queues one record as a line; [`Journal::flush`] writes every queued line with one
    /// `write` (a group commit: a kill loses at most the unflushed lines, never half a line
    /// that a reader would keep).
    pub fn push<T: Serialize>(&mut self, record: &T) -> Result<(), HarnessError> {
        serde_json::to_writer(&mut self.line, record)
            .map_err(|e| HarnessError::write(&self.path, std::io::Error::other(e)))?;
        self.line.push(b'\n');
        Ok(())
    }

    /// Queues one already serialized line (with its trailing newline).
    pub fn push_line(&mut self, line: &[u8]) {
        self.line.extend_from_slice(line);
    }

    /// Writes the queued lines.
    pub fn flush(&mut self) -> Result<(), HarnessError> {
        if self.line.is_empty() {
            return Ok(());
        }
        let r = self.file.write_all(&self.line).map_err(|e| HarnessError::write(&self.path, e));
        self.line.clear();
        r
    }

    /// The journal's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// One record as a JSON line, newline included.
pub fn json_line<T: Serialize>(record: &T) -> Result<Vec<u8>, HarnessError> {
    let mut line = serde_json::to_vec(record).map_err(|e| HarnessError::Other(e.to_string()))?;
    line.push(b'\n');
    Ok(line)
}

/// Serializes records in the given order as JSON lines.
pub fn to_json_lines<'a, T: Serialize + 'a>(records: impl IntoIterator<Item = &'a T>) -> Result<Vec<u8>, HarnessError> {
    let mut out = Vec::new();
    for r in records {
        serde_json::to_writer(&mut out, r).map_err(|e| HarnessError::Other(e.to_string()))?;
        out.push(b'\n');
    }
    Ok(out)
}

/// Keeps the last record per key (a resumed run may repeat an episode whose line was cut).
pub fn dedup_by_key<K: Ord, T>(records: Vec<T>, key: impl Fn(&T) -> K) -> BTreeMap<K, T> {
    let mut map = BTreeMap::new();
    for r in records {
        map.insert(key(&r), r);
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct R {
        k: u32,
        text: String,
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vlnbound-journal-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join("j.jsonl")
    }

    #[test]
    fn cut_tail_is_dropped_and_appending_continues() {
        let p = tmp("tail");
        let mut j = Journal::create(&p).unwrap();
        for k in 0..3 {
            j.append(&R { k, text: "x".repeat(k as usize) }).unwrap();
        }
        drop(j);
        // Simulate kill -9 in the middle of the fourth line.
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"{\"k\":3,\"te").unwrap();
        drop(f);
        let (mut j, recs) = Journal::reopen::<R>(&p).unwrap();
        assert_eq!(recs.len(), 3);
        j.append(&R { k: 3, text: "y".into() }).unwrap();
        drop(j);
        let (_, recs) = Journal::reopen::<R>(&p).unwrap();
        assert_eq!(recs.iter().map(|r| r.k).collect::<Vec<_>>(), vec![0, 1, 2, 3]);
        assert_eq!(recs[3].text, "y");
    }

    #[test]
    fn damage_before_the_tail_names_the_line() {
        let p = tmp("damage");
        std::fs::write(&p, b"{\"k\":0,\"text\":\"\"}\nnot json\n{\"k\":2,\"text\":\"\"}\n").unwrap();
        let e = Journal::reopen::<R>(&p).unwrap_err().to_string();
        assert!(e.contains("j.jsonl") && e.contains("line 2"), "{e}");
    }
}
