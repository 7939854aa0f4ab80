//! The fallback vocabulary mapper and the per-worker label cache of the episode loop.

use vlnbound_core::VocabularyMapper;
use vlnbound_core::text::{normalize_label, singular};

use vlnbound_core::hash::FnvMap;

/// A vocabulary mapper that only normalises text: every vocabulary maps onto itself after
/// [`normalize_label`] and a per-word [`singular`] (`"Sliding#Doors"` -> `"sliding door"`).
///
/// It is the fallback when no real mapper is configured; it never drops a label except an
/// empty one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NormalizingMapper;

impl NormalizingMapper {
    /// The normalised singular form of `label` (empty when nothing is left).
    pub fn map_label(&self, label: &str) -> String {
        let norm = normalize_label(label);
        let words: Vec<String> = norm.split(' ').filter(|w| !w.is_empty()).map(singular).collect();
        words.join(" ")
    }
}

impl VocabularyMapper for NormalizingMapper {
    fn map(&self, _vocabulary: &str, label: &str) -> Option<String> {
        let m = self.map_label(label);
        if m.is_empty() { None } else { Some(m) }
    }
}

/// Memoised label mappings, per vocabulary, for one mapper.
///
/// Mapping the same label again is a hash lookup. The cache remembers which mapper filled it
/// (by address) and empties itself when called with another one; call [`LabelCache::clear`]
/// when a mapper is replaced in place.
#[derive(Debug, Default)]
pub struct LabelCache {
    mapper_addr: usize,
    generation: u64,
    by_vocabulary: Vec<(String, FnvMap<String, Option<String>>)>,
}

impl LabelCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets every mapping.
    pub fn clear(&mut self) {
        self.by_vocabulary.clear();
        self.generation += 1;
    }

    /// Incremented on every [`LabelCache::clear`]: data derived from the cached mappings is
    /// stale once the generation has changed.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Empties the cache if `mapper` is not the one that filled it.
    pub fn bind(&mut self, mapper: &dyn VocabularyMapper) {
        let addr = mapper as *const dyn VocabularyMapper as *const () as usize;
        if addr != self.mapper_addr {
            self.clear();
            self.mapper_addr = addr;
        }
    }

    /// Number of cached labels over all vocabularies.
    pub fn len(&self) -> usize {
        self.by_vocabulary.iter().map(|(_, m)| m.len()).sum()
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The mapping of `label` in `vocabulary`, asking `mapper` only the first time.
    pub fn map(&mut self, mapper: &dyn VocabularyMapper, vocabulary: &str, label: &str) -> Option<&str> {
        self.bind(mapper);
        let k = match self.by_vocabulary.iter().position(|(v, _)| v == vocabulary) {
            Some(k) => k,
            None => {
                self.by_vocabulary.push((vocabulary.to_string(), FnvMap::default()));
                self.by_vocabulary.len() - 1
            }
        };
        let table = &mut self.by_vocabulary[k].1;
        if !table.contains_key(label) {
            table.insert(label.to_string(), mapper.map(vocabulary, label));
        }
        table.get(label).and_then(|m| m.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalizing_mapper_singularises_every_word() {
        let m = NormalizingMapper;
        assert_eq!(m.map("matterport-raw", "Sliding#Doors").as_deref(), Some("sliding door"));
        assert_eq!(m.map("instruction", "couches").as_deref(), Some("couch"));
        assert_eq!(m.map("instruction", "stairs").as_deref(), Some("stairs"));
        assert_eq!(m.map("x", " # ").as_deref(), None);
    }

    struct Counting(std::sync::atomic::AtomicUsize);
    impl VocabularyMapper for Counting {
        fn map(&self, vocabulary: &str, label: &str) -> Option<String> {
            self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if label == "drop" { None } else { Some(format!("{vocabulary}:{label}")) }
        }
    }

    #[test]
    fn cache_asks_the_mapper_once_per_label_and_vocabulary() {
        let m = Counting(Default::default());
        let mut c = LabelCache::new();
        assert_eq!(c.map(&m, "a", "chair"), Some("a:chair"));
        assert_eq!(c.map(&m, "a", "chair"), Some("a:chair"));
        assert_eq!(c.map(&m, "b", "chair"), Some("b:chair"));
        assert_eq!(c.map(&m, "a", "drop"), None);
        assert_eq!(c.map(&m, "a", "drop"), None);
        assert_eq!(m.0.load(std::sync::atomic::Ordering::Relaxed), 3);
        assert_eq!(c.len(), 3);
        // Another mapper empties the cache.
        let other = Counting(Default::default());
        assert_eq!(c.map(&other, "a", "chair"), Some("a:chair"));
        assert_eq!(other.0.load(std::sync::atomic::Ordering::Relaxed), 1);
        assert_eq!(c.len(), 1);
    }
}
