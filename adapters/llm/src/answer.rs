//! The planner's answer space: the options offered at one call, the constraint that restricts
//! the model to them (JSON schema or GBNF), and the strict parser of its answer.
//!
//! The answer is one JSON object `{"choice": "<option>"}` whose value is exactly one of the
//! option strings: `go <k>` (the `k`-th direction listed), `approach <label>`, `through <label>`,
//! `stop at <label>` (Approach, then stop) or `stop`.

use serde_json::{Value, json};

use crate::config::ConstraintMode;
use crate::wire::OutputConstraint;

/// What an option does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OptionAction {
    /// MoveTo in the direction of a candidate (see [`crate::prompt::move_target`]).
    Move {
        /// The number in the option's text (`go <label>`): its rank in the prompt.
        label: usize,
        /// Index into `PlannerInput::candidates`.
        candidate: usize,
    },
    /// Grounded mode: MoveTo the neighbour (one hop) whose direction shows `object`, an
    /// observed object; written `go <label>` like [`OptionAction::Move`].
    Toward {
        /// The number in the option's text (`go <label>`): its rank in the prompt.
        label: usize,
        /// Index into `PlannerInput::candidates`.
        candidate: usize,
        /// The observed object the move is grounded in (the first one the prompt names).
        object: String,
    },
    /// Approach the object with this label.
    Approach(String),
    /// Go through the object with this label.
    Through(String),
    /// Approach the object, then end the episode.
    StopAt(String),
    /// End the episode here.
    Stop,
    /// `yes` to the stop question ([`crate::prompt::stop_question`]); never a decision itself.
    Yes,
    /// `no` to the stop question.
    No,
}

impl OptionAction {
    /// Whether the option moves the agent without ending the episode (`go`, Approach,
    /// Through), as opposed to the stop options and the answers to the stop question.
    pub fn moves(&self) -> bool {
        matches!(
            self,
            OptionAction::Move { .. }
                | OptionAction::Toward { .. }
                | OptionAction::Approach(_)
                | OptionAction::Through(_)
        )
    }

    /// The option's text, as the model must write it.
    pub fn text(&self) -> String {
        match self {
            OptionAction::Move { label, .. } | OptionAction::Toward { label, .. } => format!("go {label}"),
            OptionAction::Approach(l) => format!("approach {l}"),
            OptionAction::Through(l) => format!("through {l}"),
            OptionAction::StopAt(l) => format!("stop at {l}"),
            OptionAction::Stop => "stop".into(),
            OptionAction::Yes => "yes".into(),
            OptionAction::No => "no".into(),
        }
    }
}

/// The options of one planner call, in prompt order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnswerOptions {
    actions: Vec<OptionAction>,
    texts: Vec<String>,
}

impl AnswerOptions {
    /// Options from actions; duplicates (same text) are dropped, the first kept.
    pub fn new(actions: impl IntoIterator<Item = OptionAction>) -> Self {
        let mut out = Self { actions: Vec::new(), texts: Vec::new() };
        for a in actions {
            let t = a.text();
            if !out.texts.contains(&t) {
                out.texts.push(t);
                out.actions.push(a);
            }
        }
        out
    }

    /// The actions.
    pub fn actions(&self) -> &[OptionAction] {
        &self.actions
    }

    /// The option strings.
    pub fn texts(&self) -> &[String] {
        &self.texts
    }

    /// The JSON schema of an answer: `{"choice": enum[options]}`, nothing else.
    pub fn json_schema(&self) -> Value {
        json!({
            "type": "object",
            "properties": {"choice": {"type": "string", "enum": self.texts}},
            "required": ["choice"],
            "additionalProperties": false,
        })
    }

    /// The GBNF grammar of an answer: exactly `{"choice": "<option>"}`.
    pub fn gbnf(&self) -> String {
        let alts: Vec<String> = self
            .texts
            .iter()
            // The JSON encoding of the option, as a GBNF string literal.
            .map(|t| gbnf_literal(&serde_json::to_string(t).unwrap_or_default()))
            .collect();
        format!("root ::= \"{{\\\"choice\\\": \" choice \"}}\"\nchoice ::= {}\n", alts.join(" | "))
    }

    /// The GBNF grammar of a bare answer: exactly one option's text, nothing around it.
    pub fn gbnf_bare(&self) -> String {
        let alts: Vec<String> = self.texts.iter().map(|t| gbnf_literal(t)).collect();
        format!("root ::= {}\n", alts.join(" | "))
    }

    /// The constraint of a request in `mode`.
    pub fn constraint(&self, mode: ConstraintMode) -> OutputConstraint {
        match mode {
            ConstraintMode::None => OutputConstraint::None,
            ConstraintMode::JsonSchema => {
                OutputConstraint::JsonSchema { name: "decision".into(), schema: self.json_schema() }
            }
            ConstraintMode::Grammar => OutputConstraint::Grammar(self.gbnf()),
        }
    }

    /// The constraint in `mode` for bare answers when `bare` (a JSON schema always asks for
    /// JSON, so `bare` holds only for [`ConstraintMode::Grammar`] and [`ConstraintMode::None`]).
    pub fn constraint_for(&self, mode: ConstraintMode, bare: bool) -> OutputConstraint {
        match (mode, bare) {
            (ConstraintMode::Grammar, true) => OutputConstraint::Grammar(self.gbnf_bare()),
            _ => self.constraint(mode),
        }
    }

    /// Parses a bare answer strictly: the trimmed text is exactly one of the options.
    pub fn parse_bare(&self, content: &str) -> Result<&OptionAction, String> {
        let choice = content.trim();
        self.texts
            .iter()
            .position(|t| t == choice)
            .map(|i| &self.actions[i])
            .ok_or_else(|| format!("`{choice}` is not an offered option"))
    }

    /// Parses an answer strictly: a JSON object with the single key `choice` whose value is
    /// one of the options. `Err` says what is wrong (for the log).
    pub fn parse(&self, content: &str) -> Result<&OptionAction, String> {
        let v: Value = serde_json::from_str(content.trim()).map_err(|e| format!("not JSON ({e})"))?;
        let obj = v.as_object().ok_or("not a JSON object")?;
        if obj.len() != 1 {
            return Err(format!("expected exactly the key `choice`, got {} keys", obj.len()));
        }
        let choice = obj.get("choice").and_then(Value::as_str).ok_or("no string `choice`")?;
        self.texts
            .iter()
            .position(|t| t == choice)
            .map(|i| &self.actions[i])
            .ok_or_else(|| format!("`{choice}` is not an offered option"))
    }
}

fn gbnf_literal(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> AnswerOptions {
        AnswerOptions::new([
            OptionAction::Move { label: 0, candidate: 1 },
            OptionAction::Move { label: 1, candidate: 0 },
            OptionAction::Approach("table".into()),
            OptionAction::Through("door".into()),
            OptionAction::StopAt("table".into()),
            OptionAction::Stop,
            OptionAction::Stop,
        ])
    }

    #[test]
    fn schema_enumerates_exactly_the_options() {
        let o = opts();
        assert_eq!(o.texts(), ["go 0", "go 1", "approach table", "through door", "stop at table", "stop"]);
        let s = o.json_schema();
        assert_eq!(s["properties"]["choice"]["enum"], json!(o.texts()));
        assert_eq!(s["additionalProperties"], json!(false));
    }

    #[test]
    fn strict_parse() {
        let o = opts();
        assert_eq!(o.parse(r#"{"choice": "go 1"}"#), Ok(&OptionAction::Move { label: 1, candidate: 0 }));
        assert_eq!(o.parse(" {\"choice\":\"stop\"}\n"), Ok(&OptionAction::Stop));
        assert!(o.parse(r#"{"choice": "go 7"}"#).unwrap_err().contains("not an offered"));
        assert!(o.parse(r#"{"choice": "stop", "why": "done"}"#).unwrap_err().contains("exactly"));
        assert!(o.parse("```json\n{\"choice\": \"stop\"}\n```").unwrap_err().contains("not JSON"));
        assert!(o.parse(r#"["stop"]"#).unwrap_err().contains("object"));
        assert!(o.parse(r#"{"choice": 3}"#).is_err());
    }

    #[test]
    fn bare_answers_are_the_option_text_only() {
        let o = opts();
        assert_eq!(o.parse_bare(" go 1\n"), Ok(&OptionAction::Move { label: 1, candidate: 0 }));
        assert!(o.parse_bare("{\"choice\": \"go 1\"}").is_err());
        assert!(o.parse_bare("go").is_err());
        assert_eq!(
            o.gbnf_bare(),
            "root ::= \"go 0\" | \"go 1\" | \"approach table\" | \"through door\" | \"stop at table\" | \"stop\"\n"
        );
        assert!(matches!(o.constraint_for(ConstraintMode::JsonSchema, true), OutputConstraint::JsonSchema { .. }));
    }

    #[test]
    fn grammar_lists_json_encoded_options() {
        let o = AnswerOptions::new([OptionAction::Approach("tv \"stand\"".into()), OptionAction::Stop]);
        let g = o.gbnf();
        assert!(g.starts_with("root ::= \"{\\\"choice\\\": \" choice \"}\"\n"), "{g}");
        // "approach tv \"stand\"" JSON-encoded, then escaped for GBNF.
        assert!(g.contains(r#"choice ::= "\"approach tv \\\"stand\\\"\"" | "\"stop\"""#), "{g}");
    }
}
