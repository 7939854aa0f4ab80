//! Stable seeds: a portable hash of named parts, so that module seeds never depend on the
//! standard library's randomly keyed `DefaultHasher`, on the platform or on the run.

/// 64-bit FNV-1a over `parts`, each part followed by a `0xff` separator (a byte UTF-8 text
/// never contains), so that `["ab", "c"]` and `["a", "bc"]` hash differently.
///
/// Use it to derive an RNG seed from explicit inputs, e.g.
/// `stable_hash(&[b"ideal-masking", scan.as_bytes(), viewpoint.as_bytes(), &seed.to_le_bytes()])`.
pub fn stable_hash(parts: &[&[u8]]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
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
        // Published FNV-1a 64 vectors, for the plain (separator-free) byte loop used above.
        let plain = |s: &[u8]| {
            s.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
        };
        assert_eq!(plain(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(plain(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(plain(b"foobar"), 0x8594_4171_f739_67e8);
        // With the separator: one part "a" is the plain hash of "a\xff".
        assert_eq!(stable_hash(&[b"a"]), plain(b"a\xff"));
        assert_ne!(stable_hash(&[b"ab", b"c"]), stable_hash(&[b"a", b"bc"]));
        assert_ne!(stable_hash(&[b"", b""]), stable_hash(&[b""]));
    }
}
