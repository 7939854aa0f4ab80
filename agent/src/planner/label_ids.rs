//! Interned labels: the landmark planner compares label ids, not strings, on its hot path.

use super::lexicon::{UBIQUITOUS_HEADS, canonical_head, head_of};
use vlnbound_core::hash::FnvMap;

/// Label interner: every distinct label (and canonical head word) gets a small id, and each id
/// knows the id of its canonical head ([`canonical_head`] of its last word) and whether that
/// head is ubiquitous ([`UBIQUITOUS_HEADS`]).
#[derive(Debug, Clone)]
pub struct LabelIds {
    ids: FnvMap<String, u32>,
    canon: Vec<u32>,
    ubiquitous: Vec<bool>,
    door: u32,
}

impl Default for LabelIds {
    fn default() -> Self {
        Self::new()
    }
}

impl LabelIds {
    /// An interner knowing only `"door"`.
    pub fn new() -> Self {
        let mut s = Self { ids: FnvMap::default(), canon: Vec::new(), ubiquitous: Vec::new(), door: 0 };
        s.door = s.id("door");
        s
    }

    /// The id of `label`, interning it on first sight.
    pub fn id(&mut self, label: &str) -> u32 {
        if let Some(&id) = self.ids.get(label) {
            return id;
        }
        let id = self.canon.len() as u32;
        self.ids.insert(label.to_string(), id);
        self.canon.push(id);
        self.ubiquitous.push(UBIQUITOUS_HEADS.contains(&label));
        let head = canonical_head(head_of(label));
        if head != label {
            let h = self.id(head);
            self.canon[id as usize] = h;
            self.ubiquitous[id as usize] = self.ubiquitous[h as usize];
        }
        id
    }

    /// Whether the canonical head of `id` is ubiquitous: seeing it says little about where the
    /// agent is.
    pub fn is_ubiquitous(&self, id: u32) -> bool {
        self.ubiquitous.get(id as usize).copied().unwrap_or(false)
    }

    /// The id of `label` if it was interned.
    pub fn get(&self, label: &str) -> Option<u32> {
        self.ids.get(label).copied()
    }

    /// The canonical head of `id`.
    pub fn canon(&self, id: u32) -> u32 {
        self.canon.get(id as usize).copied().unwrap_or(id)
    }

    /// The id of the canonical door head.
    pub fn door(&self) -> u32 {
        self.door
    }

    /// Number of interned labels.
    pub fn len(&self) -> usize {
        self.canon.len()
    }

    /// Whether nothing is interned (never: `"door"` always is).
    pub fn is_empty(&self) -> bool {
        self.canon.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heads_are_shared_by_synonyms() {
        let mut ids = LabelIds::new();
        let sofa = ids.id("leather sofa");
        let couch = ids.id("couch");
        assert_ne!(sofa, couch);
        assert_eq!(ids.canon(sofa), ids.canon(couch));
        let doorway = ids.id("doorway");
        assert_eq!(ids.canon(doorway), ids.door());
        assert_eq!(ids.id("couch"), couch);
        assert_eq!(ids.get("sofa"), Some(ids.canon(couch)));
        assert_eq!(ids.get("ghost"), None);
        let table = ids.id("table");
        assert_eq!(ids.canon(table), table);
        let painting = ids.id("oil painting");
        assert!(ids.is_ubiquitous(painting));
        assert!(!ids.is_ubiquitous(table));
    }
}
