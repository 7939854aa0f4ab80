"""Tests of `{{name}}`: the module called directly, then the plugin through the protocol (as
vlnbound runs it, but without vlnbound). Run with `python -m unittest`."""

import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import plugin  # noqa: E402  (puts the SDK on the path if it is not installed)
from vlnbound_plugin import BadParameters  # noqa: E402
from vlnbound_plugin.testing import PluginProcess  # noqa: E402


class ModuleTests(unittest.TestCase):
    def test_labels_are_normalised_renamed_and_dropped(self):
        m = plugin.Module.create({"drop": ["Wall"]})
        self.assertEqual(m.map("scannet20", "Kitchen_Table"), "kitchen table")
        self.assertEqual(m.map("matterport-raw", "couch"), "sofa")
        self.assertIsNone(m.map("scannet20", "wall"))
        self.assertIsNone(m.map("instruction", "  "))

    def test_bad_parameters_name_the_key(self):
        for params, key in [({"rename": {"tv": 3}}, "rename"), ({"dropped": []}, "dropped"), ({"drop": "wall"}, "drop")]:
            with self.assertRaises(BadParameters) as e:
                plugin.Module.create(params)
            self.assertIn(f"`{key}`", e.exception.message)


class ProtocolTests(unittest.TestCase):
    def test_the_plugin_serves_the_protocol(self):
        with PluginProcess([sys.executable, str(HERE / "plugin.py")]) as p:
            d = p.describe()
            self.assertEqual((d["kind"], d["manifest"]["name"]), ("vocabulary", "{{name}}"))
            p.create({})
            self.assertEqual(p.call("map", {"vocabulary": "scannet20", "label": "Couch"}), "sofa")
            self.assertIsNone(p.call("map", {"vocabulary": "scannet20", "label": "floor"}))
        self.assertEqual(p.proc.returncode, 0)


if __name__ == "__main__":
    unittest.main()
