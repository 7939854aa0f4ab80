"""py-landmark: a landmark-following planner plugin in Python (vlnbound's process protocol).

It reads the instruction at `reset` and, at each call, matches the names the agent observes
(candidates' `objects`, current detections, all in the navigation vocabulary) against the
instruction's words:

- landmarks are the observed names the instruction mentions, ordered by where it mentions
  them; the planner keeps a pointer into the instruction and moves it past a landmark once
  that landmark is observed at the agent's viewpoint (one or two ahead, never further);
- the goal is a landmark mentioned after the last stop word ("stop", "wait"): once it is
  observed here and due, the planner approaches it and stops (`stop_after`);
- otherwise it walks to the neighbour whose objects best match the landmarks still ahead
  (the next one weighs most), and with none in sight it explores along the straightest
  unvisited direction, `hops` viewpoints at a time (`Candidate.further`);
- after `max_moves` moves it stops.

Run it with `python3 planner.py` as a `command` in an experiment (see README.md).
"""

import math
import re
import sys
from pathlib import Path

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed (pip install plugins/sdk-python): use the SDK of the checkout this
    # example lives in, so `python3 planner.py` works in-tree with no setup.
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "plugins" / "sdk-python" / "src"))

from vlnbound_plugin import Param, Planner, go, log, serve, stop

_WORD = re.compile(r"[a-z]+")


def mentions(text: str, name: str) -> list:
    """Character offsets where `name` (or its plural, or its head word: "table" for
    "dining table") occurs in `text` as whole words."""
    words = name.lower().split()
    if not words:
        return []
    phrases = {" ".join(words)}
    if len(words) > 1 and len(words[-1]) >= 4:
        phrases.add(words[-1])
    out = []
    for p in phrases:
        out.extend(m.start() for m in re.finditer(r"\b" + re.escape(p) + r"(?:e?s)?\b", text))
    return sorted(set(out))


def angle_between(a: float, b: float) -> float:
    """Absolute difference of two headings, radians in [0, pi]."""
    d = (a - b) % (2 * math.pi)
    return min(d, 2 * math.pi - d)


class LandmarkPlanner(Planner):
    """Follows the instruction's landmarks through the candidates' objects; approaches the
    goal landmark and stops."""

    name = "py-landmark"
    version = "0.1.0"
    description = "Follows the instruction's landmarks in order through the observed objects, then approaches the goal."
    params = [
        Param("max_moves", "integer", 7, "Moves before the planner stops (at least 1)."),
        Param("min_moves", "integer", 2, "Moves before an observed goal landmark may end the episode."),
        Param("hops", "integer", 2, "Viewpoints to go along a direction (Candidate.further) when no landmark is in sight; 1: neighbours only."),
        Param("lookahead", "integer", 1, "How many landmarks beyond the next one an observation may skip (0: never skip)."),
        Param("stop_words", "list", ["stop", "wait"], "Words that start the instruction's goal clause."),
    ]

    def __init__(self, params):
        super().__init__(params)
        if params["max_moves"] < 1:
            raise self.bad_param("max_moves", "must be at least 1")
        if params["hops"] < 1:
            raise self.bad_param("hops", "must be at least 1")
        if not all(isinstance(w, str) for w in params["stop_words"]):
            raise self.bad_param("stop_words", "must be a list of strings")
        self.reset({"instruction": ""})

    def reset(self, ctx):
        """Keeps the instruction and starts the landmark pointer at its beginning."""
        self.text = " ".join(_WORD.findall(ctx["instruction"].lower()))
        stops = [m.start() for w in self.config["stop_words"] for m in re.finditer(r"\b" + re.escape(w) + r"\b", self.text)]
        # The goal clause starts at the last stop word; without one, the goal is the last landmark.
        self.goal_from = max(stops) if stops else None
        self.progress = 0
        self.failed = set()  # (viewpoint, label) approaches that did not work out
        self.last = None  # the last decision's (viewpoint, label) when it was an approach
        self._cache = {}

    def positions(self, name: str) -> list:
        """Where the instruction mentions `name` (memoised per episode)."""
        if name not in self._cache:
            self._cache[name] = mentions(self.text, name)
        return self._cache[name]

    def ahead(self, names) -> list:
        """The landmarks still ahead among `names`: `(position, name)` sorted by position."""
        out = []
        for n in set(names):
            later = [p for p in self.positions(n) if p >= self.progress]
            if later:
                out.append((later[0], n))
        return sorted(out)

    def is_goal(self, name: str) -> bool:
        """Whether the instruction mentions `name` in its goal clause."""
        pos = self.positions(name)
        if not pos:
            return False
        if self.goal_from is None:
            return pos[-1] == max((p for ps in self._cache.values() for p in ps), default=-1)
        return pos[-1] > self.goal_from

    def plan(self, input):
        """One decision (see the module docs)."""
        here = {d["label"] for d in input["detections"]}
        visited = input["visited"]
        moves = max(0, len(visited) - 1)
        if input["reason"] in ("infeasible", "target_lost") and self.last is not None:
            self.failed.add(self.last)
        self.last = None
        self.advance(here)
        if moves >= self.config["max_moves"]:
            return stop()
        goal = self.due_goal(here, input["viewpoint"])
        if goal is not None and moves >= self.config["min_moves"]:
            self.last = (input["viewpoint"], goal)
            return go("approach", target_label=goal, stop_after=True)
        return self.walk(input, visited)

    def known_ahead(self) -> list:
        """Positions of every landmark observed so far that lie ahead of the pointer."""
        return sorted({p for ps in self._cache.values() for p in ps if p >= self.progress})

    def advance(self, here) -> None:
        """Moves the pointer past a landmark observed here: the next one or, within
        `lookahead`, a later one (goal landmarks are approached, not passed)."""
        seen_here = self.ahead(here)  # first: it memoises the positions of new names
        known = self.known_ahead()
        for pos, name in seen_here:
            if self.is_goal(name):
                continue
            if known.index(pos) <= self.config["lookahead"]:
                self.progress = pos + len(name)
                return

    def due_goal(self, here, viewpoint):
        """A goal landmark observed here whose turn has come: at most `lookahead` other
        landmarks are still ahead of the pointer."""
        goals = [n for n in sorted(here) if self.is_goal(n) and (viewpoint, n) not in self.failed]
        if not goals:
            return None
        pending = [n for _, n in self.ahead(set(self._cache)) if not self.is_goal(n)]
        return goals[0] if len(pending) <= self.config["lookahead"] else None

    def weight(self, name: str, ahead: list) -> float:
        """How much seeing `name` in a direction is worth: the next landmark 1, later ones
        less, a goal landmark a bonus."""
        for rank, (_, n) in enumerate(ahead):
            if n == name:
                return 1.0 / (1 + rank) + (0.5 if self.is_goal(name) else 0.0)
        return 0.0

    def walk(self, input, visited):
        """MoveTo the best-matching neighbour, or explore."""
        cands = input["candidates"]
        if not cands:
            return stop()
        seen = set(visited)
        ahead = self.ahead({o for c in cands for o in c["objects"]})
        best, best_score = None, 0.0
        for c in cands:
            score = sum(self.weight(o, ahead) for o in set(c["objects"]))
            if c["viewpoint"] in seen:
                score *= 0.3
            if score > best_score:
                best, best_score = c, score
        if best is not None:
            return go("move_to", target_viewpoint=best["viewpoint"])
        # Nothing in sight: keep going the straightest unvisited way, several hops at once.
        fresh = [c for c in cands if c["viewpoint"] not in seen] or cands
        c = min(fresh, key=lambda c: (angle_between(c["heading_rad"], input["heading_rad"]), -len(c["objects"])))
        hops = 1 if input["reason"] == "infeasible" else self.config["hops"]
        chain = [v for v in c.get("further", []) if v not in seen][: hops - 1]
        target = chain[-1] if chain else c["viewpoint"]
        log("debug", f"t={input['t']}: no landmark in sight, exploring towards {target}")
        return go("move_to", target_viewpoint=target)


if __name__ == "__main__":
    serve(LandmarkPlanner)
