"""The Rust SDK's process snapshots (plugins/sdk/tests/snapshots/process/*.json): every host
message decodes here into the fields this SDK documents, and every plugin message is what this
SDK writes for the same value. A change to a Rust type renews the snapshots and fails here too."""

import io
import json
import unittest

import support
from test_server import converse
from vlnbound_plugin import (BadParameters, Param, Perception, arrived, detection, go, log, move, need_plan,
                             observation, plan_output, stop, usage)
from vlnbound_plugin import server
from vlnbound_plugin.framing import decode_header, encode_header, read_frame, write_frame
from vlnbound_plugin.helpers import PLAN_REASONS, SKILLS
from vlnbound_plugin.observe import SlotCache
from vlnbound_plugin.params import REQUIRED
from vlnbound_plugin import testing

np = support.numpy
CHECKED = {
    "host_hello", "plugin_hello", "describe", "describe_ok", "create", "ok_null", "log", "shutdown",
    "error_module", "error_panic", "error_bad_request", "error_bad_method",
    "call_observe_full", "call_observe_store", "call_observe_cached_new_frames", "call_observe_cached_frames_kept",
    "ok_observation", "call_reset", "call_plan", "ok_plan_0", "ok_plan_1", "ok_plan_2", "ok_plan_3",
    "call_step", "call_step_without_subgoal", "ok_step_0", "ok_step_1", "ok_step_2", "ok_step_3", "ok_step_4",
    "call_map", "ok_map_some", "ok_map_none",
}
# The fields of each type, as this SDK's docs (kinds.py) and helpers promise them.
KEYS = {
    "EpisodeContext": {"instr_id", "scan", "instruction", "start_viewpoint", "heading_rad", "seed"},
    "PlannerInput": {"t", "viewpoint", "heading_rad", "graph", "detections", "candidates", "visited", "reason"},
    "TimeNode": {"t", "viewpoint", "names"},
    "Candidate": {"viewpoint", "heading_rad", "distance_m", "rise_m", "objects", "further"},
    "Detection": {"object_id", "label", "score", "bbox", "achieved_iou"},
    "OrientedBox": {"center", "size", "rotation"},
    "NavigatorInput": {"t", "viewpoint", "position_in_world", "heading_rad", "detections", "subgoal", "navigable",
                       "route"},
    "Subgoal": {"skill", "target_label", "target_viewpoint", "stop_after"},
    "NavigableViewpoint": {"viewpoint", "position_in_world", "hops"},
    "PerceptionInput": {"scan", "viewpoint", "t", "position_in_world", "heading_rad", "ideal", "frames"},
    "SceneObject": {"id", "raw_name", "category", "nyu40", "bbox", "provenance", "visible_from"},
    "SensorFrame": {"heading_rad", "elevation_rad", "world_from_camera", "width", "height", "vfov_rad", "depth_m",
                    "rgb"},
    "Isometry3": {"rotation", "translation"},
}


def load(name: str):
    """A snapshot's header and payload, through this SDK's framing."""
    d = json.loads((support.SNAPSHOTS / f"{name}.json").read_text())
    buf = io.BytesIO()
    write_frame(buf, encode_header(d["header"]), bytes.fromhex(d["payload_hex"]))
    header, payload = read_frame(io.BytesIO(buf.getvalue()))
    assert header == d["header"]
    return header, payload


def written(header: dict) -> dict:
    """A header as this SDK puts it on the wire and the host reads it back."""
    return decode_header(encode_header(header))


class Demo(Perception):
    """The manifest of the Rust snapshots' `demo` plugin."""

    name = "demo"
    version = "1.2.3"
    description = "Every parameter type."
    params = [Param("p0", "float", REQUIRED, "Doc 0."), Param("p1", "bool", True, "Doc 1."),
              Param("p2", "integer", 3, "Doc 2."), Param("p3", "string", 'a "quoted" word', "Doc 3."),
              Param("p4", "list", ["x"], "Doc 4."), Param("p5", "table", {"k": 0.5}, "Doc 5.")]
    inputs = "frames"


@unittest.skipUnless(support.SNAPSHOTS.is_dir(), "no Rust snapshots in this checkout")
class SnapshotTests(unittest.TestCase):
    def test_every_snapshot_is_checked(self):
        names = {p.stem for p in support.SNAPSHOTS.glob("*.json")}
        self.assertEqual(sorted(names - CHECKED), [], "new process snapshots: add a check of each here")
        self.assertEqual(sorted(CHECKED - names), [], "snapshots gone: drop their checks")

    def snap(self, name):
        self.assertIn(name, CHECKED)
        return load(name)

    def keys(self, value, type_name):
        self.assertEqual(set(value), KEYS[type_name], type_name)

    def detection(self, d):
        self.keys(d, "Detection")
        self.keys(d["bbox"], "OrientedBox")
        self.assertEqual([len(r) for r in d["bbox"]["rotation"]], [3, 3, 3])

    # Host messages: they decode into what the SDK documents.

    def test_host_hello_create_describe_shutdown(self):
        hello, _ = self.snap("host_hello")
        self.assertEqual((hello["protocol"], "json" in hello["encodings"]), (server.PROTOCOL_VERSION, True))
        create, _ = self.snap("create")

        class X(Perception):
            name = "x"
            params = [Param("max_objects", "integer", 1, ""), Param("labels", "list", [], "")]

        self.assertEqual(X.create(create["params"]).config, {"max_objects": 3, "labels": ["door"]})
        describe, _ = self.snap("describe")
        shutdown, _ = self.snap("shutdown")
        code, answers = converse(Demo, [hello, describe, shutdown])
        self.assertEqual((code, len(answers)), (0, 3))

    def test_reset_plan_step_map_requests(self):
        reset, _ = self.snap("call_reset")
        self.keys(reset["request"], "EpisodeContext")
        plan, _ = self.snap("call_plan")
        p = plan["request"]
        self.keys(p, "PlannerInput")
        self.assertIn(p["reason"], PLAN_REASONS)
        self.assertEqual(set(p["graph"]), {"nodes"})
        for n in p["graph"]["nodes"]:
            self.keys(n, "TimeNode")
        for c in p["candidates"]:
            self.keys(c, "Candidate")
        for d in p["detections"]:
            self.detection(d)
        for name in ("call_step", "call_step_without_subgoal"):
            step, _ = self.snap(name)
            s = step["request"]
            self.keys(s, "NavigatorInput")
            for v in s["navigable"]:
                self.keys(v, "NavigableViewpoint")
            for d in s["detections"]:
                self.detection(d)
            if s["subgoal"] is not None:
                self.keys(s["subgoal"], "Subgoal")
                self.assertIn(s["subgoal"]["skill"], SKILLS)
        m, _ = self.snap("call_map")
        self.assertEqual(m["request"], {"vocabulary": "scannet20", "label": "chair"})

    def test_the_test_samples_have_the_snapshot_shapes(self):
        for sample, type_name in [(testing.episode_context(), "EpisodeContext"), (testing.planner_input(), "PlannerInput"),
                                  (testing.navigator_input(), "NavigatorInput"),
                                  (testing.perception_input(), "PerceptionInput"),
                                  (testing.scene_object("1", "door", [0, 0, 0]), "SceneObject"),
                                  (testing.candidate("v1"), "Candidate"),
                                  (testing.nav_detection("door", [0, 0, 0]), "Detection")]:
            self.keys(sample, type_name)

    def check_frames(self, frames, rgb_of_second):
        self.assertEqual(len(frames), 2)
        for f in frames:
            self.keys(f, "SensorFrame")
            self.keys(f["world_from_camera"], "Isometry3")
            self.assertEqual(f["depth_m"].shape, (1, 2))
            self.assertEqual(f["depth_m"].tolist(), [[0.0, 2.75]])
        self.assertEqual(frames[0]["rgb"].tolist(), [[[255, 0, 17], [1, 2, 3]]])
        self.assertEqual(frames[1]["rgb"] is None, not rgb_of_second)

    def test_observe_requests_rebuild_through_the_slot_cache(self):
        for numpy in ([np] if np is not None else []) + [None]:
            cache = SlotCache(numpy)
            full, payload = self.snap("call_observe_full")
            got = cache.rebuild(full["request"], payload)
            self.keys(got, "PerceptionInput")
            for o in got["ideal"]:
                self.keys(o, "SceneObject")
            self.check_frames(got["frames"], rgb_of_second=False)
            store, payload = self.snap("call_observe_store")
            cache.rebuild(store["request"], payload)
            new, payload = self.snap("call_observe_cached_new_frames")
            got = cache.rebuild(new["request"], payload)
            self.assertEqual((got["t"], got["heading_rad"], got["position_in_world"]), (9, 1.5, [0.0, -1.0, 2.0]))
            self.assertEqual(got["scan"], full["request"]["Full"]["scan"])
            self.check_frames(got["frames"], rgb_of_second=False)
            kept, payload = self.snap("call_observe_cached_frames_kept")
            slot = kept["request"]["Cached"]["slot"]
            cache.rebuild({"Store": {"slot": slot, "input": store["request"]["Store"]["input"]}},
                          load("call_observe_store")[1])
            got = cache.rebuild(kept["request"], payload)
            self.assertEqual((got["t"], got["heading_rad"]), (2, 0.25))
            self.assertEqual(len(got["frames"]), 2)

    # Plugin messages: this SDK writes exactly them.

    def test_hello_and_describe_answers(self):
        hello, _ = self.snap("plugin_hello")
        _, answers = converse(Demo, [load("host_hello")[0], {"type": "describe"}])
        self.assertEqual(answers[0], hello)
        describe_ok, _ = self.snap("describe_ok")
        self.assertEqual(answers[1], describe_ok)

    def test_ok_answers(self):
        rows = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        ours = {
            "ok_plan_0": plan_output(go("approach", target_label="door", stop_after=True),
                                     usage(llm_calls=1, cache_hits=2, prompt_tokens=300, completion_tokens=40,
                                           fallback=True)),
            "ok_plan_1": plan_output(go("move_to", target_viewpoint="v4")),
            "ok_plan_2": plan_output(go("through", target_label="door", stop_after=True)),
            "ok_plan_3": plan_output(stop()),
            "ok_step_0": move("v2", "approach", [2.5, 2.0, 0.0], subgoal_done=True),
            "ok_step_1": move("v3", "move_to"),
            "ok_step_2": arrived(),
            "ok_step_3": need_plan("target_lost"),
            "ok_step_4": stop(),
            "ok_observation": observation("nyu40", [
                detection("door", 0.75, [1.0, -2.5, 0.75], [1.5, 0.25, 2.0], rotation=rows, object_id="12",
                          achieved_iou=0.5),
                detection("chair", 1.0, [-1.0, -2.5, 0.75], [1.5, 0.25, 2.0], rotation=rows)]),
            "ok_map_some": "chair",
            "ok_map_none": None,
        }
        for name, value in ours.items():
            header, _ = self.snap(name)
            self.assertEqual(written({"type": "ok", "value": value}), header, name)
        # The Rust side leaves out a null value; this SDK writes `"value": null`, which the host
        # reads the same (serde's default for an Option).
        header, _ = self.snap("ok_null")
        self.assertEqual(header, {"type": "ok"})
        _, answers = converse(Demo, [load("host_hello")[0], dict(load("create")[0], params={"p0": 1.0})])
        self.assertEqual(answers[1], {"type": "ok", "value": None})

    def test_error_and_log_messages(self):
        header, _ = self.snap("error_module")
        e = BadParameters("plugin `p`: unknown parameter `k`")
        self.assertEqual(written({"type": "error", "status": "module", "error": e.to_json()}), header)
        for name, status in [("error_panic", "panic"), ("error_bad_request", "bad_request"),
                             ("error_bad_method", "bad_method")]:
            header, _ = self.snap(name)
            self.assertEqual(written(server._error(status, header["message"])), header, name)
        header, _ = self.snap("log")
        out = io.BytesIO()
        server._out = out
        try:
            log("info", "loaded model.onnx")
        finally:
            server._out = None
        self.assertEqual(read_frame(io.BytesIO(out.getvalue()))[0], header)


if __name__ == "__main__":
    unittest.main()
