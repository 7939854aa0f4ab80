//! A minimal zip container: stored (uncompressed) entries, no zip64, with its own CRC-32.

/// The CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) that zip requires.
pub(crate) fn crc32(bytes: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut t = [0u32; 256];
        for (i, slot) in t.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
            *slot = c;
        }
        t
    });
    !bytes.iter().fold(!0u32, |c, &b| table[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8))
}

/// DOS date 1980-01-01, time 00:00: fixed, so that equal contents give equal archives.
const DOS_DATE: u16 = (1 << 5) | 1;
const DOS_TIME: u16 = 0;

fn u32_of(n: usize, what: &str) -> Result<u32, String> {
    u32::try_from(n).map_err(|_| format!("{what} is {n} bytes, over the 4 GiB a zip without zip64 holds"))
}

/// A zip archive of `entries` (name, bytes), stored in order.
pub(crate) fn stored_zip(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data) in entries {
        let offset = u32_of(out.len(), "the archive")?;
        let size = u32_of(data.len(), name)?;
        let crc = crc32(data);
        let name_len = u16::try_from(name.len()).map_err(|_| format!("entry name `{name}` is too long"))?;
        // Local file header.
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        for v in [20u16, 0, 0, DOS_TIME, DOS_DATE] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, size, size] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&name_len.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(data);
        // Central directory header.
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        for v in [20u16, 20, 0, 0, DOS_TIME, DOS_DATE] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, size, size] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        for v in [name_len, 0, 0, 0, 0] {
            central.extend_from_slice(&v.to_le_bytes());
        }
        central.extend_from_slice(&0u32.to_le_bytes());
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let cd_offset = u32_of(out.len(), "the archive")?;
    let cd_size = u32_of(central.len(), "the central directory")?;
    let count = u16::try_from(entries.len()).map_err(|_| "too many entries".to_string())?;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    for v in [0u16, 0, count, count] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

/// The entries of a stored zip, read through its local headers in order; CRCs are checked.
pub(crate) fn read_stored_zip(bytes: &[u8]) -> Result<Vec<(String, Vec<u8>)>, String> {
    let u16_at = |i: usize| bytes.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let u32_at = |i: usize| bytes.get(i..i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let mut out = Vec::new();
    let mut at = 0usize;
    while u32_at(at) == Some(0x0403_4b50) {
        let truncated = || format!("entry at byte {at} is truncated");
        let method = u16_at(at + 8).ok_or_else(truncated)?;
        if method != 0 {
            return Err(format!("entry at byte {at} is compressed (method {method}); only stored entries are read"));
        }
        let crc = u32_at(at + 14).ok_or_else(truncated)?;
        let size = u32_at(at + 18).ok_or_else(truncated)? as usize;
        let name_len = u16_at(at + 26).ok_or_else(truncated)? as usize;
        let extra_len = u16_at(at + 28).ok_or_else(truncated)? as usize;
        let name_start = at + 30;
        let data_start = name_start + name_len + extra_len;
        let name = bytes.get(name_start..name_start + name_len).ok_or_else(truncated)?;
        let data = bytes.get(data_start..data_start + size).ok_or_else(truncated)?;
        let name = String::from_utf8_lossy(name).into_owned();
        if crc32(data) != crc {
            return Err(format!("entry `{name}`: CRC mismatch"));
        }
        out.push((name, data.to_vec()));
        at = data_start + size;
    }
    if u32_at(at) != Some(0x0201_4b50) {
        return Err(format!("no central directory after the entries (byte {at})"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_reference_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn stored_zip_round_trips() {
        let entries = vec![("a.npy".to_string(), b"hello".to_vec()), ("b.npy".to_string(), vec![0u8; 1000])];
        let z = stored_zip(&entries).unwrap();
        assert_eq!(read_stored_zip(&z).unwrap(), entries);
    }
}
