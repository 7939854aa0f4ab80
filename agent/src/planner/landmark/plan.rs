//! An instruction prepared for the landmark planner: clauses with their landmarks mapped to the
//! navigation vocabulary and interned, and a share of the expected moves per clause.

use std::sync::Arc;

use vlnbound_core::VocabularyMapper;

use super::super::instruction::{Clause, parse};
use super::super::label_ids::LabelIds;
use super::super::lexicon::room_cues;
use vlnbound_core::hash::FnvMap;

/// The vocabulary instruction words are mapped from.
pub const INSTRUCTION_VOCABULARY: &str = "instruction";

/// Mapped landmark terms of a clause and their ids.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TermSet {
    /// Mapped landmark phrases and room cues (navigation vocabulary).
    pub terms: Vec<String>,
    /// Label ids of `terms`.
    pub term_ids: Vec<u32>,
    /// Label ids of the canonical head words of `terms`.
    pub head_ids: Vec<u32>,
}

impl TermSet {
    /// Whether an observed (mapped) label, by id, is one of the terms or shares a term's
    /// canonical head word.
    pub fn matches(&self, label: u32, ids: &LabelIds) -> bool {
        self.term_ids.contains(&label) || self.head_ids.contains(&ids.canon(label))
    }

    /// Whether an observed label is a door-like term.
    pub fn matches_door(&self, label: u32, ids: &LabelIds) -> bool {
        let door = ids.door();
        ids.canon(label) == door && self.head_ids.contains(&door)
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The same terms with ids from `labels` (ids are per interner; only membership is used,
    /// so a rebound set behaves exactly like one built with `labels`).
    pub fn rebind(&self, labels: &mut LabelIds) -> TermSet {
        let mut set =
            TermSet { terms: self.terms.clone(), term_ids: Vec::with_capacity(self.terms.len()), head_ids: Vec::new() };
        for term in &self.terms {
            let id = labels.id(term);
            let head = labels.canon(id);
            set.term_ids.push(id);
            if !set.head_ids.contains(&head) {
                set.head_ids.push(head);
            }
        }
        set
    }
}

/// A clause with its landmarks in the navigation vocabulary.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanClause {
    /// The parsed clause.
    pub clause: Clause,
    /// What the clause goes to, past or through.
    pub toward: TermSet,
    /// What the clause leaves behind.
    pub away: TermSet,
    /// Moves this clause may use before the next one begins (0 for a stop clause).
    pub budget: u32,
}

/// An instruction prepared for execution.
#[derive(Debug, Clone, PartialEq)]
pub struct InstructionPlan {
    /// The instruction text it was made from.
    pub instruction: String,
    /// The clauses in order.
    pub clauses: Vec<PlanClause>,
    /// Whether any clause goes up or down stairs.
    pub uses_stairs: bool,
    /// The last stop clause, if it names a landmark: where the episode should end.
    pub goal_clause: Option<usize>,
}

impl InstructionPlan {
    /// The same plan with label ids from `labels` (see [`TermSet::rebind`]): how a plan parsed
    /// by one planner is used by another.
    pub fn rebind(&self, labels: &mut LabelIds) -> InstructionPlan {
        InstructionPlan {
            instruction: self.instruction.clone(),
            clauses: self
                .clauses
                .iter()
                .map(|c| PlanClause {
                    clause: c.clause.clone(),
                    toward: c.toward.rebind(labels),
                    away: c.away.rebind(labels),
                    budget: c.budget,
                })
                .collect(),
            uses_stairs: self.uses_stairs,
            goal_clause: self.goal_clause,
        }
    }
}

/// The planner's vocabulary: the mapper, its memoised instruction phrases and the interner.
pub struct Vocabulary {
    mapper: Arc<dyn VocabularyMapper>,
    phrases: FnvMap<String, Option<String>>,
    /// Label ids shared by plans and observations.
    pub labels: LabelIds,
}

impl Vocabulary {
    /// A vocabulary mapping instruction phrases with `mapper`.
    pub fn new(mapper: Arc<dyn VocabularyMapper>) -> Self {
        Self { mapper, phrases: FnvMap::default(), labels: LabelIds::new() }
    }

    fn map_phrase(&mut self, phrase: &str) -> Option<String> {
        if let Some(m) = self.phrases.get(phrase) {
            return m.clone();
        }
        let m = self.mapper.map(INSTRUCTION_VOCABULARY, phrase);
        self.phrases.insert(phrase.to_string(), m.clone());
        m
    }

    /// The mapped terms of `phrases`, room words expanded to the objects that signal the room.
    pub fn terms_of(&mut self, phrases: &[String]) -> TermSet {
        let mut set = TermSet::default();
        let push = |set: &mut TermSet, labels: &mut LabelIds, term: String| {
            if set.terms.contains(&term) {
                return;
            }
            let id = labels.id(&term);
            let head = labels.canon(id);
            set.terms.push(term);
            set.term_ids.push(id);
            if !set.head_ids.contains(&head) {
                set.head_ids.push(head);
            }
        };
        for phrase in phrases {
            if let Some(m) = self.map_phrase(phrase) {
                push(&mut set, &mut self.labels, m);
            }
            for cue in room_cues(phrase) {
                if let Some(m) = self.map_phrase(cue) {
                    push(&mut set, &mut self.labels, m);
                }
            }
        }
        set
    }

    /// Parses `instruction` and maps its landmarks.
    pub fn prepare(&mut self, instruction: &str, expected_moves: u32) -> InstructionPlan {
        let mut clauses: Vec<PlanClause> = parse(instruction)
            .clauses
            .into_iter()
            .map(|clause| {
                let toward = self.terms_of(&clause.landmarks);
                let away = self.terms_of(&clause.away);
                PlanClause { clause, toward, away, budget: 0 }
            })
            .collect();
        assign_budgets(&mut clauses, expected_moves);
        let uses_stairs = clauses.iter().any(|c| c.clause.vertical.is_some());
        let goal_clause = clauses.iter().rposition(|c| c.clause.stop).filter(|&k| !clauses[k].toward.is_empty());
        InstructionPlan { instruction: instruction.to_string(), clauses, uses_stairs, goal_clause }
    }
}

/// Spreads `expected` moves over the clauses that move: at least one each, the remainder to the
/// earliest clauses with landmarks. Stop clauses get none (they search by their own rule).
pub fn assign_budgets(clauses: &mut [PlanClause], expected: u32) {
    let moving: Vec<usize> = (0..clauses.len()).filter(|&k| !clauses[k].clause.stop).collect();
    if moving.is_empty() {
        return;
    }
    let n = moving.len() as u32;
    let base = (expected / n).max(1);
    let mut extra = expected.saturating_sub(base * n);
    for &k in &moving {
        clauses[k].budget = base;
    }
    for &k in &moving {
        if extra == 0 {
            break;
        }
        if !clauses[k].toward.is_empty() {
            clauses[k].budget += 1;
            extra -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapper::NormalizingMapper;

    #[test]
    fn budgets_spread_the_expected_moves() {
        let mut v = Vocabulary::new(Arc::new(NormalizingMapper));
        // Three moving clauses (past couch, turn left, walk down hall) and a stop clause:
        // 5 / 3 = 1 each, 2 extra to the first two clauses with landmarks.
        let p = v.prepare("Walk past the couch and turn left. Walk down the hall. Stop at the fridge.", 5);
        let budgets: Vec<u32> = p.clauses.iter().map(|c| c.budget).collect();
        assert_eq!(budgets, [2, 1, 2, 0]);
        assert_eq!(p.goal_clause, Some(3));
        assert!(!p.uses_stairs);
        // A single clause takes all moves.
        let p = v.prepare("Go up the stairs.", 5);
        assert_eq!(p.clauses[0].budget, 5);
        assert!(p.uses_stairs);
        assert_eq!(p.goal_clause, None);
    }

    #[test]
    fn rooms_expand_to_their_objects_and_synonyms_share_heads() {
        let mut v = Vocabulary::new(Arc::new(NormalizingMapper));
        let p = v.prepare("Exit the bedroom and walk into the kitchen. Wait by the couch.", 5);
        let bed = v.labels.id("bed");
        let fridge = v.labels.id("refrigerator");
        let sofa = v.labels.id("sofa");
        assert!(p.clauses[0].away.matches(bed, &v.labels));
        assert!(!p.clauses[0].toward.matches(bed, &v.labels));
        assert!(p.clauses[1].toward.matches(fridge, &v.labels));
        assert!(p.clauses[2].toward.matches(sofa, &v.labels));
        let doorway = v.labels.id("doorway");
        let p = v.prepare("Go through the door.", 5);
        assert!(p.clauses[0].toward.matches_door(doorway, &v.labels));
        assert!(!p.clauses[0].toward.matches_door(sofa, &v.labels));
    }
}
