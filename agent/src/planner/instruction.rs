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
//! - **turn**: `left`, `right`, `around` (also `180`, `u turn`), `straight`/`forward`/`ahead`;
//!   explicit when `turn`/`take`/`make`/`veer`/`bear` or `go`/`walk` + direction (not
//!   "on your left", which only says where a landmark is);
//! - **vertical**: `up`/`upstairs`/`climb`/`ascend` or `down`/`downstairs`/`descend` with a stairs
//!   word (`down the hall` is not vertical);
//! - **landmarks**: the runs of content words (everything not in the function-word list), with
//!   all their sub-phrases of up to three words, singular.

use serde::{Deserialize, Serialize};
use vlnbound_core::text::{singular, tokens};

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
}

/// An instruction parsed into clauses, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParsedInstruction {
    /// The clauses.
    pub clauses: Vec<Clause>,
}

const MOTION_VERBS: &[&str] = &[
    "walk", "go", "head", "continue", "proceed", "move", "turn", "take", "make", "exit", "leave", "enter", "pass", "stop",
    "wait", "stand", "climb", "descend", "ascend", "veer", "bear", "step", "follow", "keep", "cross", "travel", "reach",
    "approach", "stay", "halt", "face", "finish", "get", "come", "go", "walking", "going", "turning", "exiting", "entering",
    "passing", "stopping", "waiting", "standing", "climbing", "descending", "heading", "continuing", "proceeding",
    "moving", "veering", "taking", "making", "leaving", "crossing", "ascending", "follow", "circle", "navigate", "use",
    "hang", "bank",
];

const FUNCTION_WORDS: &[&str] = &[
    "the", "a", "an", "this", "that", "these", "those", "to", "of", "in", "into", "on", "onto", "at", "by", "for", "from",
    "with", "without", "through", "thru", "past", "toward", "towards", "up", "down", "out", "over", "under", "until",
    "till", "then", "and", "or", "but", "so", "as", "if", "once", "when", "while", "where", "which", "who", "whom", "you",
    "your", "yourself", "it", "its", "is", "are", "be", "being", "been", "am", "was", "were", "will", "ll", "s", "re",
    "there", "here", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "first", "second",
    "third", "fourth", "fifth", "last", "next", "other", "another", "again", "just", "now", "all", "way", "very", "back",
    "side", "front", "middle", "end", "left", "right", "straight", "forward", "forwards", "ahead", "around", "slight",
    "slightly", "sharp", "hard", "immediate", "immediately", "directly", "near", "nearest", "beside", "between",
    "behind", "inside", "outside", "across", "along", "within", "against", "beyond", "before", "after", "upon", "via",
    "few", "feet", "foot", "meter", "meters", "metre", "degree", "degrees", "until", "reach", "have", "has", "can",
    "should", "would", "see", "look", "looking", "towards", "almost", "about", "also", "around", "far", "close", "closest",
    "opposite", "each", "both", "every", "any", "some", "more", "most", "not", "no", "do", "don", "t", "til", "upstairs",
    "downstairs", "onward", "further", "farther", "them", "they", "their", "it", "itself", "whole", "entire", "set",
    "toward", "just", "enough", "what", "how", "like", "than", "too", "until", "short", "quick", "quickly", "little",
    "bit", "point", "spot", "area", "space", "location", "place", "leading", "leads", "lead", "located", "facing",
    "marked", "using", "take", "make", "reached",
];

const STOP_WORDS: &[&str] = &["stop", "wait", "stand", "halt", "stay", "finish", "stopping", "waiting", "standing"];
const THROUGH_WORDS: &[&str] = &["through", "enter", "exit", "into", "out", "leave", "inside", "entering", "exiting", "leaving", "thru"];
const PAST_WORDS: &[&str] = &["past", "pass", "passing", "passed"];
const APPROACH_WORDS: &[&str] = &["to", "towards", "toward", "reach", "at", "near", "by", "beside", "front", "next", "approach"];
const STAIRS_WORDS: &[&str] = &["stairs", "stair", "staircase", "stairway", "stairwell", "steps", "step", "flight", "staircases"];
const TURN_VERBS: &[&str] = &["turn", "take", "make", "veer", "bear", "go", "walk", "head", "turning", "taking", "making", "veering", "hang", "bank", "move"];

/// Door-like words: the landmarks the Through skill traverses.
pub const DOOR_WORDS: &[&str] = &[
    "door", "doorway", "doorframe", "archway", "arch", "entrance", "entryway", "opening", "gate", "threshold",
];

fn is_in(list: &[&str], w: &str) -> bool {
    list.contains(&w)
}

/// Parses an instruction into its clause chain. Never fails; an empty text gives no clauses.
pub fn parse(instruction: &str) -> ParsedInstruction {
    let mut clauses = Vec::new();
    let lowered = instruction.to_lowercase();
    for sentence in lowered.split(['.', '!', '?', ';', '\n']) {
        for part in sentence.split([',', ':', '(', ')']) {
            let words = tokens(part);
            for fragment in split_connectives(&words) {
                if fragment.is_empty() {
                    continue;
                }
                let has_verb = fragment.iter().any(|w| is_in(MOTION_VERBS, w));
                match clauses.last_mut() {
                    Some(prev) if !has_verb => merge_into(prev, &fragment),
                    _ => clauses.push(classify(&fragment)),
                }
            }
        }
    }
    ParsedInstruction { clauses }
}

/// Splits at `then`, `once`, `when`, `until`, `after`, `before`, `where`, and at `and` when a
/// motion verb follows.
fn split_connectives(words: &[String]) -> Vec<Vec<String>> {
    const ALWAYS: &[&str] = &["then", "once", "when", "until", "after", "before", "where", "till", "til"];
    let mut out = vec![Vec::new()];
    for (i, w) in words.iter().enumerate() {
        let next_is_verb = words.get(i + 1).is_some_and(|n| is_in(MOTION_VERBS, n) || n == "then");
        let split = is_in(ALWAYS, w) || (w == "and" && next_is_verb);
        if split {
            if out.last().is_some_and(|f| !f.is_empty()) {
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
            f.push(w.clone());
        }
    }
    out
}

fn classify(words: &[String]) -> Clause {
    let mut clause = Clause {
        text: String::new(),
        action: Action::Go,
        turn: None,
        turn_explicit: false,
        vertical: None,
        stop: false,
        landmarks: Vec::new(),
    };
    merge_into(&mut clause, words);
    clause
}

/// Adds `words` to `clause` and re-derives its fields from the whole text.
fn merge_into(clause: &mut Clause, words: &[String]) {
    if !clause.text.is_empty() {
        clause.text.push(' ');
    }
    clause.text.push_str(&words.join(" "));
    let all: Vec<&str> = clause.text.split(' ').filter(|w| !w.is_empty()).collect();
    let singulars: Vec<String> = all.iter().map(|w| singular(w)).collect();
    let has = |list: &[&str]| all.iter().any(|w| is_in(list, w));
    clause.stop = has(STOP_WORDS) || all.windows(2).any(|p| p == ["end", "up"]);
    let door = singulars.iter().any(|w| is_in(DOOR_WORDS, w));
    let stairs = has(STAIRS_WORDS) || has(&["upstairs", "downstairs"]);
    clause.vertical = vertical_of(&all, stairs);
    clause.landmarks = landmarks_of(&all);
    let (turn, explicit) = turn_of(&all);
    clause.turn = turn;
    clause.turn_explicit = explicit;
    clause.action = if door && has(THROUGH_WORDS) {
        Action::Through
    } else if has(PAST_WORDS) && !clause.landmarks.is_empty() {
        Action::Past
    } else if has(APPROACH_WORDS) && !clause.landmarks.is_empty() {
        Action::Approach
    } else {
        Action::Go
    };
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

fn turn_of(words: &[&str]) -> (Option<Turn>, bool) {
    for (i, w) in words.iter().enumerate() {
        let turn = match *w {
            "left" => Turn::Left,
            "right" => Turn::Right,
            "around" | "180" => Turn::Around,
            "u" if words.get(i + 1) == Some(&"turn") => Turn::Around,
            "straight" | "forward" | "forwards" | "ahead" => Turn::Straight,
            _ => continue,
        };
        // "around the corner/table" is not a turn about; "right" as in "right in front of" neither.
        if turn == Turn::Around && words.get(i + 1).is_some_and(|n| *n == "the" || *n == "a") {
            continue;
        }
        if turn == Turn::Right && words.get(i + 1).is_some_and(|n| matches!(*n, "in" | "at" | "before" | "after" | "next" | "by" | "outside" | "inside" | "there" | "here" | "past" | "through" | "into")) {
            continue;
        }
        let before = &words[..i];
        let on_your = before.last().is_some_and(|p| matches!(*p, "your" | "the" | "its"));
        let explicit = !on_your && before.iter().rev().take(4).any(|p| is_in(TURN_VERBS, p) || is_in(MOTION_VERBS, p));
        return (Some(turn), explicit || turn == Turn::Around);
    }
    (None, false)
}

/// Runs of content words and their sub-phrases of up to three words, singular, longest first.
fn landmarks_of(words: &[&str]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut run: Vec<String> = Vec::new();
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
    for w in words {
        let content = !is_in(FUNCTION_WORDS, w) && !is_in(MOTION_VERBS, w) && !is_in(STOP_WORDS, w) && !w.chars().all(|c| c.is_ascii_digit());
        if content {
            run.push(singular(w));
        } else {
            flush(&mut run, &mut out);
        }
    }
    flush(&mut run, &mut out);
    out
}

#[cfg(test)]
#[path = "instruction/tests.rs"]
mod tests;
