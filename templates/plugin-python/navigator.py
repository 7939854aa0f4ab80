"""`{{name}}`: a vlnbound navigator plugin in Python. As scaffolded it executes MoveTo subgoals
(in one move when the target is navigable, else hop by hop along `route`) and the box skills
crudely (to the navigable viewpoint nearest the target object's box); everything else goes back
to the planner. Replace `step` with your navigator.
"""

import math
import sys

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed: the SDK of the vlnbound checkout that scaffolded this plugin.
    sys.path.insert(0, "{{sdk_path}}/src")

from vlnbound_plugin import Navigator, Param, arrived, move, need_plan, serve, stop


class Module(Navigator):
    """Moves toward the subgoal's target viewpoint, or next to its target object."""

    name = "{{name}}"
    version = "0.1.0"
    description = "Executes MoveTo subgoals and approaches target objects at the nearest viewpoint."
    params = [Param("honour_stop_after", "bool", True, "Stop the episode when a subgoal that asks for it is reached.")]

    def finish(self, goal):
        """What to answer once the subgoal is reached here."""
        return stop() if goal["stop_after"] and self.config["honour_stop_after"] else arrived()

    def step(self, input):
        """One navigator decision."""
        goal = input["subgoal"]
        if goal is None:
            return need_plan("start" if input["t"] == 0 else "subgoal_done")
        here = input["viewpoint"]
        navigable = {v["viewpoint"]: v for v in input["navigable"]}
        if goal["skill"] == "move_to":
            target = goal["target_viewpoint"]
            if target == here:
                return self.finish(goal)
            if target in navigable:
                return move(target, "move_to", subgoal_done=True)
            if input["route"] and input["route"][0] in navigable:
                return move(input["route"][0], "move_to", subgoal_done=False)
            return need_plan("infeasible")
        # approach / through: the detection of the target label nearest to us, if observed.
        boxes = [d["bbox"] for d in input["detections"] if d["label"] == goal["target_label"]]
        if not boxes:
            return need_plan("target_lost")
        box = min(boxes, key=lambda b: math.dist(b["center"], input["position_in_world"]))
        best = min(navigable.values(), key=lambda v: (math.dist(v["position_in_world"], box["center"]), v["viewpoint"]))
        if best["viewpoint"] == here:
            return self.finish(goal)
        return move(best["viewpoint"], goal["skill"], target_point=box["center"], subgoal_done=True)


if __name__ == "__main__":
    serve(Module)
