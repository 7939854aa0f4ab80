"""Parameters: defaults filled, strict types, errors that name the plugin and the key, and the
manifest checks."""

import unittest

import support  # noqa: F401
from vlnbound_plugin import REQUIRED, BadParameters, Param, Perception
from vlnbound_plugin.params import check_specs, validate_params

SPECS = [
    Param("max_objects", "integer", 5, "How many to keep."),
    Param("rate", "float", 0.5, "A rate."),
    Param("on", "bool", True, "A switch."),
    Param("word", "string", "door", "A word."),
    Param("labels", "list", ["a"], "Labels."),
    Param("table", "table", {"k": 1}, "A table."),
    Param("seed", "integer", None, "Optional; None unless set."),
]


class ValidateTests(unittest.TestCase):
    def test_defaults_are_filled_and_copied(self):
        a = validate_params("x", SPECS, {})
        self.assertEqual(a, {"max_objects": 5, "rate": 0.5, "on": True, "word": "door", "labels": ["a"],
                             "table": {"k": 1}, "seed": None})
        a["labels"].append("b")
        self.assertEqual(validate_params("x", SPECS, None)["labels"], ["a"])

    def test_values_of_the_right_type_are_kept_and_integers_are_floats(self):
        v = validate_params("x", SPECS, {"max_objects": 3, "rate": 2, "seed": 9, "labels": []})
        self.assertEqual((v["max_objects"], v["rate"], v["seed"], v["labels"]), (3, 2.0, 9, []))
        self.assertIsInstance(v["rate"], float)
        self.assertIsNone(validate_params("x", SPECS, {"seed": None})["seed"])

    def test_an_unknown_key_names_the_plugin_the_key_and_the_choices(self):
        with self.assertRaises(BadParameters) as e:
            validate_params("nearest", SPECS, {"max_object": 3})
        self.assertEqual(e.exception.kind, "BadParameters")
        msg = e.exception.message
        self.assertTrue(msg.startswith("plugin `nearest`: unknown parameter `max_object`"), msg)
        self.assertIn("`max_objects`", msg)
        with self.assertRaisesRegex(BadParameters, "takes no parameters"):
            validate_params("p", [], {"k": 1})

    def test_a_wrong_type_names_the_key_and_both_types(self):
        cases = [({"max_objects": "3"}, "`max_objects`: expected an integer, got a string"),
                 ({"max_objects": 2.5}, "expected an integer, got a number"),
                 ({"max_objects": True}, "expected an integer, got a boolean"),
                 ({"rate": True}, "`rate`: expected a number"),
                 ({"on": 1}, "`on`: expected a boolean"),
                 ({"labels": "a"}, "`labels`: expected a list"),
                 ({"table": []}, "`table`: expected a table"),
                 ({"word": None}, "`word`: expected a string, got null")]
        for table, why in cases:
            with self.assertRaises(BadParameters, msg=str(table)) as e:
                validate_params("x", SPECS, table)
            self.assertTrue(e.exception.message.startswith("plugin `x`: parameter `"), e.exception.message)
            self.assertIn(why, e.exception.message)

    def test_a_required_parameter_must_be_set_and_writes_a_null_default(self):
        specs = [Param("model", "string", REQUIRED, "The ONNX file.")]
        with self.assertRaisesRegex(BadParameters, "plugin `d`: missing parameter `model`"):
            validate_params("d", specs, {})
        self.assertEqual(validate_params("d", specs, {"model": "m.onnx"}), {"model": "m.onnx"})
        self.assertIsNone(specs[0].to_json()["default"])

    def test_a_table_that_is_not_a_table_is_refused(self):
        with self.assertRaisesRegex(BadParameters, "expected a table, got a list"):
            validate_params("x", SPECS, [1])


class ManifestTests(unittest.TestCase):
    def test_bad_specs_are_refused_naming_the_parameter(self):
        for specs, why in [([Param("a", "integer", 1), Param("a", "float", 1.0)], "repeated"),
                           ([Param("a", "number", 1)], "type `number`"),
                           ([Param("a", "integer", "1")], "default '1' of parameter `a`"),
                           (["a"], "not a Param")]:
            with self.assertRaisesRegex(ValueError, why):
                check_specs("x", specs)

    def test_the_manifest_carries_control_and_inputs(self):
        class P(Perception):
            name = "p-1"
            description = "d"
            params = [Param("keep_fraction", "float", 1.0, "Kept.")]
            control = ("keep_fraction", "retention")
            inputs = "frames"

        m = P.manifest()
        self.assertEqual(m["control"], {"param": "keep_fraction", "quantity": "retention"})
        self.assertEqual(m["inputs"], "frames")
        self.assertEqual(P.describe()["kind"], "perception")
        P.inputs = "ideal"
        self.assertNotIn("inputs", P.manifest())  # the default is left out, as in Rust

    def test_a_bad_manifest_is_refused_with_its_reason(self):
        def make(**kw):
            attrs = {"name": "ok", "params": [Param("k", "string", "a", "")]}
            attrs.update(kw)
            return type("P", (Perception,), attrs)

        for kw, why in [({"name": "Bad Name"}, "plugin name"), ({"name": None}, "plugin name"),
                        ({"version": " "}, "empty version"), ({"control": ("k", "retention")}, "not a numeric"),
                        ({"control": ("missing", "iou")}, "not a numeric"), ({"inputs": "pixels"}, "inputs `pixels`"),
                        ({"control": "k"}, "control must be")]:
            with self.assertRaisesRegex(ValueError, why, msg=str(kw)):
                make(**kw).manifest()

    def test_create_validates_before_init(self):
        class P(Perception):
            name = "p"
            params = [Param("k", "integer", 2, "")]

        self.assertEqual(P.create(None).config, {"k": 2})
        with self.assertRaisesRegex(BadParameters, "plugin `p`: unknown parameter `j`"):
            P.create({"j": 1})


if __name__ == "__main__":
    unittest.main()
