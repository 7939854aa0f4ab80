"""Tests of py-landmark: its decisions on crafted planner inputs, and its answers through the
protocol. Pure Python: `python3 -m unittest discover -s examples/python-planner`."""

import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import planner  # noqa: E402  (puts the SDK on the path if it is not installed)
from vlnbound_plugin import BadParameters  # noqa: E402
from vlnbound_plugin.testing import (PluginProcess, candidate, episode_context, nav_detection,  # noqa: E402
                                     planner_input)

INSTRUCTION = "Walk past the picture and turn right. Go through the door and stop next to the bed."


class DecisionTests(unittest.TestCase):
    def setUp(self):
        self.p = planner.LandmarkPlanner.create({})
        self.p.reset(episode_context(INSTRUCTION))

    def plan(self, cands, visited, here=(), reason="subgoal_done", heading=0.0):
        inp = planner_input(cands, visited=list(visited), reason=reason,
                            detections=[nav_detection(n, [0, 0, 0]) for n in here])
        inp["heading_rad"] = heading
        return self.p.plan(inp)

    def test_it_follows_the_landmarks_in_order_and_approaches_the_goal(self):
        out = self.plan([candidate("v1", ["picture"]), candidate("v2", ["sofa"])], ["v0"], reason="start")
        self.assertEqual(out["Go"]["target_viewpoint"], "v1")
        # At the picture: the door is next, the bed (the goal) after it.
        out = self.plan([candidate("v3", ["door"]), candidate("v4", ["bed"]), candidate("v0", ["picture"])],
                        ["v0", "v1"], here=["picture"])
        self.assertEqual(out["Go"]["target_viewpoint"], "v3")
        out = self.plan([candidate("v5", ["bed"])], ["v0", "v1", "v3"], here=["door", "bed"])
        self.assertEqual(out, {"Go": {"skill": "approach", "target_label": "bed", "target_viewpoint": None,
                                      "stop_after": True}})

    def test_a_landmark_first_seen_here_moves_the_pointer(self):
        out = self.plan([candidate("v3", ["door"]), candidate("v4", [])], ["v0", "v1"], here=["picture"])
        self.assertEqual(out["Go"]["target_viewpoint"], "v3")
        self.assertGreater(self.p.progress, self.p.positions("picture")[0])

    def test_a_failed_approach_is_not_repeated_here(self):
        self.plan([candidate("v1", [])], ["v0"], reason="start")
        visited = ["v0", "v1", "v2"]
        first = self.plan([candidate("v3", ["bed"])], visited, here=["bed"])
        self.assertEqual(first["Go"]["skill"], "approach")
        again = self.plan([candidate("v3", ["bed"])], visited, here=["bed"], reason="infeasible")
        self.assertEqual(again["Go"], {"skill": "move_to", "target_label": None, "target_viewpoint": "v3",
                                       "stop_after": False})

    def test_the_goal_does_not_end_the_walk_too_early(self):
        # After one move, seeing the bed is not enough (min_moves = 2).
        out = self.plan([candidate("v2", ["picture"])], ["v0", "v1"], here=["bed"])
        self.assertEqual(out["Go"]["skill"], "move_to")

    def test_with_nothing_in_sight_it_explores_straight_ahead_several_hops(self):
        cands = [candidate("v1", [], heading_rad=3.0, further=["v7"]),
                 candidate("v2", [], heading_rad=0.1, further=["v5", "v6"])]
        out = self.plan(cands, ["v0"], reason="start", heading=0.0)
        self.assertEqual(out["Go"]["target_viewpoint"], "v5")  # hops = 2: the candidate's next viewpoint
        out = self.plan(cands, ["v0"], reason="infeasible", heading=0.0)
        self.assertEqual(out["Go"]["target_viewpoint"], "v2")  # after a failure: one hop

    def test_it_stops_after_max_moves_or_without_candidates(self):
        self.assertEqual(self.plan([candidate("v1", ["bed"])], [f"v{i}" for i in range(8)]), "Stop")
        self.assertEqual(self.plan([], ["v0"], reason="start"), "Stop")

    def test_bad_parameters_name_the_key(self):
        for params, why in [({"max_moves": 0}, "`max_moves`: must be at least 1"), ({"hop": 2}, "`hop`"),
                            ({"stop_words": [1]}, "`stop_words`")]:
            with self.assertRaises(BadParameters) as e:
                planner.LandmarkPlanner.create(params)
            self.assertIn(why, e.exception.message)

    def test_mentions_match_whole_words_plurals_and_head_words(self):
        text = "go past the chairs then the dining table and the bedside"
        self.assertEqual(len(planner.mentions(text, "chair")), 1)
        self.assertEqual(planner.mentions(text, "table"), planner.mentions(text, "coffee table"))
        self.assertEqual(planner.mentions(text, "bed"), [])


class ProtocolTests(unittest.TestCase):
    def test_it_serves_the_protocol(self):
        with PluginProcess([sys.executable, str(HERE / "planner.py")]) as p:
            self.assertEqual(p.describe()["manifest"]["name"], "py-landmark")
            p.create({"hops": 1})
            p.call("reset", episode_context(INSTRUCTION))
            out = p.call("plan", planner_input([candidate("v1", ["picture"]), candidate("v2", [])]))
            self.assertEqual(out["decision"]["Go"]["target_viewpoint"], "v1")
        self.assertEqual(p.proc.returncode, 0)


if __name__ == "__main__":
    unittest.main()
