//! Parsing R2R-style instructions into an ordered chain of clauses (action, direction,
//! landmarks), e.g. "Walk past the couch and turn left. Stop at the top of the stairs." ->
//! `[Past {couch}] [Go, left] [Stop, up? {top, stairs}]`.
//!
//! The grammar, read off R2R train instructions: sentences end at `.`, `!`, `?` or `;`; clauses
//! are separated by `,` and by the connectives `then`, `and then`, `once`, `when`, `until`,
//! `after`, `before`, `where`; `and` separates clauses only when a motion verb follows (so
//! "the table and chairs" stays one clause). A clause without a verb joins the one before it.
//! Within a clause:
//! - **stop**: `stop`, `wait`, `stand`, `halt`, `stay`, `end` (as a verb), `finish`;
//! - **through**: `through`, `enter`, `exit`, `into`, `out`, `leave` together with a door-like
//!   word (door, doorway, archway, ...);
//! - **past**: `past`, `pass`, `passing`, `passed`;
//! - **approach**: `to`, `towards`, `toward`, `reach`, `at`, `near`, `next to`, `by`, `beside`,
//!   `in front of` followed by a landmark;
//! - **turn**: `left`, `right`, `around` (also `180`, `u turn`, `turn back`), `straight`/`forward`/`ahead`;
//!   explicit when `turn`/`take`/`make`/`veer`/`bear` or `go`/`walk` + direction (not
//!   "on your left", which only says where a landmark is);
//! - **vertical**: `up`/`upstairs`/`climb`/`ascend` or `down`/`downstairs`/`descend` with a stairs
//!   word (`down the hall` is not vertical);
//! - **landmarks**: the runs of content words (everything not in the function-word list), with
//!   all their sub-phrases of up to three words, singular; a run that directly follows `exit`,
//!   `leave` or `out of` names what the agent leaves (`away`), not where it goes.

use std::sync::LazyLock;

use serde::{Deserialize, Serialize};
use vlnbound_core::text::{singular, tokens};

use vlnbound_core::hash::FnvMap;

/// A direction relative to the agent's heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Turn {
    /// -90 degrees.
    Left,
    /// +90 degrees.
    Right,
    /// 180 degrees.
    Around,
    /// Keep the heading.
    Straight,
}

/// Up or down (stairs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Vertical {
    /// Go up.
    Up,
    /// Go down.
    Down,
}

/// What a clause asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Walk (possibly turning, possibly towards a landmark).
    Go,
    /// Pass through a door-like landmark.
    Through,
    /// Walk past a landmark.
    Past,
    /// Walk to a landmark.
    Approach,
}

/// One clause of an instruction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clause {
    /// The clause's words, lower case, as written.
    pub text: String,
    /// The action.
    pub action: Action,
    /// Direction word, if any.
    pub turn: Option<Turn>,
    /// Whether the direction is a turn of the agent ("turn left") rather than where a landmark
    /// lies ("on your left").
    pub turn_explicit: bool,
    /// Up or down stairs.
    pub vertical: Option<Vertical>,
    /// Whether the clause tells the agent to stop.
    pub stop: bool,
    /// Landmark phrases (singular, 1-3 words), longest first within each run of content words.
    pub landmarks: Vec<String>,
    /// Landmarks the clause leaves behind ("exit the bedroom": `bedroom`).
    pub away: Vec<String>,
}

/// An instruction parsed into clauses, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParsedInstruction {
    /// The clauses.
    pub clauses: Vec<Clause>,
}

const MOTION_VERBS: &[&str] = &[
    "walk",
    "go",
    "head",
    "continue",
    "proceed",
    "move",
    "turn",
    "take",
    "make",
    "exit",
    "leave",
    "enter",
    "pass",
    "stop",
    "wait",
    "stand",
    "climb",
    "descend",
    "ascend",
    "veer",
    "bear",
    "step",
    "follow",
    "keep",
    "cross",
    "travel",
    "reach",
    "approach",
    "stay",
    "halt",
    "face",
    "finish",
    "get",
    "come",
    "walking",
    "going",
    "turning",
    "exiting",
    "entering",
    "passing",
    "stopping",
    "waiting",
    "standing",
    "climbing",
    "descending",
    "heading",
    "continuing",
    "proceeding",
    "moving",
    "veering",
    "taking",
    "making",
    "leaving",
    "crossing",
    "ascending",
    "circle",
    "navigate",
    "use",
    "hang",
    "bank",
];

const FUNCTION_WORDS: &[&str] = &[
    "the",
    "a",
    "an",
    "this",
    "that",
    "these",
    "those",
    "to",
    "of",
    "in",
    "into",
    "on",
    "onto",
    "at",
    "by",
    "for",
    "from",
    "with",
    "without",
    "through",
    "thru",
    "past",
    "toward",
    "towards",
    "up",
    "down",
    "out",
    "over",
    "under",
    "until",
    "till",
    "then",
    "and",
    "or",
    "but",
    "so",
    "as",
    "if",
    "once",
    "when",
    "while",
    "where",
    "which",
    "who",
    "whom",
    "you",
    "your",
    "yourself",
    "it",
    "its",
    "is",
    "are",
    "be",
    "being",
    "been",
    "am",
    "was",
    "were",
    "will",
    "ll",
    "s",
    "re",
    "there",
    "here",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "first",
    "second",
    "third",
    "fourth",
    "fifth",
    "last",
    "next",
    "other",
    "another",
    "again",
    "just",
    "now",
    "all",
    "way",
    "very",
    "back",
    "side",
    "front",
    "middle",
    "end",
    "left",
    "right",
    "straight",
    "forward",
    "forwards",
    "ahead",
    "around",
    "slight",
    "slightly",
    "sharp",
    "hard",
    "immediate",
    "immediately",
    "directly",
    "near",
    "nearest",
    "beside",
    "between",
    "behind",
    "inside",
    "outside",
    "across",
    "along",
    "within",
    "against",
    "beyond",
    "before",
    "after",
    "upon",
    "via",
    "few",
    "feet",
    "foot",
    "meter",
    "meters",
    "metre",
    "degree",
    "degrees",
    "have",
    "has",
    "can",
    "should",
    "would",
    "see",
    "look",
    "looking",
    "almost",
    "about",
    "also",
    "far",
    "close",
    "closest",
    "opposite",
    "each",
    "both",
    "every",
    "any",
    "some",
    "more",
    "most",
    "not",
    "no",
    "do",
    "don",
    "t",
    "til",
    "upstairs",
    "downstairs",
    "onward",
    "further",
    "farther",
    "them",
    "they",
    "their",
    "itself",
    "whole",
    "entire",
    "set",
    "enough",
    "what",
    "how",
    "like",
    "than",
    "too",
    "short",
    "quick",
    "quickly",
    "little",
    "bit",
    "point",
    "spot",
    "area",
    "space",
    "location",
    "place",
    "leading",
    "leads",
    "lead",
    "located",
    "facing",
    "marked",
    "using",
    "reached",
];

const STOP_WORDS: &[&str] = &["stop", "wait", "stand", "halt", "stay", "finish", "stopping", "waiting", "standing"];
const THROUGH_WORDS: &[&str] =
    &["through", "enter", "exit", "into", "out", "leave", "inside", "entering", "exiting", "leaving", "thru"];
const PAST_WORDS: &[&str] = &["past", "pass", "passing", "passed"];
const APPROACH_WORDS: &[&str] =
    &["to", "towards", "toward", "reach", "at", "near", "by", "beside", "front", "next", "approach"];
const STAIRS_WORDS: &[&str] = &[
    "stairs",
    "stair",
    "staircase",
    "stairway",
    "stairwell",
    "steps",
    "step",
    "flight",
    "staircases",
    "upstairs",
    "downstairs",
];
const TURN_VERBS: &[&str] = &[
    "turn", "take", "make", "veer", "bear", "go", "walk", "head", "turning", "taking", "making", "veering", "hang",
    "bank", "move",
];
const CONNECTIVES: &[&str] = &["then", "once", "when", "until", "after", "before", "where", "till", "til"];

/// Door-like words: the landmarks the Through skill traverses.
pub const DOOR_WORDS: &[&str] =
    &["door", "doorway", "doorframe", "archway", "arch", "entrance", "entryway", "opening", "gate", "threshold"];
const DOOR_PLURALS: &[&str] =
    &["doors", "doorways", "doorframes", "archways", "arches", "entrances", "entryways", "openings", "gates"];

const VERB: u16 = 1;
const FUNCTION: u16 = 1 << 1;
const STOP: u16 = 1 << 2;
const THROUGH: u16 = 1 << 3;
const PAST: u16 = 1 << 4;
const APPROACH: u16 = 1 << 5;
const STAIRS: u16 = 1 << 6;
const TURN_VERB: u16 = 1 << 7;
const CONNECTIVE: u16 = 1 << 8;
const DOOR: u16 = 1 << 9;

/// Every listed word with the OR of the classes it belongs to (built once).
static WORD_CLASSES: LazyLock<FnvMap<&'static str, u16>> = LazyLock::new(|| {
    let mut m: FnvMap<&'static str, u16> = FnvMap::default();
    for (list, flag) in [
        (MOTION_VERBS, VERB),
        (FUNCTION_WORDS, FUNCTION),
        (STOP_WORDS, STOP),
        (THROUGH_WORDS, THROUGH),
        (PAST_WORDS, PAST),
        (APPROACH_WORDS, APPROACH),
        (STAIRS_WORDS, STAIRS),
        (TURN_VERBS, TURN_VERB),
        (CONNECTIVES, CONNECTIVE),
        (DOOR_WORDS, DOOR),
        (DOOR_PLURALS, DOOR),
    ] {
        for w in list {
            *m.entry(w).or_insert(0) |= flag;
        }
    }
    m
});

fn class_of(w: &str) -> u16 {
    WORD_CLASSES.get(w).copied().unwrap_or(0)
}

/// Parses an instruction into its clause chain. Never fails; an empty text gives no clauses.
pub fn parse(instruction: &str) -> ParsedInstruction {
    let mut groups: Vec<Vec<String>> = Vec::new();
    let lowered = instruction.to_lowercase();
    for sentence in lowered.split(['.', '!', '?', ';', '\n']) {
        for part in sentence.split([',', ':', '(', ')']) {
            let words = tokens(part);
            for fragment in split_connectives(words) {
                if fragment.is_empty() {
                    continue;
                }
                let has_verb = fragment.iter().any(|w| class_of(w) & VERB != 0);
                match groups.last_mut() {
                    Some(prev) if !has_verb => prev.extend(fragment),
                    _ => groups.push(fragment),
                }
            }
        }
    }
    ParsedInstruction { clauses: groups.iter().map(|g| classify(g)).collect() }
}

/// Splits at `then`, `once`, `when`, `until`, `after`, `before`, `where`, and at `and` when a
/// motion verb follows.
fn split_connectives(words: Vec<String>) -> Vec<Vec<String>> {
    let classes: Vec<u16> = words.iter().map(|w| class_of(w)).collect();
    let mut out = vec![Vec::new()];
    for (i, w) in words.into_iter().enumerate() {
        let next_is_verb = classes.get(i + 1).is_some_and(|&c| c & VERB != 0 || c & CONNECTIVE != 0);
        let split = classes[i] & CONNECTIVE != 0 || (w == "and" && next_is_verb);
        if split {
            if out.last().is_some_and(|f: &Vec<String>| !f.is_empty()) {
                out.push(Vec::new());
            }
            // "until you reach X": the connective's own meaning lives on in the next clause's words.
            if (w == "until" || w == "till" || w == "til")
                && let Some(f) = out.last_mut()
            {
                f.push("to".to_string());
            }
            continue;
        }
        if let Some(f) = out.last_mut() {
            f.push(w);
        }
    }
    out
}

/// Derives a clause's fields from its words.
fn classify(words: &[String]) -> Clause {
    let all: Vec<&str> = words.iter().map(String::as_str).collect();
    let classes: Vec<u16> = all.iter().map(|w| class_of(w)).collect();
    let has = |flag: u16| classes.iter().any(|c| c & flag != 0);
    let (landmarks, away) = landmarks_of(&all, &classes);
    let (turn, turn_explicit) = turn_of(&all, &classes);
    let action = if has(DOOR) && has(THROUGH) {
        Action::Through
    } else if has(PAST) && !landmarks.is_empty() {
        Action::Past
    } else if has(APPROACH) && !landmarks.is_empty() {
        Action::Approach
    } else {
        Action::Go
    };
    Clause {
        text: all.join(" "),
        action,
        turn,
        turn_explicit,
        vertical: vertical_of(&all, has(STAIRS)),
        stop: has(STOP) || all.windows(2).any(|p| p == ["end", "up"]),
        landmarks,
        away,
    }
}

fn vertical_of(words: &[&str], stairs: bool) -> Option<Vertical> {
    for w in words {
        match *w {
            "upstairs" | "climb" | "climbing" | "ascend" | "ascending" => return Some(Vertical::Up),
            "downstairs" | "descend" | "descending" => return Some(Vertical::Down),
            "up" if stairs => return Some(Vertical::Up),
            "down" if stairs => return Some(Vertical::Down),
            _ => {}
        }
    }
    None
}

fn turn_of(words: &[&str], classes: &[u16]) -> (Option<Turn>, bool) {
    for (i, w) in words.iter().enumerate() {
        let turn = match *w {
            "left" => Turn::Left,
            "right" => Turn::Right,
            "around" | "180" => Turn::Around,
            "u" if words.get(i + 1) == Some(&"turn") => Turn::Around,
            // "turn back", "turn yourself back" (not "go back to the ..." nor "back door").
            "back"
                if i > 0
                    && (words[i - 1] == "turn" || (i > 1 && words[i - 2] == "turn" && words[i - 1] == "yourself")) =>
            {
                Turn::Around
            }
            "straight" | "forward" | "forwards" | "ahead" => Turn::Straight,
            _ => continue,
        };
        // "around the corner/table" is not a turn about; "right" as in "right in front of" neither.
        if turn == Turn::Around && words.get(i + 1).is_some_and(|n| *n == "the" || *n == "a") {
            continue;
        }
        if turn == Turn::Right
            && words.get(i + 1).is_some_and(|n| {
                matches!(
                    *n,
                    "in" | "at"
                        | "before"
                        | "after"
                        | "next"
                        | "by"
                        | "outside"
                        | "inside"
                        | "there"
                        | "here"
                        | "past"
                        | "through"
                        | "into"
                )
            })
        {
            continue;
        }
        let on_your = i > 0 && matches!(words[i - 1], "your" | "the" | "its");
        let explicit = !on_your && classes[i.saturating_sub(4)..i].iter().any(|c| c & (TURN_VERB | VERB) != 0);
        return (Some(turn), explicit || turn == Turn::Around);
    }
    (None, false)
}

/// Runs of content words and their sub-phrases of up to three words, singular, longest first:
/// `(towards, away)`, where `away` holds the runs that directly follow a leaving word.
fn landmarks_of(words: &[&str], classes: &[u16]) -> (Vec<String>, Vec<String>) {
    let mut out: Vec<String> = Vec::new();
    let mut away: Vec<String> = Vec::new();
    let mut run: Vec<String> = Vec::new();
    // Whether the run being collected follows `exit`/`leave`/`out (of)` with only function
    // words in between ("exit the bedroom", "out of the kitchen").
    let mut leaving = false;
    let flush = |run: &mut Vec<String>, out: &mut Vec<String>| {
        for len in (1..=run.len().min(3)).rev() {
            for w in run.windows(len) {
                let phrase = w.join(" ");
                if !out.contains(&phrase) {
                    out.push(phrase);
                }
            }
        }
        run.clear();
    };
    for (w, c) in words.iter().zip(classes) {
        let content = c & (FUNCTION | VERB | STOP) == 0 && !w.chars().all(|ch| ch.is_ascii_digit());
        if content {
            run.push(singular(w));
            continue;
        }
        if !run.is_empty() {
            flush(&mut run, if leaving { &mut away } else { &mut out });
            leaving = false;
        }
        if matches!(*w, "exit" | "exiting" | "leave" | "leaving" | "out") {
            leaving = true;
        } else if c & FUNCTION == 0 {
            leaving = false;
        }
    }
    flush(&mut run, if leaving { &mut away } else { &mut out });
    (out, away)
}

#[cfg(test)]
#[path = "instruction/tests.rs"]
mod tests;
