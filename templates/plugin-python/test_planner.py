"""Tests of `{{name}}`: the module called directly, then the plugin through the protocol (as
vlnbound runs it, but without vlnbound). Run with `python -m unittest`."""

import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import plugin  # noqa: E402  (puts the SDK on the path if it is not installed)
from vlnbound_plugin import BadParameters  # noqa: E402
from vlnbound_plugin.testing import (PluginError, PluginProcess, candidate, episode_context,  # noqa: E402
                                     planner_input)

CANDIDATES = [candidate("v1", ["door"]), candidate("v2", ["sofa", "table"]), candidate("v3", [])]


class ModuleTests(unittest.TestCase):
    def test_it_walks_towards_the_most_objects_then_stops(self):
        m = plugin.Module.create({"moves": 2})
        m.reset(episode_context())
        out = m.plan(planner_input(CANDIDATES, visited=["v0"]))
        self.assertEqual(out["decision"]["Go"]["target_viewpoint"], "v2")
        out = m.plan(planner_input(CANDIDATES, visited=["v0", "v2"]))
        self.assertEqual(out["decision"]["Go"]["target_viewpoint"], "v1")  # not back to v2
        self.assertEqual(m.plan(planner_input(CANDIDATES, visited=["v0", "v2", "v1"]))["decision"], "Stop")

    def test_bad_parameters_name_the_key(self):
        for params, key in [({"moves": 0}, "moves"), ({"move": 3}, "move"), ({"moves": 2.5}, "moves")]:
            with self.assertRaises(BadParameters) as e:
                plugin.Module.create(params)
            self.assertIn(f"`{key}`", e.exception.message)


class ProtocolTests(unittest.TestCase):
    def test_the_plugin_serves_the_protocol(self):
        with PluginProcess([sys.executable, str(HERE / "plugin.py")]) as p:
            d = p.describe()
            self.assertEqual((d["kind"], d["manifest"]["name"]), ("planner", "{{name}}"))
            with self.assertRaises(PluginError) as e:
                p.create({"moves": 0})
            self.assertEqual(e.exception.kind, "BadParameters")
            p.create({})
            p.call("reset", episode_context())
            out = p.call("plan", planner_input(CANDIDATES))
            self.assertEqual(out["decision"]["Go"]["skill"], "move_to")
            self.assertEqual(out["usage"]["llm_calls"], 0)
        self.assertEqual(p.proc.returncode, 0)


if __name__ == "__main__":
    unittest.main()
