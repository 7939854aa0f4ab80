"""The observe slot cache: Full, Store, Cached with Kept or New frames, and bad requests."""

import struct
import unittest

import support
from vlnbound_plugin.blobs import Blob
from vlnbound_plugin.errors import BadRequest
from vlnbound_plugin.observe import MAX_CACHE_SLOTS, SlotCache

np = support.numpy


def frame_json(offset: int, depth=(0.0, 2.75), with_rgb=True):
    """A 1 x 2 frame whose blobs start at `offset`, and its bytes."""
    data = struct.pack("<2f", *depth)
    f = {"heading_rad": 0.5, "elevation_rad": -0.25,
         "world_from_camera": {"rotation": [0.0, 0.0, 0.0, 1.0], "translation": [1.0, 2.0, 1.5]},
         "width": 2, "height": 1, "vfov_rad": 1.0,
         "depth_m": {"$blob": [offset, 8], "dtype": "<f4", "shape": [1, 2]}, "rgb": None}
    if with_rgb:
        f["rgb"] = {"$blob": [offset + 8, 6], "dtype": "|u1", "shape": [1, 2, 3]}
        data += bytes([255, 0, 17, 1, 2, 3])
    return f, data


def input_json(frames, t=3):
    return {"scan": "s", "viewpoint": "v1", "t": t, "position_in_world": [1.0, 2.0, 1.5], "heading_rad": 0.5,
            "ideal": [{"id": "0", "raw_name": "door"}], "frames": frames}


def depth_values(d):
    return d.tolist()


class SlotCacheTests(unittest.TestCase):
    """With numpy where it is installed (else the same as the Blob half below)."""

    def setUp(self):
        self.np = np
        f, data = frame_json(0)
        self.frame, self.payload = f, memoryview(data).toreadonly()

    def cache(self):
        return SlotCache(self.np)

    def test_full_is_decoded_and_not_kept(self):
        c = self.cache()
        got = c.rebuild({"Full": input_json([self.frame])}, self.payload)
        self.assertEqual(depth_values(got["frames"][0]["depth_m"]), [[0.0, 2.75]])
        self.assertEqual(got["frames"][0]["rgb"].shape, (1, 2, 3))
        self.assertEqual(len(c), 0)

    def test_store_then_cached_rebuilds_the_input_with_the_new_pose(self):
        c = self.cache()
        first = c.rebuild({"Store": {"slot": 4, "input": input_json([self.frame])}}, self.payload)
        self.assertEqual(first["t"], 3)
        req = {"Cached": {"slot": 4, "t": 9, "position_in_world": [0.0, -1.0, 2.0], "heading_rad": 1.5,
                          "frames": "Kept"}}
        again = c.rebuild(req, memoryview(b""))
        self.assertEqual((again["t"], again["position_in_world"], again["heading_rad"]), (9, [0.0, -1.0, 2.0], 1.5))
        self.assertEqual(again["ideal"], [{"id": "0", "raw_name": "door"}])
        self.assertEqual(again["scan"], "s")
        # The frames are the stored ones: decoded once, still readable after their frame is gone.
        self.assertIs(again["frames"], first["frames"])
        self.assertEqual(depth_values(again["frames"][0]["depth_m"]), [[0.0, 2.75]])
        # A fresh top-level dict each time: a module that adds keys does not change the cache.
        again["mine"] = 1
        self.assertNotIn("mine", c.rebuild(req, memoryview(b"")))

    def test_cached_with_new_frames_replaces_the_slots_frames(self):
        c = self.cache()
        c.rebuild({"Store": {"slot": 1030, "input": input_json([self.frame])}}, self.payload)
        f1, d1 = frame_json(0, depth=(1.0, 1.5), with_rgb=False)
        f2, d2 = frame_json(len(d1), depth=(3.0, 4.0))
        new = {"Cached": {"slot": 1030, "t": 5, "position_in_world": [0.0, 0.0, 1.0], "heading_rad": 0.0,
                          "frames": {"New": [f1, f2]}}}
        got = c.rebuild(new, memoryview(d1 + d2).toreadonly())
        self.assertEqual([depth_values(f["depth_m"]) for f in got["frames"]], [[[1.0, 1.5]], [[3.0, 4.0]]])
        self.assertIsNone(got["frames"][0]["rgb"])
        kept = c.rebuild({"Cached": {"slot": 1030, "t": 6, "position_in_world": [0.0, 0.0, 1.0], "heading_rad": 0.0,
                                     "frames": "Kept"}}, memoryview(b""))
        self.assertEqual(len(kept["frames"]), 2)
        self.assertEqual(kept["t"], 6)

    def test_store_replaces_a_slot(self):
        c = self.cache()
        c.rebuild({"Store": {"slot": 0, "input": input_json([self.frame], t=1)}}, self.payload)
        c.rebuild({"Store": {"slot": 0, "input": input_json([], t=2)}}, memoryview(b""))
        got = c.rebuild({"Cached": {"slot": 0, "t": 7, "position_in_world": [0, 0, 0], "heading_rad": 0,
                                    "frames": "Kept"}}, memoryview(b""))
        self.assertEqual(got["frames"], [])

    def test_bad_requests_say_what_is_wrong(self):
        c = self.cache()
        cached = {"slot": 2, "t": 1, "position_in_world": [0, 0, 0], "heading_rad": 0, "frames": "Kept"}
        cases = [
            ({"Cached": cached}, "cache slot 2 is empty"),
            ({"Store": {"slot": MAX_CACHE_SLOTS, "input": input_json([])}}, "beyond"),
            ({"Store": {"slot": -1, "input": input_json([])}}, "not a slot number"),
            ({"Store": {"slot": 1}}, "Store: expected"),
            ({"Partial": {}}, "expected Full, Store or Cached"),
            ({"Full": {}, "Store": {}}, "one key"),
            ({"Full": {"scan": "s"}}, "without `viewpoint`"),
            ({"Full": input_json([{"width": 2, "height": 1, "depth_m": None, "rgb": None}])}, "`depth_m` is not"),
            ({"Full": input_json([dict(self.frame, width=3)])}, "not a 1 x 3 array"),
        ]
        for req, why in cases:
            with self.assertRaisesRegex(BadRequest, why, msg=str(req)[:80]):
                c.rebuild(req, self.payload)
        c.rebuild({"Store": {"slot": 2, "input": input_json([])}}, memoryview(b""))
        with self.assertRaisesRegex(BadRequest, "Cached frames `Some`"):
            c.rebuild({"Cached": dict(cached, frames="Some")}, memoryview(b""))
        with self.assertRaisesRegex(BadRequest, "no `t`"):
            c.rebuild({"Cached": {k: v for k, v in cached.items() if k != "t"}}, memoryview(b""))

    def test_pixels_as_json_numbers_become_arrays_too(self):
        f = dict(self.frame, depth_m=[0.5, 1.0], rgb=[1, 2, 3, 4, 5, 6])
        got = self.cache().rebuild({"Full": input_json([f])}, memoryview(b""))
        self.assertEqual(depth_values(got["frames"][0]["depth_m"]), [[0.5, 1.0]])
        self.assertEqual(got["frames"][0]["rgb"].shape, (1, 2, 3))


class SlotCacheWithoutNumpy(SlotCacheTests):
    """The same behaviour when frames decode to Blobs."""

    def setUp(self):
        super().setUp()
        self.np = None

    def test_frames_are_blobs(self):
        got = self.cache().rebuild({"Full": input_json([self.frame])}, self.payload)
        self.assertIsInstance(got["frames"][0]["depth_m"], Blob)


if __name__ == "__main__":
    unittest.main()
