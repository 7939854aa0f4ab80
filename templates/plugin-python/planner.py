"""`{{name}}`: a vlnbound planner plugin in Python. As scaffolded it walks towards the
neighbour in whose direction the most objects are observed, not going back, for `moves`
moves, then stops; replace `plan` with your planner (an LLM client, a learned policy, ...).
"""

import sys

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed: the SDK of the vlnbound checkout that scaffolded this plugin.
    sys.path.insert(0, "{{sdk_path}}/src")

from vlnbound_plugin import Param, Planner, go, plan_output, serve, stop


class Module(Planner):
    """Walks towards the most objects for `moves` moves."""

    name = "{{name}}"
    version = "0.1.0"
    description = "Walks towards the most objects for `moves` moves, then stops."
    params = [Param("moves", "integer", 5, "Moves before stopping (at least 1).")]

    def __init__(self, params):
        super().__init__(params)
        if params["moves"] < 1:
            raise self.bad_param("moves", "must be at least 1")
        self.instruction = ""

    def reset(self, ctx):
        """Keeps the instruction (unused as scaffolded; a real planner reads it)."""
        self.instruction = ctx["instruction"]

    def plan(self, input):
        """The decision for one planner call."""
        if len(input["visited"]) > self.config["moves"] or not input["candidates"]:
            return plan_output(stop())
        visited = set(input["visited"])
        # Unvisited first, then the most objects that way; ties by order, so runs repeat.
        best = max(enumerate(input["candidates"]),
                   key=lambda ic: (ic[1]["viewpoint"] not in visited, len(ic[1]["objects"]), -ic[0]))[1]
        return plan_output(go("move_to", target_viewpoint=best["viewpoint"]))


if __name__ == "__main__":
    serve(Module)
