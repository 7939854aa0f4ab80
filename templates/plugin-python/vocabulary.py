"""`{{name}}`: a vlnbound vocabulary plugin in Python. It maps a detector's labels (and
instruction words, vocabulary `"instruction"`) onto the navigation vocabulary the planner
matches. As scaffolded it normalises labels (lower case, `_` as space), renames them through a
small table and drops those in `drop`; replace `map` with your table.
"""

import sys

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed: the SDK of the vlnbound checkout that scaffolded this plugin.
    sys.path.insert(0, "{{sdk_path}}/src")

from vlnbound_plugin import Param, Vocabulary, serve

TABLE = {"couch": "sofa", "tv monitor": "television", "tv": "television", "refridgerator": "refrigerator",
         "dining chair": "chair", "office chair": "chair", "coffee table": "table", "dining table": "table"}


class Module(Vocabulary):
    """Normalises labels, renames some, drops others."""

    name = "{{name}}"
    version = "0.1.0"
    description = "Normalises labels, renames them through a table and drops some."
    params = [
        Param("rename", "table", TABLE, "Normalised label -> navigation word."),
        Param("drop", "list", ["wall", "floor", "ceiling", "void"], "Labels to drop (after normalising)."),
    ]

    def __init__(self, params):
        super().__init__(params)
        bad = [k for k, v in params["rename"].items() if not isinstance(v, str)]
        if bad:
            raise self.bad_param("rename", f"the value of `{bad[0]}` is not a string")
        self.drop = {str(d).lower() for d in params["drop"]}

    def map(self, vocabulary, label):
        """The navigation word of `label`, or None to drop it."""
        key = " ".join(label.strip().lower().replace("_", " ").split())
        if not key or key in self.drop:
            return None
        return self.config["rename"].get(key, key)


if __name__ == "__main__":
    serve(Module)
