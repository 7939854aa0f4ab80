"""Test helpers: a small host that runs a plugin as a child process and talks the protocol
(:class:`PluginProcess`), and sample requests in the shapes vlnbound sends. A plugin's own
unittest can check it end to end without vlnbound::

    with PluginProcess([sys.executable, "plugin.py"]) as p:
        manifest = p.describe()["manifest"]
        p.create({"moves": 3})
        p.call("reset", episode_context())
        out = p.call("plan", planner_input())
"""

from __future__ import annotations

import subprocess
import sys

from .blobs import PayloadBuilder, encode_blobs
from .framing import read_frame, write_frame
from .helpers import box_from_yaw, detection
from .server import PROTOCOL_VERSION


class PluginError(Exception):
    """An ``error`` answer: ``status`` (``module``, ``panic``, ``bad_request``,
    ``bad_method``), ``kind`` (module errors) and ``message``."""

    def __init__(self, header: dict):
        self.header = header
        self.status = header.get("status")
        err = header.get("error") or {}
        self.kind = err.get("kind")
        self.message = err.get("message", header.get("message", ""))
        super().__init__(f"{self.status}{f' {self.kind}' if self.kind else ''}: {self.message}")


class PluginProcess:
    """A plugin command run as a child process; the hello happens on start. ``logs`` collects
    the ``(level, message)`` of every log message received."""

    def __init__(self, argv, cwd=None, env=None, hello=True):
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=cwd, env=env)
        self.logs = []
        self.hello_answer = self.hello() if hello else None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, header: dict, payload=b"") -> None:
        """Sends one message."""
        write_frame(self.proc.stdin, header, payload)

    def receive(self) -> dict:
        """The next non-log message (logs go to ``self.logs``); ``EOFError`` when the process
        closed its stdout."""
        while True:
            frame = read_frame(self.proc.stdout)
            if frame is None:
                raise EOFError(f"the plugin closed its output (exit status {self.proc.poll()})")
            header, _ = frame
            if header["type"] != "log":
                return header
            self.logs.append((header["level"], header["message"]))

    def request(self, header: dict, payload=b""):
        """Sends a message and returns the ``value`` of its ``ok``; raises :class:`PluginError`
        on an ``error`` answer."""
        self.send(header, payload)
        answer = self.receive()
        if answer["type"] == "error":
            raise PluginError(answer)
        if answer["type"] != "ok":
            raise AssertionError(f"expected ok or error, got {answer}")
        return answer.get("value")

    def hello(self, protocol: int = PROTOCOL_VERSION) -> dict:
        """The hello exchange; returns the plugin's hello."""
        self.send({"type": "hello", "protocol": protocol, "host": "vlnbound-python-tests", "version": "0",
                   "encodings": ["json", "postcard"]})
        return self.receive()

    def describe(self) -> dict:
        """``{"kind", "manifest"}``."""
        return self.request({"type": "describe"})

    def create(self, params=None) -> None:
        """Creates the instance with a parameter table."""
        return self.request({"type": "create", "params": params or {}, "features": ["process-protocol", "blobs"]})

    def call(self, method: str, request):
        """Calls a method; numpy arrays and :class:`~vlnbound_plugin.blobs.Blob` values in the
        request travel as blobs in the payload, as the host sends frames."""
        builder = PayloadBuilder()
        request = encode_blobs(request, builder)
        return self.request({"type": "call", "method": method, "request": request}, builder.payload())

    def observe(self, input: dict):
        """An observe call with a ``Full`` request."""
        return self.call("observe", {"Full": input})

    def close(self, timeout: float = 5.0) -> int:
        """Sends ``shutdown`` (if the process still runs) and returns its exit status."""
        if self.proc.poll() is None:
            try:
                self.request({"type": "shutdown"})
            except (OSError, EOFError, PluginError):
                pass
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                f.close()
            except OSError:
                pass
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def plugin_command(script: str):
    """``[sys.executable, script]``: the running interpreter, so the child sees this SDK."""
    return [sys.executable, script]


def episode_context(instruction: str = "Walk past the sofa and stop at the bed.", **kw) -> dict:
    """An ``EpisodeContext``."""
    ctx = {"instr_id": "1_0", "scan": "scan1", "instruction": instruction, "start_viewpoint": "v0",
           "heading_rad": 0.0, "seed": 7}
    ctx.update(kw)
    return ctx


def scene_object(id: str, raw_name: str, center, size=(1.0, 1.0, 1.0), category=None, yaw_rad=0.0) -> dict:
    """A ``SceneObject`` (an ideal object) with a box from its centre, size and yaw."""
    return {"id": str(id), "raw_name": raw_name, "category": category or raw_name, "nyu40": None,
            "bbox": box_from_yaw(center, size, yaw_rad), "provenance": "synthetic", "visible_from": ["v0"]}


def perception_input(ideal=(), frames=(), t=0, viewpoint="v0", position=(0.0, 0.0, 1.5), heading_rad=0.0) -> dict:
    """A ``PerceptionInput`` (frames as dicts with numpy arrays or Blobs: see :func:`frame`)."""
    return {"scan": "scan1", "viewpoint": viewpoint, "t": t, "position_in_world": list(position),
            "heading_rad": heading_rad, "ideal": list(ideal), "frames": list(frames)}


def frame(depth_m, rgb=None, vfov_rad=1.0471975511965976, rotation=(0.0, 0.0, 0.0, 1.0),
          translation=(0.0, 0.0, 1.5), heading_rad=0.0) -> dict:
    """A ``SensorFrame`` from a depth array ``[h, w]`` (numpy) and optional colour ``[h, w, 3]``."""
    h, w = depth_m.shape
    return {"heading_rad": heading_rad, "elevation_rad": 0.0,
            "world_from_camera": {"rotation": list(rotation), "translation": list(translation)},
            "width": int(w), "height": int(h), "vfov_rad": vfov_rad, "depth_m": depth_m, "rgb": rgb}


def candidate(viewpoint: str, objects=(), heading_rad=0.0, distance_m=2.0, further=()) -> dict:
    """A ``Candidate`` neighbour for a planner input."""
    return {"viewpoint": viewpoint, "heading_rad": heading_rad, "distance_m": distance_m, "rise_m": 0.0,
            "objects": list(objects), "further": list(further)}


def planner_input(candidates=None, visited=("v0",), detections=(), reason="start", t=0, viewpoint="v0",
                  nodes=None) -> dict:
    """A ``PlannerInput``; by default two candidates, one towards a sofa."""
    if candidates is None:
        candidates = [candidate("v1", ["sofa"], further=["v3"]), candidate("v2", [], heading_rad=3.0)]
    if nodes is None:
        nodes = [{"t": t, "viewpoint": viewpoint, "names": sorted({d["label"] for d in detections})}]
    return {"t": t, "viewpoint": viewpoint, "heading_rad": 0.0, "graph": {"nodes": nodes},
            "detections": list(detections), "candidates": list(candidates), "visited": list(visited),
            "reason": reason}


def navigator_input(subgoal=None, navigable=None, t=0, viewpoint="v0", detections=(), route=()) -> dict:
    """A ``NavigatorInput``; by default the current viewpoint and two neighbours."""
    if navigable is None:
        navigable = [{"viewpoint": "v0", "position_in_world": [0.0, 0.0, 1.5], "hops": 0},
                     {"viewpoint": "v1", "position_in_world": [2.0, 0.0, 1.5], "hops": 1},
                     {"viewpoint": "v2", "position_in_world": [0.0, 2.0, 1.5], "hops": 1}]
    here = next((v["position_in_world"] for v in navigable if v["viewpoint"] == viewpoint), [0.0, 0.0, 1.5])
    return {"t": t, "viewpoint": viewpoint, "position_in_world": list(here), "heading_rad": 0.0,
            "detections": list(detections), "subgoal": subgoal, "navigable": list(navigable), "route": list(route)}


def nav_detection(label: str, center, size=(1.0, 1.0, 1.0)) -> dict:
    """A detection in the navigation vocabulary, as planners and navigators receive them."""
    return detection(label, 1.0, center, size)
