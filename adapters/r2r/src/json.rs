//! JSON reading with `file:line:column` errors, Python's non-finite number tokens, and atomic
//! writes.
//!
//! Python's `json` module writes and accepts `NaN`, `Infinity` and `-Infinity`, which are not
//! JSON. Files written by Python tools (submissions with NaN headings, connectivity files with a
//! broken pose) may contain them: [`find_non_finite`] locates them so that a loader can either
//! accept them where the official tools do or report the item that holds them.

use std::io::Write;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::R2rError;

/// Reads a whole file, naming it on failure.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, R2rError> {
    std::fs::read(path).map_err(|e| R2rError::io(path, e))
}

/// Parses `bytes` (the content of `path`) as `T`; errors carry `path:line:column`.
pub fn parse<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, R2rError> {
    serde_json::from_slice(bytes).map_err(|e| R2rError::json(path, e))
}

/// Reads and parses a JSON file.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, R2rError> {
    parse(path, &read_bytes(path)?)
}

/// A `NaN` / `Infinity` / `-Infinity` token outside any string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFiniteToken {
    /// Byte offset of the token.
    pub offset: usize,
    /// Byte length of the token.
    pub len: usize,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (bytes).
    pub column: usize,
}

/// All non-finite number tokens of `bytes`, in file order.
pub fn find_non_finite(bytes: &[u8]) -> Vec<NonFiniteToken> {
    let mut out = Vec::new();
    let (mut in_string, mut escaped) = (false, false);
    let (mut line, mut line_start) = (1usize, 0usize);
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        if b == b'\n' {
            line += 1;
            line_start = i + 1;
        }
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if b == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        let len = [&b"NaN"[..], b"Infinity", b"-Infinity"].iter().find(|t| bytes[i..].starts_with(t)).map(|t| t.len());
        if let Some(len) = len {
            out.push(NonFiniteToken { offset: i, len, line, column: i - line_start + 1 });
            i += len;
        } else {
            i += 1;
        }
    }
    out
}

/// `bytes` with every token of `tokens` (from [`find_non_finite`]) replaced by `null`.
pub fn replace_non_finite(bytes: &[u8], tokens: &[NonFiniteToken]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len());
    let mut at = 0;
    for t in tokens {
        out.extend_from_slice(&bytes[at..t.offset]);
        out.extend_from_slice(b"null");
        at = t.offset + t.len;
    }
    out.extend_from_slice(&bytes[at..]);
    out
}

/// Writes `value` as pretty JSON to `path` atomically: a temporary file in the same directory,
/// then a rename, so a reader never sees a half-written file.
pub fn write_json_atomic<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), R2rError> {
    let text =
        serde_json::to_vec_pretty(value).map_err(|e| R2rError::invalid(path, format!("cannot serialise JSON: {e}")))?;
    write_atomic(path, &text)
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), R2rError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        R2rError::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_tokens_outside_strings_only() {
        let text = b"[\"NaN\", NaN,\n -Infinity, \"a\\\"Infinity\", Infinity]";
        let t = find_non_finite(text);
        assert_eq!(t.len(), 3, "{t:?}");
        assert_eq!((t[0].line, t[0].column, t[0].len), (1, 9, 3));
        assert_eq!((t[1].line, t[1].column, t[1].len), (2, 2, 9));
        assert_eq!(t[2].len, 8);
        let fixed = replace_non_finite(text, &t);
        let v: serde_json::Value = serde_json::from_slice(&fixed).unwrap();
        assert_eq!(v[1], serde_json::Value::Null);
        assert_eq!(v[3], serde_json::Value::String("a\"Infinity".into()));
    }

    #[test]
    fn json_errors_carry_line_and_column_once() {
        let e = parse::<Vec<u32>>(Path::new("x.json"), b"[1,\n 2,,]").unwrap_err();
        match &e {
            R2rError::Json { line, column, message, .. } => {
                assert_eq!((*line, *column), (2, 4));
                assert!(!message.contains("line"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().starts_with("x.json:2:4: "), "{e}");
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = std::env::temp_dir().join(format!("vlnbound-r2r-json-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.json");
        write_json_atomic(&p, &vec![1, 2]).unwrap();
        write_json_atomic(&p, &vec![3]).unwrap();
        let back: Vec<u32> = read_json(&p).unwrap();
        assert_eq!(back, vec![3]);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
