"""Helpers: the JSON shapes of the Rust types, boxes, and the camera geometry of frames."""

import math
import unittest

import support
from vlnbound_plugin import (arrived, box_from_yaw, detection, go, ideal_detection, move, need_plan, observation,
                             plan_output, stop, usage)
from vlnbound_plugin.camera import (camera_to_world, intrinsics, lift_depth, pixel_ray, quaternion_to_matrix,
                                    world_from_camera_matrix)
from vlnbound_plugin.testing import frame, scene_object

np = support.numpy
# The sensor's first frame of a turn (heading 0): camera z along world +y, camera y (down) along
# world -z; as a quaternion [i, j, k, w] that is a rotation of -90 degrees about x.
LEVEL = [-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)]


def close(a, b, tol=1e-9):
    return all(abs(x - y) <= tol for x, y in zip(a, b))


class ShapesTests(unittest.TestCase):
    def test_decisions_and_outputs(self):
        self.assertEqual(go("move_to", target_viewpoint="v4"), {"Go": {
            "skill": "move_to", "target_label": None, "target_viewpoint": "v4", "stop_after": False}})
        self.assertEqual(stop(), "Stop")
        out = plan_output(go("approach", target_label="door", stop_after=True), {"llm_calls": 1, "fallback": True})
        self.assertEqual(out["usage"], {"llm_calls": 1, "cache_hits": 0, "prompt_tokens": 0, "completion_tokens": 0,
                                        "fallback": True})
        self.assertEqual(plan_output(stop())["usage"], usage())
        with self.assertRaisesRegex(ValueError, "unknown fields"):
            plan_output(stop(), {"tokens": 3})
        with self.assertRaisesRegex(ValueError, "skill `walk`"):
            go("walk")
        with self.assertRaisesRegex(ValueError, "decision"):
            plan_output({"decision": "Stop"})

    def test_navigator_outputs(self):
        self.assertEqual(move("v2", "approach", (2.5, 2, 0), subgoal_done=True), {"Move": {
            "to": "v2", "skill": "approach", "target_point": [2.5, 2.0, 0.0], "subgoal_done": True}})
        self.assertEqual(move("v3", "move_to")["Move"]["target_point"], None)
        self.assertEqual(arrived(), "Arrived")
        self.assertEqual(need_plan("target_lost"), {"NeedPlan": "target_lost"})
        with self.assertRaisesRegex(ValueError, "plan reason"):
            need_plan("lost")

    def test_boxes_and_detections(self):
        b = box_from_yaw([1, -2.5, 0.75], [1.5, 0.25, 2], math.pi / 2)
        self.assertTrue(close(b["rotation"][0], [0, -1, 0]) and close(b["rotation"][1], [1, 0, 0]))
        self.assertEqual(b["center"], [1.0, -2.5, 0.75])
        d = detection("chair", 0.75, [0, 0, 0.5], [0.5, 0.5, 1.0], object_id=12)
        self.assertEqual(set(d), {"object_id", "label", "score", "bbox", "achieved_iou"})
        self.assertEqual((d["object_id"], d["achieved_iou"]), ("12", None))
        rows = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        self.assertEqual(detection("door", 1, [0, 0, 0], [1, 1, 1], rotation=rows)["bbox"]["rotation"], rows)
        with self.assertRaisesRegex(ValueError, "3 rows"):
            detection("door", 1, [0, 0, 0], [1, 1, 1], rotation=[[1, 0, 0]])
        obj = scene_object("7", "sliding door", [1, 2, 1])
        self.assertEqual(ideal_detection(obj), {"object_id": "7", "label": "sliding door", "score": 1.0,
                                                "bbox": obj["bbox"], "achieved_iou": None})
        self.assertEqual(observation("nyu40", [d]), {"vocabulary": "nyu40", "detections": [d]})


class CameraTests(unittest.TestCase):
    def test_intrinsics_follow_the_protocol(self):
        fx, fy, cx, cy = intrinsics(160, 120, 2 * math.atan(60 / 80))
        self.assertTrue(close([fx, fy, cx, cy], [80, 80, 80, 60]))

    def test_quaternions_are_i_j_k_w(self):
        self.assertTrue(close(sum(quaternion_to_matrix([0, 0, 0, 1]), []), [1, 0, 0, 0, 1, 0, 0, 0, 1]))
        # [0.5, 0.5, 0.5, 0.5]: a third of a turn about (1, 1, 1): x -> y -> z -> x.
        self.assertTrue(close(sum(quaternion_to_matrix([0.5, 0.5, 0.5, 0.5]), []), [0, 0, 1, 1, 0, 0, 0, 1, 0]))
        r = quaternion_to_matrix(LEVEL)
        self.assertTrue(close([row[2] for row in r], [0, 1, 0]))  # optical axis along world +y
        self.assertTrue(close([row[1] for row in r], [0, 0, -1]))  # image down is world down
        with self.assertRaises(ValueError):
            quaternion_to_matrix([0, 0, 0, 0])

    def test_a_pixel_lifts_along_its_ray(self):
        f = {"width": 4, "height": 2, "vfov_rad": 2 * math.atan(1.0), "world_from_camera":
             {"rotation": LEVEL, "translation": [1.0, 2.0, 1.5]}}
        ray = pixel_ray(f, 3, 1)  # fy = 1: the centre of pixel (3, 1) is (1.5, 0.5) from the centre
        self.assertTrue(close(ray, [1.5, 0.5, 1.0]))
        p = camera_to_world(f, [r * 2.0 for r in ray])
        self.assertTrue(close(p, [1.0 + 3.0, 2.0 + 2.0, 1.5 - 1.0]))
        self.assertEqual(world_from_camera_matrix(f)[3], [0.0, 0.0, 0.0, 1.0])

    @unittest.skipIf(np is None, "numpy is not installed")
    def test_lift_depth_samples_cell_centres_and_drops_no_returns(self):
        depth = np.full((4, 6), 2.0, dtype=np.float32)
        depth[0, 1] = 0.0  # no return
        f = frame(depth, vfov_rad=2 * math.atan(1.0), rotation=LEVEL, translation=(1.0, 2.0, 1.5))
        points, pixels = lift_depth(f, stride=1)
        self.assertEqual(points.shape, (23, 3))
        self.assertNotIn(1, pixels.tolist())
        self.assertTrue(np.allclose(points[:, 1], 4.0))  # every point 2 m ahead along +y
        i = pixels.tolist().index(2 * 6 + 3)  # pixel (u=3, v=2): just below and right of the centre
        self.assertTrue(np.allclose(points[i], [1.0 + 0.5 * 2 / 2, 4.0, 1.5 - 0.5 * 2 / 2]))
        pts2, px2 = lift_depth(f, stride=2)
        self.assertEqual(px2.tolist(), [1 * 6 + 1, 1 * 6 + 3, 1 * 6 + 5, 3 * 6 + 1, 3 * 6 + 3, 3 * 6 + 5])
        self.assertEqual(pts2.shape, (6, 3))


if __name__ == "__main__":
    unittest.main()
