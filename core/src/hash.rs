//! Stable hashing: FNV-1a, portable and unkeyed, so that seeds and hash-map keys never depend
//! on the standard library's randomly keyed `DefaultHasher`, on the platform or on the run.
//!
//! - [`stable_hash`] derives an RNG seed from explicit named parts.
//! - [`fnv1a`] hashes one byte string; [`FnvHasher`] / [`FnvMap`] serve the small string-keyed
//!   maps of hot paths (a few nanoseconds per short key where SipHash takes tens).

use std::hash::{BuildHasherDefault, Hasher};

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// The FNV-1a 64-bit hasher.
#[derive(Debug, Clone, Copy)]
pub struct FnvHasher(u64);

impl Default for FnvHasher {
    fn default() -> Self {
        FnvHasher(OFFSET)
    }
}

impl Hasher for FnvHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
}

/// A `HashMap` with FNV-1a hashing.
pub type FnvMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<FnvHasher>>;

/// The plain FNV-1a 64-bit hash of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = FnvHasher::default();
    h.write(bytes);
    h.finish()
}

/// 64-bit FNV-1a over `parts`, each part followed by a `0xff` separator (a byte UTF-8 text
/// never contains), so that `["ab", "c"]` and `["a", "bc"]` hash differently.
///
/// Use it to derive an RNG seed from explicit inputs, e.g.
/// `stable_hash(&[b"ideal-masking", scan.as_bytes(), viewpoint.as_bytes(), &seed.to_le_bytes()])`.
pub fn stable_hash(parts: &[&[u8]]) -> u64 {
    let mut h = OFFSET;
    for part in parts {
        for &b in part.iter().chain(std::iter::once(&0xff)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(PRIME);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_fnv1a_reference_vectors() {
        // Published FNV-1a 64 vectors, for the plain (separator-free) hash.
        let plain = fnv1a;
        assert_eq!(plain(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(plain(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(plain(b"foobar"), 0x8594_4171_f739_67e8);
        // With the separator: one part "a" is the plain hash of "a\xff".
        assert_eq!(stable_hash(&[b"a"]), plain(b"a\xff"));
        assert_ne!(stable_hash(&[b"ab", b"c"]), stable_hash(&[b"a", b"bc"]));
        assert_ne!(stable_hash(&[b"", b""]), stable_hash(&[b""]));
    }
}
