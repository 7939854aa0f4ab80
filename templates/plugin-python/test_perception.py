"""Tests of `{{name}}`: the module called directly, then the plugin through the protocol (as
vlnbound runs it, but without vlnbound). Run with `python -m unittest`."""

import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import plugin  # noqa: E402  (puts the SDK on the path if it is not installed)
from vlnbound_plugin import BadParameters  # noqa: E402
from vlnbound_plugin.testing import PluginError, PluginProcess, perception_input, scene_object  # noqa: E402

INPUT = perception_input(ideal=[scene_object("1", "chair", [1.0, 0.0, 0.5]), scene_object("2", "bed", [9.0, 0.0, 0.5]),
                                scene_object("3", "door", [0.0, 2.0, 1.0])], position=(0.0, 0.0, 1.5))


class ModuleTests(unittest.TestCase):
    def test_it_keeps_the_nearest_objects(self):
        out = plugin.Module.create({"max_objects": 1}).observe(INPUT)
        self.assertEqual([d["object_id"] for d in out["detections"]], ["1"])
        out = plugin.Module.create({}).observe(INPUT)
        self.assertEqual([d["object_id"] for d in out["detections"]], ["1", "3"])  # the bed is too far
        self.assertTrue(all(0.0 <= d["score"] <= 1.0 for d in out["detections"]))

    def test_bad_parameters_name_the_key(self):
        for params, key in [({"max_objects": 0}, "max_objects"), ({"max_object": 3}, "max_object"),
                            ({"max_distance_m": "far"}, "max_distance_m")]:
            with self.assertRaises(BadParameters) as e:
                plugin.Module.create(params)
            self.assertIn(f"`{key}`", e.exception.message)


class ProtocolTests(unittest.TestCase):
    def test_the_plugin_serves_the_protocol(self):
        with PluginProcess([sys.executable, str(HERE / "plugin.py")]) as p:
            d = p.describe()
            self.assertEqual((d["kind"], d["manifest"]["name"]), ("perception", "{{name}}"))
            with self.assertRaises(PluginError) as e:
                p.create({"max_objects": 0})
            self.assertEqual(e.exception.kind, "BadParameters")
            p.create({"max_objects": 2})
            p.call("reset", {"instr_id": "1_0", "scan": "s", "instruction": "Go.", "start_viewpoint": "v0",
                             "heading_rad": 0.0, "seed": 0})
            out = p.observe(INPUT)
            self.assertEqual(len(out["detections"]), 2)
        self.assertEqual(p.proc.returncode, 0)


if __name__ == "__main__":
    unittest.main()
