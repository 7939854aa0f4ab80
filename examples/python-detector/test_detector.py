"""Tests of the example detector: the model file, the feature parity with the Rust exporter
(when vlnbound's binaries are built), the grouping, and the plugin through the protocol.
Run with `$VLNBOUND_PYTHON -m unittest discover -s examples/python-detector` (numpy and
onnxruntime needed)."""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
import detector  # noqa: E402  (puts the SDK on the path if it is not installed)
from features import FEATURE_NAMES, frame_points  # noqa: E402
from vlnbound_plugin.testing import PluginError, PluginProcess, frame, perception_input  # noqa: E402

BIN = Path(os.environ.get("VLNBOUND_BIN", REPO / "target" / "release" / "vlnbound"))
# The Rust feature exporter built beside that binary (`cargo build --workspace --all-targets`).
EXPORTER = Path(os.environ.get("VLNBOUND_EXPORTER", BIN.parent / "examples" / "training_data"))


def quaternion(m) -> list:
    """`[i, j, k, w]` of a rotation matrix (Shepperd's method)."""
    t = m[0, 0] + m[1, 1] + m[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        return [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
    q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
    q[i], q[j], q[k] = 0.25 * s, (m[j, i] + m[i, j]) / s, (m[k, i] + m[i, k]) / s
    return q


def render(seed: int, houses: int, out: Path):
    """A turn rendered by `vlnbound sensor render` (the house's first viewpoint)."""
    subprocess.run([str(BIN), "sensor", "render", "--seed", str(seed), "--houses", str(houses), "--out", str(out)],
                   check=True, capture_output=True)
    return np.load(out / "turn.npz")


def protocol_frames(turn) -> list:
    """The frames of a rendered turn as the host sends them."""
    n, h, w = turn["depth_m"].shape
    vfov = 2 * math.atan(0.5 * h / turn["intrinsics"][1, 1])
    frames = []
    for i in range(n):
        m = turn["world_from_camera"][i]
        f = frame(turn["depth_m"][i], turn["rgb"][i], vfov_rad=vfov, rotation=quaternion(m[:3, :3]),
                  translation=m[:3, 3].tolist(), heading_rad=float(turn["heading_elevation_rad"][i, 0]))
        frames.append(f)
    return frames


class ModelTests(unittest.TestCase):
    def test_the_model_is_small_and_follows_the_contract(self):
        import onnx

        path = HERE / "model.onnx"
        self.assertLess(path.stat().st_size, 1 << 20)
        model = onnx.load(str(path))
        self.assertEqual([o.version for o in model.opset_import if o.domain in ("", "ai.onnx")], [17])
        ops = {n.op_type for n in model.graph.node}
        self.assertTrue({"ArgMax", "ReduceMax"} <= ops, ops)
        sess, vocabulary, classes, void = detector.load_model(path, 1)
        self.assertEqual(vocabulary, "scannet20")
        self.assertEqual(classes[0], "void")
        self.assertTrue({"wall", "floor"} <= void)
        label, score = sess.run(["label", "score"], {"features": np.zeros((3, len(FEATURE_NAMES)), np.float32)})
        self.assertEqual((label.dtype, score.dtype, label.shape), (np.int64, np.float32, (3,)))


class GroupingTests(unittest.TestCase):
    def test_components_join_26_neighbours_only(self):
        vox = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [5, 0, 0], [6, 0, 0], [9, 9, 9]])
        label = detector.components(vox)
        self.assertEqual(len({label[0], label[1], label[2]}), 1)
        self.assertEqual(label[3], label[4])
        self.assertEqual(len(set(label.tolist())), 3)

    def test_upright_boxes_follow_the_points_principal_axis(self):
        rng = np.random.default_rng(0)
        local = rng.uniform([-1.0, -0.25, 0.0], [1.0, 0.25, 0.8], (500, 3))
        yaw = 0.6
        c, s = math.cos(yaw), math.sin(yaw)
        pts = local.copy()
        pts[:, 0], pts[:, 1] = c * local[:, 0] - s * local[:, 1] + 3.0, s * local[:, 0] + c * local[:, 1] - 1.0
        centre, size, got = detector.upright_box(pts)
        self.assertGreater(math.cos(2 * (got - yaw)), 0.99)  # the axis (either direction) within 4 degrees
        self.assertTrue(np.allclose(centre, [3.0, -1.0, 0.4], atol=0.05))
        self.assertTrue(np.allclose(size, [2.0, 0.5, 0.8], atol=0.1), size)


@unittest.skipUnless(BIN.is_file() and EXPORTER.is_file(), "needs target/release/vlnbound and the training_data example")
class FeatureParityTests(unittest.TestCase):
    def test_features_equal_the_rust_exporters(self):
        for seed in (9002, 77):
            with tempfile.TemporaryDirectory() as tmp:
                tmp = Path(tmp)
                subprocess.run([str(EXPORTER), "--seed", str(seed), "--houses", "1", "--viewpoints", "1",
                                "--vocabulary", "scannet20", "--view", "single", "--out", str(tmp / "data")],
                               check=True, capture_output=True, cwd=REPO)
                turn = render(seed, 1, tmp / "turn")
                # The exporter's single-view frame: its seeded LCG's first draw.
                rng = ((seed ^ 0x5EED) * 6364136223846793005 + 1442695040888963407) % (1 << 64)
                f = (rng >> 33) % turn["depth_m"].shape[0]
                vfov = 2 * math.atan(0.5 * turn["depth_m"].shape[1] / turn["intrinsics"][1, 1])
                m = turn["world_from_camera"][f]
                ours = frame_points(turn["depth_m"][f], turn["rgb"][f], m[:3, :3], m[:3, 3], vfov, 4).features
                theirs = np.load(tmp / "data" / "dataset.npz")["features"][:, : len(FEATURE_NAMES)]
                meta = json.loads((tmp / "data" / "dataset.json").read_text())
                self.assertEqual(meta["feature_names"][: len(FEATURE_NAMES)], FEATURE_NAMES)
                np.testing.assert_array_equal(ours, theirs)


class ProtocolTests(unittest.TestCase):
    def plugin(self):
        return PluginProcess([sys.executable, str(HERE / "detector.py")])

    def test_describe_create_and_refusals(self):
        with self.plugin() as p:
            d = p.describe()
            self.assertEqual((d["kind"], d["manifest"]["name"], d["manifest"]["inputs"]), ("perception", "py-detector", "frames"))
            with self.assertRaises(PluginError) as e:
                p.create({"model": "missing.onnx"})
            self.assertEqual(e.exception.kind, "BadParameters")
            self.assertIn("parameter `model`", e.exception.message)
            p.create({})
            with self.assertRaises(PluginError) as e:
                p.observe(perception_input())
            self.assertEqual(e.exception.kind, "Incompatible")
            # A bare wall two metres ahead: no objects.
            wall = frame(np.full((120, 160), 2.0, np.float32), np.full((120, 160, 3), 200, np.uint8))
            self.assertEqual(p.observe(perception_input(frames=[wall]))["detections"], [])
        self.assertEqual(p.proc.returncode, 0)

    @unittest.skipUnless(BIN.is_file(), "needs target/release/vlnbound to render a turn")
    def test_a_rendered_turn_gives_proper_boxes_in_the_models_vocabulary(self):
        with tempfile.TemporaryDirectory() as tmp:
            turn = render(7, 5, Path(tmp))
        meta = json.loads(bytes(turn["meta_json"]))
        inp = perception_input(frames=protocol_frames(turn), position=meta["position_in_world"])
        with self.plugin() as p:
            p.create({})
            out = p.observe(inp)
            self.assertEqual(p.observe(inp), out)  # the same viewpoint again: the same answer
        self.assertEqual(out["vocabulary"], "scannet20")
        _, _, classes, void = detector.load_model(HERE / "model.onnx", 1)
        self.assertTrue(out["detections"])
        for d in out["detections"]:
            self.assertIn(d["label"], set(classes) - void)
            self.assertTrue(0.0 <= d["score"] <= 1.0)
            self.assertTrue(all(s > 0 for s in d["bbox"]["size"]))
            self.assertLess(math.dist(d["bbox"]["center"], meta["position_in_world"]), 10.0)
        labels = {d["label"] for d in out["detections"]}
        self.assertTrue({"bed", "sofa"} <= labels, labels)  # the first house's first viewpoint shows both


if __name__ == "__main__":
    unittest.main()
