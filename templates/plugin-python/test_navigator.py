"""Tests of `{{name}}`: the module called directly, then the plugin through the protocol (as
vlnbound runs it, but without vlnbound). Run with `python -m unittest`."""

import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import plugin  # noqa: E402  (puts the SDK on the path if it is not installed)
from vlnbound_plugin import BadParameters, subgoal  # noqa: E402
from vlnbound_plugin.testing import PluginProcess, episode_context, nav_detection, navigator_input  # noqa: E402


class ModuleTests(unittest.TestCase):
    def setUp(self):
        self.m = plugin.Module.create({})
        self.m.reset(episode_context())

    def test_move_to_goes_to_the_target_and_stops_when_asked(self):
        self.assertEqual(self.m.step(navigator_input()), {"NeedPlan": "start"})
        out = self.m.step(navigator_input(subgoal("move_to", target_viewpoint="v1")))
        self.assertEqual(out["Move"]["to"], "v1")
        self.assertTrue(out["Move"]["subgoal_done"])
        here = navigator_input(subgoal("move_to", target_viewpoint="v1", stop_after=True), viewpoint="v1")
        self.assertEqual(self.m.step(here), "Stop")
        far = navigator_input(subgoal("move_to", target_viewpoint="v9"), route=["v2", "v9"])
        far_out = self.m.step(far)
        self.assertEqual(far_out["Move"]["to"], "v2")
        self.assertFalse(far_out["Move"]["subgoal_done"])
        self.assertEqual(self.m.step(navigator_input(subgoal("move_to", target_viewpoint="v9"))),
                         {"NeedPlan": "infeasible"})

    def test_approach_moves_next_to_the_object_or_asks_for_a_plan(self):
        goal = subgoal("approach", target_label="bed", stop_after=True)
        out = self.m.step(navigator_input(goal, detections=[nav_detection("bed", [0.0, 2.5, 0.5])]))
        self.assertEqual((out["Move"]["to"], out["Move"]["target_point"]), ("v2", [0.0, 2.5, 0.5]))
        self.assertEqual(self.m.step(navigator_input(goal)), {"NeedPlan": "target_lost"})

    def test_bad_parameters_name_the_key(self):
        with self.assertRaises(BadParameters) as e:
            plugin.Module.create({"honour": True})
        self.assertIn("`honour`", e.exception.message)


class ProtocolTests(unittest.TestCase):
    def test_the_plugin_serves_the_protocol(self):
        with PluginProcess([sys.executable, str(HERE / "plugin.py")]) as p:
            d = p.describe()
            self.assertEqual((d["kind"], d["manifest"]["name"]), ("navigator", "{{name}}"))
            p.create({"honour_stop_after": False})
            p.call("reset", episode_context())
            out = p.call("step", navigator_input(subgoal("move_to", target_viewpoint="v2")))
            self.assertEqual(out["Move"]["to"], "v2")
        self.assertEqual(p.proc.returncode, 0)


if __name__ == "__main__":
    unittest.main()
