"""`{{name}}`: a vlnbound perception plugin in Python. As scaffolded it keeps the ideal objects
nearest to the camera (at most `max_objects`, within `max_distance_m`), scored by distance: a
toy detector that misses what is far. Replace `observe` with your detector: declare
`inputs = "frames"` and read `input["frames"]` (depth and colour arrays, see the SDK's README).
"""

import math
import sys

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed: the SDK of the vlnbound checkout that scaffolded this plugin.
    sys.path.insert(0, "{{sdk_path}}/src")

from vlnbound_plugin import Param, Perception, ideal_detection, observation, serve


class Module(Perception):
    """Keeps the nearest ideal objects of each viewpoint."""

    name = "{{name}}"
    version = "0.1.0"
    description = "Keeps the ideal objects nearest to the camera, scored by distance."
    inputs = "ideal"
    params = [
        Param("max_objects", "integer", 5, "How many objects to keep per viewpoint (at least 1)."),
        Param("max_distance_m", "float", 4.0, "Objects farther than this from the camera are missed, metres."),
    ]

    def __init__(self, params):
        super().__init__(params)
        if params["max_objects"] < 1:
            raise self.bad_param("max_objects", "must be at least 1")
        if params["max_distance_m"] <= 0:
            raise self.bad_param("max_distance_m", "must be positive")

    def reset(self, ctx):
        """Nothing to reset: the module keeps no state across viewpoints."""

    def observe(self, input):
        """The nearest ideal objects, labelled with their raw names."""
        here = input["position_in_world"]
        limit = self.config["max_distance_m"]
        near = []
        for obj in input["ideal"]:
            d = math.dist(here, obj["bbox"]["center"])
            if d <= limit:
                near.append((d, obj["id"], obj))
        near.sort(key=lambda e: (e[0], e[1]))  # by distance, ties by id: runs repeat exactly
        keep = near[: self.config["max_objects"]]
        return observation("matterport-raw", [ideal_detection(o, score=1.0 - 0.5 * d / limit) for d, _, o in keep])


if __name__ == "__main__":
    serve(Module)
