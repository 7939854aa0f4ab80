"""vlnbound_plugin: write vlnbound plugins in Python (the process protocol, PROTOCOL.md).

A plugin is a script with one class and one call::

    from vlnbound_plugin import Param, Planner, go, stop, serve

    class MyPlanner(Planner):
        name = "my-planner"
        description = "Walks to the first candidate, then stops."
        params = [Param("moves", "integer", 3, "Moves before stopping.")]

        def plan(self, input):
            if len(input["visited"]) > self.config["moves"] or not input["candidates"]:
                return stop()
            return go("move_to", target_viewpoint=input["candidates"][0]["viewpoint"])

    if __name__ == "__main__":
        serve(MyPlanner)

See the package README for the data each method receives and returns.
"""

__version__ = "0.1.0"

from .blobs import Blob
from .camera import (camera_to_world, frame_intrinsics, intrinsics, lift_depth, pixel_ray, pose,
                     quaternion_to_matrix, world_from_camera_matrix)
from .errors import BadParameters, Failed, Incompatible, ModuleError, bad_param
from .helpers import (PLAN_REASONS, SKILLS, arrived, box, box_from_yaw, detection, go, ideal_detection,
                      move, need_plan, observation, plan_output, stop, subgoal, usage, yaw_rotation)
from .kinds import Module, Navigator, Perception, Planner, Vocabulary
from .params import PARAM_TYPES, REQUIRED, Param
from .server import LOG_LEVELS, PROTOCOL_VERSION, log, run, serve

__all__ = [
    "Blob", "camera_to_world", "frame_intrinsics", "intrinsics", "lift_depth", "pixel_ray", "pose",
    "quaternion_to_matrix", "world_from_camera_matrix",
    "BadParameters", "Failed", "Incompatible", "ModuleError", "bad_param",
    "PLAN_REASONS", "SKILLS", "arrived", "box", "box_from_yaw", "detection", "go", "ideal_detection",
    "move", "need_plan", "observation", "plan_output", "stop", "subgoal", "usage", "yaw_rotation",
    "Module", "Navigator", "Perception", "Planner", "Vocabulary",
    "PARAM_TYPES", "REQUIRED", "Param",
    "LOG_LEVELS", "PROTOCOL_VERSION", "log", "run", "serve",
    "__version__",
]
