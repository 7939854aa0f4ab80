//! JSON reading with `file:line:column` errors, and Python's non-finite number tokens.
//!
//! Python's `json` module writes and accepts `NaN`, `Infinity` and `-Infinity`, which are not
//! JSON. Files written by Python tools (submissions with NaN headings, connectivity files with a
//! broken pose) may contain them: [`find_non_finite`] locates them so that a loader can either
//! accept them where the official tools do or report the item that holds them.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::IoError;

/// Reads a whole file, naming it on failure.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|error| IoError::Read { path: path.to_path_buf(), error })
}

/// Parses `bytes` (the content of `path`) as `T`; errors carry `path:line:column`.
pub fn read_json_bytes<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, IoError> {
    serde_json::from_slice(bytes).map_err(|e| IoError::json(path, &e))
}

/// Reads and parses a JSON file.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, IoError> {
    read_json_bytes(path, &read_bytes(path)?)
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
        let e = read_json_bytes::<Vec<u32>>(Path::new("x.json"), b"[1,\n 2,,]").unwrap_err();
        match &e {
            IoError::Json { line, column, message, .. } => {
                assert_eq!((*line, *column), (2, 4));
                assert!(!message.contains("line"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().starts_with("x.json:2:4: "), "{e}");
    }
}
