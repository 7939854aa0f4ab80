//! A small reader (and writer) of numpy's `.npy` format, versions 1.0 to 3.0, for the dtypes the
//! NPZ recordings use: little-endian `<f4`, `<f8`, `<i4`, `<i8`, C or Fortran order, any shape.
//!
//! The header is a Python dict literal, `{'descr': '<f8', 'fortran_order': False, 'shape': (3, 6), }`,
//! padded with spaces and a newline; the data follows it and must be exactly
//! `product(shape) * itemsize` bytes.

use std::path::Path;

use crate::ReplayError;

const MAGIC: &[u8] = b"\x93NUMPY";

/// The values of an array, converted to C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyData {
    /// `<f4`.
    F32(Vec<f32>),
    /// `<f8`.
    F64(Vec<f64>),
    /// `<i4`.
    I32(Vec<i32>),
    /// `<i8`.
    I64(Vec<i64>),
}

/// One array: its shape and its values in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// The shape (`[]` for a scalar).
    pub shape: Vec<usize>,
    /// The values, row-major.
    pub data: NpyData,
}

impl NpyArray {
    /// The numpy dtype string of the data (`"<f8"`).
    pub fn descr(&self) -> &'static str {
        match self.data {
            NpyData::F32(_) => "<f4",
            NpyData::F64(_) => "<f8",
            NpyData::I32(_) => "<i4",
            NpyData::I64(_) => "<i8",
        }
    }

    /// The values as `f64` when the dtype is a float (`<f4` widened exactly).
    pub fn floats(&self) -> Option<Vec<f64>> {
        match &self.data {
            NpyData::F32(v) => Some(v.iter().map(|x| f64::from(*x)).collect()),
            NpyData::F64(v) => Some(v.clone()),
            _ => None,
        }
    }

    /// The values as `i64` when the dtype is an integer.
    pub fn ints(&self) -> Option<Vec<i64>> {
        match &self.data {
            NpyData::I32(v) => Some(v.iter().map(|x| i64::from(*x)).collect()),
            NpyData::I64(v) => Some(v.clone()),
            _ => None,
        }
    }

    /// The array as `np.save` writes it (format 1.0, C order, header padded to 64 bytes).
    pub fn to_bytes(&self) -> Vec<u8> {
        let shape = match self.shape.as_slice() {
            [n] => format!("({n},)"),
            dims => format!("({})", dims.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
        };
        let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}", self.descr());
        let unpadded = MAGIC.len() + 2 + 2 + header.len() + 1;
        header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
        header.push('\n');
        let mut out = Vec::with_capacity(unpadded + 64 + 8 * self.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        match &self.data {
            NpyData::F32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            NpyData::F64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            NpyData::I32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            NpyData::I64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        out
    }

    /// The number of values.
    pub fn len(&self) -> usize {
        match &self.data {
            NpyData::F32(v) => v.len(),
            NpyData::F64(v) => v.len(),
            NpyData::I32(v) => v.len(),
            NpyData::I64(v) => v.len(),
        }
    }

    /// Whether the array holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Parses the `.npy` content `bytes` of array `name` in file `path` (errors name both).
pub fn parse_npy(path: &Path, name: &str, bytes: &[u8]) -> Result<NpyArray, ReplayError> {
    parse(bytes).map_err(|detail| ReplayError::invalid(path, format!("array `{name}`"), detail))
}

fn parse(bytes: &[u8]) -> Result<NpyArray, String> {
    if !bytes.starts_with(MAGIC) || bytes.len() < MAGIC.len() + 4 {
        return Err("not a .npy array (no \\x93NUMPY magic)".into());
    }
    let major = bytes[MAGIC.len()];
    let (len_bytes, start) = match major {
        1 => (2, MAGIC.len() + 4),
        2 | 3 => (4, MAGIC.len() + 6),
        v => return Err(format!("unsupported .npy format version {v}")),
    };
    let size_at = MAGIC.len() + 2;
    let field = bytes.get(size_at..size_at + len_bytes).ok_or("truncated .npy header")?;
    let header_len = field.iter().rev().fold(0usize, |acc, b| (acc << 8) | usize::from(*b));
    let header = bytes.get(start..start + header_len).ok_or("truncated .npy header")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
    let (descr, fortran, shape) = parse_header(header)?;
    let count = shape.iter().try_fold(1usize, |acc, d| acc.checked_mul(*d)).ok_or("shape too large")?;
    let itemsize = match descr.as_str() {
        "<f4" | "<i4" => 4,
        "<f8" | "<i8" => 8,
        d if d.starts_with('>') => return Err(format!("big-endian dtype `{d}` is not supported")),
        d if d.contains('U') || d.contains('S') => {
            return Err(format!("string dtype `{d}` is not read: string tables go in the sidecar"));
        }
        d if d.contains('O') => return Err(format!("object dtype `{d}` (a pickle) is not read")),
        d => return Err(format!("dtype `{d}` is not one of <f4, <f8, <i4, <i8")),
    };
    let body = &bytes[start + header_len..];
    let expected = count.checked_mul(itemsize).ok_or("shape too large")?;
    if body.len() != expected {
        return Err(format!("shape {shape:?} of {descr} needs {expected} bytes of data, found {}", body.len()));
    }
    let order = if fortran { fortran_to_c(&shape) } else { (0..count).collect() };
    let data = match descr.as_str() {
        "<f4" => NpyData::F32(order.iter().map(|&k| f32::from_le_bytes(word(body, k))).collect()),
        "<f8" => NpyData::F64(order.iter().map(|&k| f64::from_le_bytes(word(body, k))).collect()),
        "<i4" => NpyData::I32(order.iter().map(|&k| i32::from_le_bytes(word(body, k))).collect()),
        _ => NpyData::I64(order.iter().map(|&k| i64::from_le_bytes(word(body, k))).collect()),
    };
    Ok(NpyArray { shape, data })
}

/// The `k`-th `N`-byte word of `body` (in range: the length was checked).
fn word<const N: usize>(body: &[u8], k: usize) -> [u8; N] {
    let mut w = [0u8; N];
    w.copy_from_slice(&body[k * N..(k + 1) * N]);
    w
}

/// For each C-order position, the position of the same element in Fortran order.
fn fortran_to_c(shape: &[usize]) -> Vec<usize> {
    let count: usize = shape.iter().product();
    let mut strides = vec![1usize; shape.len()];
    for j in 1..shape.len() {
        strides[j] = strides[j - 1] * shape[j - 1];
    }
    (0..count)
        .map(|mut c| {
            let mut f = 0;
            for j in (0..shape.len()).rev() {
                f += (c % shape[j]) * strides[j];
                c /= shape[j];
            }
            f
        })
        .collect()
}

/// Reads the header dict: `descr`, `fortran_order` and `shape`, no other key.
fn parse_header(text: &str) -> Result<(String, bool, Vec<usize>), String> {
    let mut p = Literal { s: text.as_bytes(), at: 0 };
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    p.expect(b'{')?;
    loop {
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        p.expect(b':')?;
        match key.as_str() {
            "descr" => descr = Some(p.string()?),
            "fortran_order" => fortran = Some(p.boolean()?),
            "shape" => shape = Some(p.tuple()?),
            other => return Err(format!("unexpected key `{other}` in the .npy header")),
        }
        if !p.eat(b',') {
            p.expect(b'}')?;
            break;
        }
    }
    if !p.rest().trim().is_empty() {
        return Err(format!("unexpected `{}` after the .npy header dict", p.rest().trim()));
    }
    let missing = |k: &str| format!("the .npy header has no `{k}`");
    Ok((
        descr.ok_or_else(|| missing("descr"))?,
        fortran.ok_or_else(|| missing("fortran_order"))?,
        shape.ok_or_else(|| missing("shape"))?,
    ))
}

/// A cursor over a Python literal.
struct Literal<'a> {
    s: &'a [u8],
    at: usize,
}

impl Literal<'_> {
    fn skip_space(&mut self) {
        while self.s.get(self.at).is_some_and(u8::is_ascii_whitespace) {
            self.at += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.skip_space();
        let hit = self.s.get(self.at) == Some(&c);
        self.at += usize::from(hit);
        hit
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("malformed .npy header: expected `{}` at byte {}", c as char, self.at))
        }
    }

    fn rest(&self) -> String {
        String::from_utf8_lossy(&self.s[self.at.min(self.s.len())..]).into_owned()
    }

    fn string(&mut self) -> Result<String, String> {
        self.skip_space();
        let quote = *self
            .s
            .get(self.at)
            .filter(|q| **q == b'\'' || **q == b'"')
            .ok_or_else(|| format!("malformed .npy header: expected a quoted string at byte {}", self.at))?;
        let start = self.at + 1;
        let len =
            self.s[start..].iter().position(|c| *c == quote).ok_or("malformed .npy header: unterminated string")?;
        self.at = start + len + 1;
        Ok(String::from_utf8_lossy(&self.s[start..start + len]).into_owned())
    }

    fn boolean(&mut self) -> Result<bool, String> {
        self.skip_space();
        for (word, value) in [("True", true), ("False", false)] {
            if self.s[self.at..].starts_with(word.as_bytes()) {
                self.at += word.len();
                return Ok(value);
            }
        }
        Err(format!("malformed .npy header: expected True or False at byte {}", self.at))
    }

    fn tuple(&mut self) -> Result<Vec<usize>, String> {
        self.expect(b'(')?;
        let mut dims = Vec::new();
        loop {
            if self.eat(b')') {
                return Ok(dims);
            }
            let start = self.at;
            while self.s.get(self.at).is_some_and(u8::is_ascii_digit) {
                self.at += 1;
            }
            let digits = std::str::from_utf8(&self.s[start..self.at]).unwrap_or_default();
            dims.push(digits.parse().map_err(|_| format!("malformed .npy header: bad dimension at byte {start}"))?);
            if !self.eat(b',') {
                self.expect(b')')?;
                return Ok(dims);
            }
        }
    }
}

#[cfg(test)]
mod tests;
