//! The mutations of [`super`]: a seeded generator, a dictionary of tokens that break parsers,
//! and the edits real corruption makes (flipped bits, torn writes, duplicated or spliced
//! chunks) plus the ones attackers make (huge numbers, deep nesting).

use super::Seed;

/// Tokens every target gets: the values that break number, string and structure handling.
#[rustfmt::skip]
pub(super) const TOKENS: &[&[u8]] = &[
    b"NaN", b"Infinity", b"-Infinity", b"nan", b"inf", b"-inf", b"1e999", b"-1e999", b"1e300", b"-1e300", b"5e-324",
    b"-0", b"0", b"-1", b"4294967296", b"18446744073709551616", b"-9223372036854775809", b"9223372036854775807",
    b"0.1", b"null", b"true", b"\"", b"\\", b"[", b"]", b"{", b"}", b",", b":", b"=", b"\"\"", b"\"\\u0000\"",
    b"\"\\ud800\"", "\u{e9}".as_bytes(), "\u{1f600}".as_bytes(), b"\n", b"\r\n", b"\t", b"#", b"'", b"'''", b"\"\"\"",
    b"\0", b"\x80", b"\xff\xff\xff\xff\x0f", b"\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01",
];

/// Bytes that a single-byte change writes: the ones parsers branch on.
const BYTES: &[u8] = b"\0\x7f\x80\xff\"\\\n[]{},:= -.e0";

/// Openers whose repetition tests recursion limits.
const OPENERS: &[&[u8]] = &[b"[", b"{", b"{\"a\":", b"a = [", b"x = {a = ", b"\x01"];

/// SplitMix64: tiny, seedable, and every seed gives a well-mixed stream.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next_u64() % n as u64) as usize }
    }
}

/// The input of case `case`: seed `case` unchanged for the first cases, then a seed mutated
/// by a few stacked mutations drawn from a generator seeded by the case alone (so one case
/// is reproducible without running the ones before it).
pub fn case_input(base: u64, case: usize, seeds: &[Seed], dictionary: &[Vec<u8>], max_len: usize) -> Vec<u8> {
    if case < seeds.len() {
        return seeds[case].bytes.clone();
    }
    let mut rng = Rng::new(base ^ (case as u64).wrapping_mul(0xd6e8_feb8_6659_fd93));
    let mut input = seeds[rng.below(seeds.len())].bytes.clone();
    // Mostly one to three mutations; now and then many, to move far from the seed.
    let n = if rng.below(8) == 0 { 4 + rng.below(12) } else { 1 + rng.below(3) };
    for _ in 0..n {
        mutate(&mut rng, &mut input, seeds, dictionary);
    }
    input.truncate(max_len);
    input
}

/// Applies one random mutation to `input`.
pub fn mutate(rng: &mut Rng, input: &mut Vec<u8>, seeds: &[Seed], dictionary: &[Vec<u8>]) {
    let len = input.len();
    let at = rng.below(len + 1);
    let long = rng.below(4) == 0;
    let span = 1 + rng.below(if long { 256 } else { 16 });
    let end = (at + span).min(len);
    let token = |rng: &mut Rng| dictionary[rng.below(dictionary.len())].clone();
    match rng.below(12) {
        0 if len > 0 => input[at.min(len - 1)] ^= 1 << rng.below(8),
        1 if len > 0 => input[at.min(len - 1)] = BYTES[rng.below(BYTES.len())],
        2 => drop(input.drain(at..end)),
        3 => {
            let chunk = input[at..end].to_vec();
            let to = rng.below(len + 1);
            input.splice(to..to, chunk);
        }
        4 => input.truncate(at),
        5 => {
            // After a structural byte more often than not: that is where values and keys start.
            let to = boundary_near(input, at, rng.below(2) == 0);
            input.splice(to..to, token(rng));
        }
        6 => replace_run(input, at, |b| b.is_ascii_digit() || b"-+.eE".contains(&b), token(rng)),
        7 => {
            // The content of a quoted string (or of any run of letters) becomes a token.
            replace_run(input, at, |b| b.is_ascii_alphanumeric() || b == b'_', token(rng))
        }
        8 => {
            let other = &seeds[rng.below(seeds.len())].bytes;
            let from = rng.below(other.len() + 1);
            input.truncate(at);
            input.extend_from_slice(&other[from..]);
        }
        9 => {
            let opener = OPENERS[rng.below(OPENERS.len())];
            let depth = [10, 100, 1000, 20_000][rng.below(4)];
            let to = boundary_near(input, at, true);
            input.splice(to..to, opener.repeat(depth));
        }
        10 => {
            let chunk = input[at..end].to_vec();
            let times = [2, 10, 100, 1000][rng.below(4)];
            input.splice(at..at, chunk.repeat(times));
        }
        _ => {
            let other = rng.below(len + 1);
            let (a, b) = (at.min(other), at.max(other));
            if b + span <= len && a + span <= b {
                let (x, y) = (input[a..a + span].to_vec(), input[b..b + span].to_vec());
                input[a..a + span].copy_from_slice(&y);
                input[b..b + span].copy_from_slice(&x);
            }
        }
    }
}

/// The position after the first structural byte at or after `at`, or `at` itself.
fn boundary_near(input: &[u8], at: usize, structural: bool) -> usize {
    if !structural {
        return at;
    }
    input[at..].iter().position(|b| b"[{,:=\n".contains(b)).map_or(at, |k| at + k + 1)
}

/// Replaces the run of bytes matching `in_run` that contains or follows `at` with `token`.
fn replace_run(input: &mut Vec<u8>, at: usize, in_run: impl Fn(u8) -> bool, token: Vec<u8>) {
    let Some(start) = input[at..].iter().position(|&b| in_run(b)).map(|k| at + k) else { return };
    let end = input[start..].iter().position(|&b| !in_run(b)).map_or(input.len(), |k| start + k);
    input.splice(start..end, token);
}

/// The object and array elements of a top-level JSON array, byte for byte (scalar elements
/// are skipped): small seeds are cut from large real files this way, keeping their formatting.
pub fn json_array_elements(bytes: &[u8]) -> Vec<&[u8]> {
    let (mut depth, mut in_string, mut escaped, mut start) = (0usize, false, false, 0usize);
    let mut out = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                if depth == 2 {
                    start = i;
                }
            }
            b']' | b'}' => {
                if depth == 2 {
                    out.push(&bytes[start..=i]);
                }
                depth = depth.saturating_sub(1);
            }
            _ => {}
        }
    }
    out
}

/// A JSON array of `elements`, one per line.
pub fn json_array(elements: &[&[u8]]) -> Vec<u8> {
    [&b"[\n"[..], &elements.join(&b",\n"[..]), b"\n]\n"].concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_reproducible_and_seeds_come_first() {
        let seeds = vec![Seed::new("a", b"[1, 2, {\"k\": \"v\"}]".to_vec()), Seed::new("b", b"x = 1\n".to_vec())];
        let dict: Vec<Vec<u8>> = TOKENS.iter().map(|t| t.to_vec()).collect();
        assert_eq!(case_input(7, 1, &seeds, &dict, 1 << 20), seeds[1].bytes);
        let a: Vec<Vec<u8>> = (2..200).map(|k| case_input(7, k, &seeds, &dict, 1 << 20)).collect();
        let b: Vec<Vec<u8>> = (2..200).map(|k| case_input(7, k, &seeds, &dict, 1 << 20)).collect();
        assert_eq!(a, b);
        assert!(a.iter().filter(|x| **x != seeds[0].bytes && **x != seeds[1].bytes).count() > 150);
        assert!(a.iter().all(|x| x.len() <= 1 << 20));
    }

    #[test]
    fn json_elements_are_cut_byte_for_byte() {
        let text = b"[\n {\"a\": [1, \"]\"]},\n {\"b\": 2},\n {\"c\": 3}\n]";
        let elements = json_array_elements(text);
        assert_eq!(elements, [&b"{\"a\": [1, \"]\"]}"[..], b"{\"b\": 2}", b"{\"c\": 3}"]);
        assert_eq!(json_array(&elements[1..]), b"[\n{\"b\": 2},\n{\"c\": 3}\n]\n".to_vec());
    }
}
