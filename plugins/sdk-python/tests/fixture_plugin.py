"""A perception plugin for the SDK's protocol tests: it echoes what it receives and misbehaves
on request (the episode's instruction says how), so a host can check every answer."""

import os
import sys

from vlnbound_plugin import Failed, Param, Perception, ideal_detection, log, observation, serve


def _flat(values):
    """Nested lists flattened (a Blob's values without numpy)."""
    for v in values:
        if isinstance(v, list):
            yield from _flat(v)
        else:
            yield v


class Fixture(Perception):
    """Keeps the first `keep` ideal objects; reports the frames it got as extra detections."""

    name = "py-fixture"
    version = "0.2.0"
    description = "Echoes its input; misbehaves when the instruction asks."
    params = [
        Param("keep", "integer", 2, "Ideal objects to keep."),
        Param("label", "string", None, "Label every kept object with this, if set."),
        Param("weights", "table", {"a": 1.0}, "A table, for the parameter tests."),
    ]
    control = ("keep", "retention")
    inputs = "both"

    def __init__(self, params):
        super().__init__(params)
        if params["keep"] < 0:
            raise self.bad_param("keep", "must not be negative")
        self.mode = ""

    def reset(self, ctx):
        """The instruction is the mode: `panic`, `fail`, `print`, `nan` or anything else."""
        self.mode = ctx["instruction"]
        if self.mode == "panic-reset":
            raise RuntimeError("boom in reset")
        log("info", f"reset {ctx['instr_id']}")

    def observe(self, input):
        """The kept ideal objects, then one detection per frame labelled with its statistics."""
        if self.mode == "panic":
            raise ZeroDivisionError("boom in observe")
        if self.mode == "fail":
            raise Failed("plugin `py-fixture`: asked to fail")
        if self.mode == "print":
            print("a stray print that must not reach the protocol stream")
            sys.stdout.write("and another\n")
            sys.stdout.flush()
            os.write(1, b"and one on file descriptor 1, as a C library would\n")
        dets = [ideal_detection(o, label=self.config["label"]) for o in input["ideal"][: self.config["keep"]]]
        for i, f in enumerate(input["frames"]):
            depth = f["depth_m"]
            total = float(depth.sum()) if hasattr(depth, "sum") else sum(_flat(depth.tolist()))
            kind = type(depth).__name__
            rgb = "none" if f["rgb"] is None else "rgb"
            label = f"frame{i}:{kind}:{tuple(depth.shape)}:{total:.3f}:{rgb}:t{input['t']}"
            dets.append({"object_id": None, "label": label, "score": 0.5,
                         "bbox": {"center": input["position_in_world"], "size": [1, 1, 1],
                                  "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "achieved_iou": None})
        if self.mode == "nan" and dets:
            dets[0]["score"] = float("nan")
        return observation("matterport-raw", dets)


if __name__ == "__main__":
    serve(Fixture)
