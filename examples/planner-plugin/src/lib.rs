//! An example third-party planner plugin built against the SDK only: `follow-directions` reads
//! the instruction's direction words (`left`, `right`, `straight`/`forward`/`ahead`, `around`)
//! and spends one subgoal on each, in order: it turns to the candidate whose heading is closest
//! to the word's turn and goes as far that way as the loop offers (`Candidate::further`, up to
//! `max_hops`), so the fast navigator walks several hops before the planner is asked again.
//! When no candidate lies within `max_turn_error_deg` of a word's turn, it goes straight on and
//! keeps the word (at most twice; then it takes the closest candidate). When the words run out
//! it goes straight on for `straight_after` more subgoals, then stops.
//!
//! A word right after `your` or `the` (`on your left`, `to the right of`) says where something
//! is, not where to go, and is skipped. Up and down (stairs) are not handled: `walk down the
//! hall` is not a floor change.
#![deny(missing_docs)]

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::heading::wrap_deg;
use vlnbound_plugin_sdk::core::modules::{PlanOutput, PlanUsage};
use vlnbound_plugin_sdk::core::{
    Candidate, Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal,
};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, bad_param, export_planner, parse_params};

/// The plugin's name in manifests, experiment files and errors.
pub const NAME: &str = "follow-directions";

/// Calls a word may be kept for (going straight) before the closest candidate is taken.
const MAX_DEFER: u32 = 2;

/// Parameters of `follow-directions`. The manifest's parameter list is derived from this
/// struct: the doc comments are the manifest's docs, `Default` its defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Graph hops one subgoal may cover, 1 to 8.
    #[serde(default = "default_max_hops")]
    pub max_hops: usize,
    /// Largest heading error accepted for a word's turn, degrees; otherwise go straight and keep the word.
    #[serde(default = "default_max_turn_error_deg")]
    pub max_turn_error_deg: f64,
    /// Subgoals straight on after the last word, then stop.
    #[serde(default = "default_straight_after")]
    pub straight_after: u32,
    /// Prefer candidates not visited yet.
    #[serde(default = "default_true")]
    pub prefer_unvisited: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            max_hops: default_max_hops(),
            max_turn_error_deg: default_max_turn_error_deg(),
            straight_after: default_straight_after(),
            prefer_unvisited: default_true(),
        }
    }
}

fn default_max_hops() -> usize {
    3
}
fn default_max_turn_error_deg() -> f64 {
    60.0
}
fn default_straight_after() -> u32 {
    1
}
fn default_true() -> bool {
    true
}

impl Params {
    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(1..=8).contains(&self.max_hops) {
            return Err(bad_param(NAME, "max_hops", format!("must be in [1, 8], got {}", self.max_hops)));
        }
        if !(self.max_turn_error_deg.is_finite() && self.max_turn_error_deg > 0.0 && self.max_turn_error_deg <= 180.0) {
            return Err(bad_param(
                NAME,
                "max_turn_error_deg",
                format!("must be in (0, 180], got {}", self.max_turn_error_deg),
            ));
        }
        Ok(())
    }
}

/// A direction word of the instruction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Turn left (-90 degrees).
    Left,
    /// Turn right (+90 degrees).
    Right,
    /// Straight on.
    Straight,
    /// Turn around (180 degrees).
    Around,
}

impl Direction {
    /// The turn it asks for, degrees, clockwise positive (Matterport headings).
    pub fn turn_deg(self) -> f64 {
        match self {
            Direction::Left => -90.0,
            Direction::Right => 90.0,
            Direction::Straight => 0.0,
            Direction::Around => 180.0,
        }
    }
}

/// The direction words of `instruction`, in order (see the crate docs for what is skipped).
pub fn directions(instruction: &str) -> Vec<Direction> {
    let lower = instruction.to_lowercase();
    let words: Vec<&str> = lower.split(|c: char| !c.is_ascii_alphabetic()).filter(|w| !w.is_empty()).collect();
    let mut out = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let d = match *w {
            "left" => Direction::Left,
            "right" => Direction::Right,
            "straight" | "forward" | "ahead" => Direction::Straight,
            "around" => Direction::Around,
            _ => continue,
        };
        if i > 0 && matches!(words[i - 1], "your" | "the") {
            continue;
        }
        out.push(d);
    }
    out
}

/// Signed turn from `from_rad` to `to_rad`, degrees in `(-180, 180]`.
fn turn_deg(from_rad: f64, to_rad: f64) -> f64 {
    wrap_deg((to_rad - from_rad).to_degrees())
}

/// The `follow-directions` planner.
#[derive(Debug, Clone)]
pub struct FollowDirections {
    params: Params,
    words: Vec<Direction>,
    next: usize,
    deferred: u32,
    straight_left: u32,
    started: bool,
}

impl FollowDirections {
    /// A planner with checked parameters.
    pub fn new(params: Params) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self { params, words: Vec::new(), next: 0, deferred: 0, straight_left: 0, started: false })
    }

    /// The candidate to take for `dir`: within `max_error_deg` of its turn, unvisited first
    /// (when preferred), then the smallest error, then the lowest index.
    fn pick<'a>(&self, input: &'a PlannerInput, dir: Direction, max_error_deg: f64) -> Option<&'a Candidate> {
        let visited = |c: &Candidate| self.params.prefer_unvisited && input.visited.iter().any(|v| v == &c.viewpoint);
        input
            .candidates
            .iter()
            .map(|c| (c, turn_deg(input.heading_rad, c.heading_rad) - dir.turn_deg()))
            .map(|(c, e)| (c, turn_deg(0.0, e.to_radians()).abs()))
            .filter(|(_, e)| *e <= max_error_deg)
            .min_by(|(a, ea), (b, eb)| {
                (visited(a), *ea).partial_cmp(&(visited(b), *eb)).unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|(c, _)| c)
    }

    fn go(&self, c: &Candidate) -> Decision {
        let further = &c.further[..c.further.len().min(self.params.max_hops - 1)];
        let target = further.last().unwrap_or(&c.viewpoint).clone();
        Decision::Go(Subgoal {
            skill: Skill::MoveTo,
            target_label: None,
            target_viewpoint: Some(target),
            stop_after: false,
        })
    }
}

impl PluginInfo for FollowDirections {
    fn manifest() -> Manifest {
        Manifest::new(
            NAME,
            env!("CARGO_PKG_VERSION"),
            "Follows the instruction's direction words, one multi-hop move per word.",
        )
        .params_from::<Params>()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(parse_params(NAME, params)?)
    }
}

impl Planner for FollowDirections {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.words = directions(&ctx.instruction);
        self.next = 0;
        self.deferred = 0;
        self.straight_left = self.params.straight_after;
        self.started = true;
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        if !self.started {
            return Err(ModuleError::failed(format!("plugin `{NAME}`: plan before reset")));
        }
        let tolerance = self.params.max_turn_error_deg;
        let decision = match self.words.get(self.next).copied() {
            Some(word) => {
                let forced = (self.deferred >= MAX_DEFER).then(|| self.pick(input, word, 180.0)).flatten();
                match self.pick(input, word, tolerance).or(forced) {
                    Some(c) => {
                        self.next += 1;
                        self.deferred = 0;
                        self.go(c)
                    }
                    // Nothing that way yet: straight on (or the closest), the word kept.
                    None => {
                        self.deferred += 1;
                        let c =
                            self.pick(input, Direction::Straight, tolerance).or_else(|| self.pick(input, word, 180.0));
                        c.map_or(Decision::Stop, |c| self.go(c))
                    }
                }
            }
            None if self.straight_left > 0 => {
                self.straight_left -= 1;
                self.pick(input, Direction::Straight, tolerance).map_or(Decision::Stop, |c| self.go(c))
            }
            None => Decision::Stop,
        };
        Ok(PlanOutput { decision, usage: PlanUsage::default() })
    }
}

export_planner!(FollowDirections);

#[cfg(test)]
mod tests;
