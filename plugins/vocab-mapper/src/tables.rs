//! The mapping tables, embedded at build time from `data/` and parsed once per process.
//!
//! Every label is compared by its [`key`]: [`normalize_label`] (lower case; `#`, `_`, `-`, `/`
//! as spaces; trailing instance numbers dropped) with each word made [`singular`].

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::sync::OnceLock;

use vlnbound_plugin_sdk::core::text::{normalize_label, singular};
use vlnbound_plugin_sdk::core::tsv::TsvTable;

/// The navigation vocabulary and its aliases (hand-written).
const NAV_VOCABULARY: &str = include_str!("../data/nav_vocabulary.tsv");
/// Labels dropped in every vocabulary (hand-written).
const DROPPED: &str = include_str!("../data/dropped.tsv");

/// The detector vocabularies: name and table (`label  nav  [rule]`, `nav` empty = dropped).
/// `mpcat40` is hand-written, the others derived by `scripts/derive_vocab_tables.py`.
const VOCABULARY_TABLES: [(&str, &str, &str); 5] = [
    ("scannet20", "scannet20.tsv", include_str!("../data/scannet20.tsv")),
    ("scannet200", "scannet200.tsv", include_str!("../data/scannet200.tsv")),
    ("nyu40", "nyu40.tsv", include_str!("../data/nyu40.tsv")),
    ("mpcat40", "mpcat40.tsv", include_str!("../data/mpcat40.tsv")),
    ("matterport-raw", "matterport_raw.tsv", include_str!("../data/matterport_raw.tsv")),
];

/// Words after which a label's head cannot lie (`basket of towels`, `chair /w books`,
/// `window / other room`): the same list as `scripts/derive_vocab_tables.py`.
const CONNECTORS: [&str; 23] = [
    "of",
    "with",
    "w",
    "for",
    "in",
    "on",
    "under",
    "behind",
    "across",
    "from",
    "above",
    "below",
    "near",
    "at",
    "over",
    "and",
    "or",
    "into",
    "other",
    "otherroom",
    "outside",
    "reflection",
    "upstairs",
];

/// The lookup key of a label.
pub fn key(label: &str) -> String {
    let words: Vec<String> = normalize_label(label).split(' ').filter(|w| !w.is_empty()).map(singular).collect();
    words.join(" ")
}

/// What a table or the alias rules say about a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict<'a> {
    /// The label maps to this navigation term.
    Term(&'a str),
    /// The label is known and deliberately dropped (structure, parts, catch-alls).
    Dropped,
}

/// All tables, parsed.
#[derive(Debug, Clone, Default)]
pub struct Tables {
    terms: BTreeMap<String, String>,
    aliases: HashMap<String, String>,
    dropped: HashSet<String>,
    vocabularies: BTreeMap<&'static str, HashMap<String, Option<String>>>,
}

impl Tables {
    /// The embedded tables, parsed on first use. An error names the data file and line.
    pub fn embedded() -> Result<&'static Tables, String> {
        static TABLES: OnceLock<Result<Tables, String>> = OnceLock::new();
        TABLES.get_or_init(Self::parse_embedded).as_ref().map_err(Clone::clone)
    }

    fn parse_embedded() -> Result<Tables, String> {
        let mut t = Tables::default();
        for (line, fields) in rows("nav_vocabulary.tsv", NAV_VOCABULARY, 3)? {
            let term = fields[0].trim().to_string();
            let k = key(&term);
            if let Some(other) = t.terms.get(&k) {
                return Err(format!("nav_vocabulary.tsv:{line}: term `{term}` has the key `{k}` of term `{other}`"));
            }
            for alias in std::iter::once(fields[0]).chain(fields[2].split(';').filter(|a| !a.trim().is_empty())) {
                let ak = key(alias);
                match t.aliases.get(&ak) {
                    Some(other) if *other != term => {
                        return Err(format!("nav_vocabulary.tsv:{line}: `{alias}` is already an alias of `{other}`"));
                    }
                    _ => t.aliases.insert(ak, term.clone()),
                };
            }
            t.terms.insert(k, term);
        }
        for (line, fields) in rows("dropped.tsv", DROPPED, 1)? {
            let k = key(fields[0]);
            if let Some(term) = t.aliases.get(&k) {
                return Err(format!("dropped.tsv:{line}: `{}` is also an alias of `{term}`", fields[0]));
            }
            t.dropped.insert(k);
        }
        for (name, file, text) in VOCABULARY_TABLES {
            let mut table = HashMap::new();
            for (line, fields) in rows(file, text, 2)? {
                let nav = fields[1].trim();
                if !nav.is_empty() && !t.terms.values().any(|term| term == nav) {
                    return Err(format!("{file}:{line}: `{nav}` is not a navigation term"));
                }
                let k = key(fields[0]);
                let value = (!nav.is_empty()).then(|| nav.to_string());
                // Variant spellings may share a key; they must agree.
                if let Some(previous) = table.insert(k.clone(), value.clone())
                    && previous != value
                {
                    return Err(format!(
                        "{file}:{line}: `{}` (key `{k}`) maps to {value:?}, an earlier label with that key to {previous:?}",
                        fields[0]
                    ));
                }
            }
            t.vocabularies.insert(name, table);
        }
        Ok(t)
    }

    /// The navigation terms, sorted.
    pub fn terms(&self) -> impl Iterator<Item = &str> {
        self.terms.values().map(String::as_str)
    }

    /// The navigation term whose [`key`] is `k` (terms are written as instructions write them:
    /// `stairs`, `blinds`, `clothes`; their keys are singular).
    pub fn term(&self, k: &str) -> Option<&str> {
        self.terms.get(k).map(String::as_str)
    }

    /// The term of which `k` is the key of a term or an alias (exact; no head rule).
    pub fn alias(&self, k: &str) -> Option<&str> {
        self.aliases.get(k).map(String::as_str)
    }

    /// Whether `k` is explicitly dropped.
    pub fn is_dropped(&self, k: &str) -> bool {
        self.dropped.contains(k)
    }

    /// The names of the table vocabularies.
    pub fn table_vocabularies(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.vocabularies.keys().copied()
    }

    /// Every label key of a table vocabulary with its verdict, sorted by key.
    pub fn table(&self, vocabulary: &str) -> Option<Vec<(&str, Verdict<'_>)>> {
        let table = self.vocabularies.get(vocabulary)?;
        let mut out: Vec<(&str, Verdict<'_>)> =
            table.iter().map(|(k, v)| (k.as_str(), v.as_deref().map_or(Verdict::Dropped, Verdict::Term))).collect();
        out.sort_by(|a, b| a.0.cmp(b.0));
        Some(out)
    }

    /// A table vocabulary's verdict on `k`: `None` when the label is not in the table (or the
    /// vocabulary has no table).
    pub fn in_table(&self, vocabulary: &str, k: &str) -> Option<Verdict<'_>> {
        let entry = self.vocabularies.get(vocabulary)?.get(k)?;
        Some(entry.as_deref().map_or(Verdict::Dropped, Verdict::Term))
    }

    /// The alias rules on `k`: dropped, a term or alias, or else the longest trailing run of
    /// words (before the first connector word) that is one. `None` when nothing applies.
    pub fn by_alias(&self, k: &str) -> Option<Verdict<'_>> {
        let judge = |s: &str| {
            if self.dropped.contains(s) {
                Some(Verdict::Dropped)
            } else {
                self.aliases.get(s).map(|t| Verdict::Term(t.as_str()))
            }
        };
        if let Some(v) = judge(k) {
            return Some(v);
        }
        let words: Vec<&str> = k.split(' ').collect();
        let cut = words.iter().skip(1).position(|w| CONNECTORS.contains(w)).map_or(words.len(), |i| i + 1);
        // With a connector the whole part before it is a candidate; without one it was judged above.
        let first = if cut < words.len() { 0 } else { 1 };
        (first..cut).find_map(|start| judge(&words[start..cut].join(" ")))
    }
}

/// The rows of an embedded TSV (the shared reader: `#` comments and blank lines skipped, a
/// header first), each with at least `min_fields` tab-separated fields. Errors name `file:line`.
fn rows<'a>(file: &str, text: &'a str, min_fields: usize) -> Result<Vec<(usize, Vec<&'a str>)>, String> {
    let table = TsvTable::parse(text, Some("#")).map_err(|e| format!("{file}:{}: {}", e.line, e.message))?;
    let mut out = Vec::with_capacity(table.rows.len());
    for row in table.rows {
        if row.fields.len() < min_fields || row.field(0).is_empty() {
            let line = row.fields.join("\t");
            return Err(format!(
                "{file}:{}: expected {min_fields} tab-separated fields with a label, got `{line}`",
                row.line
            ));
        }
        out.push((row.line, row.fields));
    }
    Ok(out)
}

/// The number of distinct navigation terms a table can produce.
pub fn terms_reached(tables: &Tables, vocabulary: &str) -> BTreeSet<String> {
    tables
        .table(vocabulary)
        .into_iter()
        .flatten()
        .filter_map(|(_, v)| match v {
            Verdict::Term(t) => Some(t.to_string()),
            Verdict::Dropped => None,
        })
        .collect()
}
