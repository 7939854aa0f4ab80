//! Text normalisation shared by the vocabulary mapper, the masking order and the planners, so
//! that "Couch", "couches" and REVERIE's `sliding#door` compare the same way everywhere.

/// Lower-cases a label, turns `#`, `_` and `-` into spaces, drops a trailing instance number
/// (`suitcase_2` -> `suitcase`) and collapses whitespace.
pub fn normalize_label(label: &str) -> String {
    let lowered: String = label
        .chars()
        .map(|c| match c {
            '#' | '_' | '-' | '/' => ' ',
            c => c.to_ascii_lowercase(),
        })
        .collect();
    let mut words: Vec<&str> = lowered.split_whitespace().collect();
    while words.len() > 1 && words.last().is_some_and(|w| w.chars().all(|c| c.is_ascii_digit())) {
        words.pop();
    }
    words.join(" ")
}

/// Splits text into lower-case alphabetic word tokens (apostrophes dropped, digits kept apart).
pub fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            cur.push(c.to_ascii_lowercase());
        } else if c == '\'' {
            continue;
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A conservative English singular: `chairs` -> `chair`, `stairs` stays, `shelves` -> `shelf`,
/// `benches` -> `bench`, `glasses` -> `glass`.
pub fn singular(word: &str) -> String {
    const KEEP: [&str; 10] = ["stairs", "glass", "grass", "bus", "lens", "dress", "news", "series", "steps", "class"];
    if word.len() <= 3 || KEEP.contains(&word) || word.ends_with("ss") || word.ends_with("us") || word.ends_with("is") {
        return word.to_string();
    }
    if let Some(stem) = word.strip_suffix("ves") {
        // -f and -fe plurals, compounds included (bookshelves); every other -ves word only
        // loses its s (stoves, gloves, alcoves, olives).
        const F: [&str; 10] = ["shel", "hal", "wol", "lea", "loa", "thie", "cal", "scar", "hoo", "whar"];
        if F.iter().any(|f| stem.ends_with(f)) {
            return format!("{stem}f");
        }
        if stem.ends_with("kni") || stem.ends_with("wi") || stem == "li" {
            return format!("{stem}fe");
        }
        return format!("{stem}ve");
    }
    if let Some(stem) = word.strip_suffix("ies") {
        return format!("{stem}y");
    }
    for suffix in ["ches", "shes", "sses", "xes"] {
        if word.ends_with(suffix) {
            return word[..word.len() - 2].to_string();
        }
    }
    word.strip_suffix('s').map_or_else(|| word.to_string(), str::to_string)
}

/// Tokens of `text`, each made singular.
pub fn singular_tokens(text: &str) -> Vec<String> {
    tokens(text).iter().map(|t| singular(t)).collect()
}

/// Whether the (already singularised) token sequence `haystack` contains the phrase `phrase`
/// as consecutive tokens, comparing singular forms.
pub fn contains_phrase(haystack: &[String], phrase: &str) -> bool {
    contains_tokens(haystack, &singular_tokens(phrase))
}

/// Whether `haystack` contains `needle` (both already singular tokens) as consecutive tokens;
/// an empty needle is never contained. For callers that tokenise a phrase once and test it
/// against many texts.
pub fn contains_tokens(haystack: &[String], needle: &[String]) -> bool {
    if needle.is_empty() || needle.len() > haystack.len() {
        return false;
    }
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_normalise() {
        assert_eq!(normalize_label("sliding#doors"), "sliding doors");
        assert_eq!(normalize_label("suitcase_2"), "suitcase");
        assert_eq!(normalize_label("  Kitchen  Counter "), "kitchen counter");
        assert_eq!(normalize_label("7"), "7");
    }

    #[test]
    fn plurals_become_singular() {
        for (p, s) in [
            ("chairs", "chair"),
            ("shelves", "shelf"),
            ("benches", "bench"),
            ("stairs", "stairs"),
            ("bodies", "body"),
            ("glass", "glass"),
            ("boxes", "box"),
            ("knives", "knife"),
        ] {
            assert_eq!(singular(p), s, "{p}");
        }
        for (p, s) in [
            ("bookshelves", "bookshelf"),
            ("stoves", "stove"),
            ("gloves", "glove"),
            ("alcoves", "alcove"),
            ("olives", "olive"),
            ("leaves", "leaf"),
            ("halves", "half"),
            ("lives", "life"),
            ("valves", "valve"),
        ] {
            assert_eq!(singular(p), s, "{p}");
        }
    }

    #[test]
    fn phrases_match_on_token_boundaries() {
        let toks = singular_tokens("Walk past the dining tables, then stop at the arm-chair.");
        assert!(contains_phrase(&toks, "dining table"));
        assert!(contains_phrase(&toks, "table"));
        assert!(contains_phrase(&toks, "arm chair"));
        assert!(!contains_phrase(&toks, "tab"));
        assert!(!contains_phrase(&toks, "dining chair"));
    }
}
