//! The core vocabulary: the navigation terms ranked by how many R2R train instructions mention
//! them (`data/nav_term_ranking.tsv`, written by `scripts/derive_vocab_tables.py` from the
//! training split; the ranking is data, reproduced by a test). `core_k = K` keeps the first K.
//!
//! The paper ends on the claim that a small core vocabulary of navigation-relevant categories
//! is enough; a detector that only knows the top K terms is what this simulates.

use std::collections::HashSet;
use std::sync::OnceLock;

use vlnbound_plugin_sdk::core::tsv::TsvTable;

/// The ranking, embedded at build time.
const RANKING: &str = include_str!("../data/nav_term_ranking.tsv");

/// The ranked terms, most mentioned first, parsed on first use. An error names the file and
/// line.
pub fn ranking() -> Result<&'static [String], String> {
    static RANKED: OnceLock<Result<Vec<String>, String>> = OnceLock::new();
    RANKED.get_or_init(parse).as_ref().map(Vec::as_slice).map_err(Clone::clone)
}

fn parse() -> Result<Vec<String>, String> {
    let table =
        TsvTable::parse(RANKING, Some("#")).map_err(|e| format!("nav_term_ranking.tsv:{}: {}", e.line, e.message))?;
    let mut terms = Vec::with_capacity(table.rows.len());
    for row in &table.rows {
        let rank: usize = row
            .field(0)
            .parse()
            .map_err(|_| format!("nav_term_ranking.tsv:{}: rank `{}` is not a number", row.line, row.field(0)))?;
        if rank != terms.len() + 1 || row.field(1).is_empty() {
            return Err(format!("nav_term_ranking.tsv:{}: expected rank {} with a term", row.line, terms.len() + 1));
        }
        terms.push(row.field(1).to_string());
    }
    Ok(terms)
}

/// The first `k` terms of the ranking.
pub fn core_terms(k: usize) -> Result<HashSet<&'static str>, String> {
    let ranked = ranking()?;
    if k == 0 || k > ranked.len() {
        return Err(format!("expected 1 to {} (the ranked terms), got {k}", ranked.len()));
    }
    Ok(ranked[..k].iter().map(String::as_str).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tables::Tables;

    #[test]
    fn the_ranking_holds_every_navigation_term_once() {
        let ranked = ranking().unwrap();
        let tables = Tables::embedded().unwrap();
        let mut sorted: Vec<&str> = ranked.iter().map(String::as_str).collect();
        sorted.sort_unstable();
        let mut terms: Vec<&str> = tables.terms().collect();
        terms.sort_unstable();
        assert_eq!(sorted, terms);
        assert_eq!(&ranked[..2], ["door", "stairs"], "the two terms R2R mentions most");
        assert!(core_terms(0).is_err() && core_terms(ranked.len() + 1).is_err());
        assert_eq!(core_terms(5).unwrap().len(), 5);
    }
}
