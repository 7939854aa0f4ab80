"""The protocol end to end: plugins run as child processes, talked to by a host written here
with struct and json alone (not the SDK's framing, so a mistake on both sides cannot cancel
out)."""

import json
import struct
import subprocess
import os
import sys
import unittest

import support

PLANNER = support.REPO / "examples" / "python-planner" / "planner.py"
HELLO = {"type": "hello", "protocol": 1, "host": "vlnbound", "version": "0.1.0", "encodings": ["json", "postcard"]}


class RawHost:
    """Starts `argv` and speaks frames: u32le header length, u32le payload length, JSON, bytes."""

    def __init__(self, argv, **env):
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     env=support.child_env(**env), cwd=str(support.SDK))
        self.logs = []

    def send(self, header: dict, payload: bytes = b"") -> None:
        raw = json.dumps(header).encode()
        self.proc.stdin.write(struct.pack("<II", len(raw), len(payload)) + raw + payload)
        self.proc.stdin.flush()

    def recv(self) -> dict:
        while True:
            prefix = self.proc.stdout.read(8)
            if len(prefix) < 8:
                raise EOFError(f"plugin output ended: {prefix!r}; stderr: {self.proc.stderr.read().decode()}")
            h, p = struct.unpack("<II", prefix)
            header = json.loads(self.proc.stdout.read(h))
            self.proc.stdout.read(p)
            if header["type"] != "log":
                return header
            self.logs.append(header)

    def ask(self, header: dict, payload: bytes = b"") -> dict:
        self.send(header, payload)
        return self.recv()

    def finish(self, shutdown=True):
        """Shuts down (or closes stdin); returns (exit status, stdout rest, stderr)."""
        if shutdown:
            self.assert_ok(self.ask({"type": "shutdown"}))
        out, err = self.proc.communicate(timeout=10)
        return self.proc.returncode, out, err.decode()

    @staticmethod
    def assert_ok(answer):
        assert answer["type"] == "ok", answer
        return answer.get("value")


def frame(offset: int, depth, rgb: bool):
    """A 1 x len(depth) frame whose blobs start at `offset`, and its bytes."""
    w = len(depth)
    data = struct.pack(f"<{w}f", *depth)
    f = {"heading_rad": 0.0, "elevation_rad": 0.0,
         "world_from_camera": {"rotation": [0.0, 0.0, 0.0, 1.0], "translation": [0.0, 0.0, 1.5]},
         "width": w, "height": 1, "vfov_rad": 1.0, "depth_m": {"$blob": [offset, 4 * w], "dtype": "<f4", "shape": [1, w]},
         "rgb": None}
    if rgb:
        f["rgb"] = {"$blob": [offset + 4 * w, 3 * w], "dtype": "|u1", "shape": [1, w, 3]}
        data += bytes(range(3 * w))
    return f, data


def perception_input(frames, t=0):
    box = {"center": [1.0, 0.0, 0.5], "size": [1.0, 1.0, 1.0], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
    ideal = [{"id": str(i), "raw_name": f"obj{i}", "category": "chair", "nyu40": None, "bbox": box,
              "provenance": "synthetic", "visible_from": ["v0"]} for i in range(3)]
    return {"scan": "s", "viewpoint": "v0", "t": t, "position_in_world": [0.0, 0.0, 1.5], "heading_rad": 0.0,
            "ideal": ideal, "frames": frames}


def reset(mode):
    return {"type": "call", "method": "reset", "request": {
        "instr_id": "1_0", "scan": "s", "instruction": mode, "start_viewpoint": "v0", "heading_rad": 0.0, "seed": 1}}


def observe(request, payload=b""):
    return {"type": "call", "method": "observe", "request": request}, payload


class FixtureProcessTests(unittest.TestCase):
    def run_conversation(self, argv, **env):
        host = RawHost(argv, **env)
        hello = host.ask(HELLO)
        self.assertEqual((hello["type"], hello["protocol"], hello["encoding"], hello["sdk"]),
                         ("hello", 1, "json", "vlnbound-python"))
        desc = host.assert_ok(host.ask({"type": "describe"}))
        self.assertEqual(desc["kind"], "perception")
        self.assertEqual((desc["manifest"]["name"], desc["manifest"]["inputs"]), ("py-fixture", "both"))
        self.assertEqual(desc["manifest"]["control"], {"param": "keep", "quantity": "retention"})
        bad = host.ask({"type": "create", "params": {"kepe": 1}})
        self.assertEqual((bad["status"], bad["error"]["kind"]), ("module", "BadParameters"))
        self.assertIn("plugin `py-fixture`: unknown parameter `kepe`", bad["error"]["message"])
        host.assert_ok(host.ask({"type": "create", "params": {"keep": 1}, "features": ["process-protocol", "blobs"]}))
        # Store with two frames, then Cached: kept frames, then new ones.
        f0, d0 = frame(0, [1.0, 2.0], rgb=True)
        f1, d1 = frame(len(d0), [0.5, 0.25], rgb=False)
        store = {"Store": {"slot": 1024, "input": perception_input([f0, f1], t=0)}}
        host.assert_ok(host.ask(reset("fine")))
        self.assertEqual(host.logs[-1]["message"], "reset 1_0")
        labels = lambda v: [d["label"] for d in v["detections"]]  # noqa: E731
        got = host.assert_ok(host.ask(*observe(store, d0 + d1)))
        self.assertEqual(got["detections"][0]["object_id"], "0")
        # The child sees this process's environment with `env` over it.
        numpy_off = env.get("VLNBOUND_PLUGIN_NUMPY", os.environ.get("VLNBOUND_PLUGIN_NUMPY")) == "0"
        kind = "ndarray" if not numpy_off and support.numpy is not None else "Blob"
        if "numpy-blocked" in argv[-1]:
            kind = "Blob"
        self.assertEqual(labels(got)[1:], [f"frame0:{kind}:(1, 2):3.000:rgb:t0", f"frame1:{kind}:(1, 2):0.750:none:t0"])
        cached = {"slot": 1024, "t": 4, "position_in_world": [0.0, 1.0, 1.5], "heading_rad": 1.0, "frames": "Kept"}
        got = host.assert_ok(host.ask(*observe({"Cached": cached})))
        self.assertEqual(labels(got)[1:], [f"frame0:{kind}:(1, 2):3.000:rgb:t4", f"frame1:{kind}:(1, 2):0.750:none:t4"])
        f2, d2 = frame(0, [4.0, 4.0, 1.0], rgb=True)
        got = host.assert_ok(host.ask(*observe({"Cached": dict(cached, t=5, frames={"New": [f2]})}, d2)))
        self.assertEqual(labels(got)[1:], [f"frame0:{kind}:(1, 3):9.000:rgb:t5"])
        # Errors: bad requests, a module error, a panic; the process serves on.
        self.assertEqual(host.ask(*observe({"Cached": dict(cached, slot=3)}))["message"], "cache slot 3 is empty")
        self.assertEqual(host.ask({"type": "call", "method": "plan", "request": {}})["status"], "bad_method")
        host.assert_ok(host.ask(reset("fail")))
        err = host.ask(*observe({"Full": perception_input([])}))
        self.assertEqual(err["error"], {"kind": "Failed", "message": "plugin `py-fixture`: asked to fail"})
        host.assert_ok(host.ask(reset("panic")))
        err = host.ask(*observe({"Full": perception_input([])}))
        self.assertEqual(err["status"], "panic")
        self.assertIn("ZeroDivisionError: boom in observe", err["message"])
        # Stray prints go to stderr, not into the stream.
        host.assert_ok(host.ask(reset("print")))
        got = host.assert_ok(host.ask(*observe({"Full": perception_input([])})))
        self.assertEqual(labels(got), ["obj0"])
        code, rest, stderr = host.finish()
        self.assertEqual((code, rest), (0, b""))
        self.assertIn("a stray print that must not reach the protocol stream", stderr)
        self.assertIn("and another", stderr)
        self.assertIn("and one on file descriptor 1", stderr)

    def test_the_fixture_serves_a_whole_conversation(self):
        self.run_conversation([sys.executable, str(support.FIXTURE)])

    def test_without_numpy_blobs_arrive_as_blob(self):
        self.run_conversation([sys.executable, str(support.FIXTURE)], VLNBOUND_PLUGIN_NUMPY="0")

    def test_the_sdk_imports_and_serves_where_numpy_cannot_be_imported(self):
        script = (f"import sys, runpy; sys.modules['numpy'] = None; "
                  f"runpy.run_path({str(support.FIXTURE)!r}, run_name='__main__')  # numpy-blocked")
        self.run_conversation([sys.executable, "-c", script])

    def test_end_of_input_ends_the_process_cleanly(self):
        host = RawHost([sys.executable, str(support.FIXTURE)])
        host.ask(HELLO)
        code, rest, _ = host.finish(shutdown=False)
        self.assertEqual((code, rest), (0, b""))

    def test_another_protocol_version_is_answered_with_ours_and_named_on_stderr(self):
        host = RawHost([sys.executable, str(support.FIXTURE)])
        self.assertEqual(host.ask(dict(HELLO, protocol=7))["protocol"], 1)
        _, _, stderr = host.finish(shutdown=False)
        self.assertIn("the host speaks protocol 7", stderr)

    def test_a_broken_frame_ends_the_process_with_a_reason(self):
        host = RawHost([sys.executable, str(support.FIXTURE)])
        host.proc.stdin.write(struct.pack("<II", 3, 0) + b"[1]")
        code, _, stderr = host.finish(shutdown=False)
        self.assertEqual(code, 1)
        self.assertIn("protocol error: a header that is not a JSON object", stderr)


class ExamplePlannerTests(unittest.TestCase):
    def test_the_example_planner_plans(self):
        host = RawHost([sys.executable, str(PLANNER)])
        self.assertEqual(host.ask(HELLO)["protocol"], 1)
        desc = host.assert_ok(host.ask({"type": "describe"}))
        self.assertEqual((desc["kind"], desc["manifest"]["name"]), ("planner", "py-landmark"))
        bad = host.ask({"type": "create", "params": {"max_moves": 0}})
        self.assertEqual(bad["error"]["message"], "plugin `py-landmark`: parameter `max_moves`: must be at least 1")
        host.assert_ok(host.ask({"type": "create", "params": {}}))
        host.assert_ok(host.ask(reset("Walk past the sofa and stop at the bed.")))
        cands = [{"viewpoint": "v1", "heading_rad": 0.0, "distance_m": 2.0, "rise_m": 0.0, "objects": ["table"],
                  "further": []},
                 {"viewpoint": "v2", "heading_rad": 1.5, "distance_m": 2.0, "rise_m": 0.0, "objects": ["sofa"],
                  "further": ["v3"]}]
        plan = {"t": 0, "viewpoint": "v0", "heading_rad": 0.0, "graph": {"nodes": []}, "detections": [],
                "candidates": cands, "visited": ["v0"], "reason": "start"}
        out = host.assert_ok(host.ask({"type": "call", "method": "plan", "request": plan}))
        self.assertEqual(out["decision"], {"Go": {"skill": "move_to", "target_label": None, "target_viewpoint": "v2",
                                                  "stop_after": False}})
        self.assertEqual(out["usage"]["llm_calls"], 0)
        code, _, _ = host.finish()
        self.assertEqual(code, 0)


if __name__ == "__main__":
    unittest.main()
