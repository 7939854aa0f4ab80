"""Blobs: decoding with numpy (zero-copy arrays) and without (Blob), bad references, and the
encode/decode round trip the test host uses."""

import os
import struct
import unittest
from unittest import mock

import support
from vlnbound_plugin.blobs import Blob, PayloadBuilder, decode_blob, decode_blobs, encode_blobs, numpy_or_none
from vlnbound_plugin.errors import BadRequest

np = support.numpy
PAYLOAD = memoryview(struct.pack("<3f", 0.0, 2.75, -1.5) + bytes([255, 0, 17, 1, 2, 3])).toreadonly()
DEPTH = {"$blob": [0, 12], "dtype": "<f4", "shape": [1, 3]}
RGB = {"$blob": [12, 6], "dtype": "|u1", "shape": [1, 2, 3]}


class WithoutNumpy(unittest.TestCase):
    def test_a_blob_is_bytes_with_dtype_and_shape(self):
        b = decode_blob(DEPTH, PAYLOAD, np=None)
        self.assertIsInstance(b, Blob)
        self.assertEqual((b.dtype, b.shape, b.data.nbytes), ("<f4", (1, 3), 12))
        self.assertEqual(b.tolist(), [[0.0, 2.75, -1.5]])
        self.assertEqual(b.view()[0, 1], 2.75)
        rgb = decode_blob(RGB, PAYLOAD, np=None)
        self.assertEqual(rgb.tolist(), [[[255, 0, 17], [1, 2, 3]]])
        self.assertTrue(rgb.data.readonly)

    def test_nested_references_are_replaced_and_the_rest_kept(self):
        v = decode_blobs({"a": [DEPTH, {"rgb": RGB, "n": 1}], "s": "x", "z": None}, PAYLOAD, np=None)
        self.assertIsInstance(v["a"][0], Blob)
        self.assertEqual(v["a"][1]["rgb"].shape, (1, 2, 3))
        self.assertEqual((v["a"][1]["n"], v["s"], v["z"]), (1, "x", None))

    def test_the_switch_turns_numpy_off(self):
        with mock.patch.dict(os.environ, {"VLNBOUND_PLUGIN_NUMPY": "0"}):
            self.assertIsNone(numpy_or_none())
            self.assertIsInstance(decode_blobs(DEPTH, PAYLOAD), Blob)

    def test_bad_references_are_bad_requests(self):
        bad = [
            ({"$blob": [8, 16], "dtype": "<f4", "shape": [1, 4]}, "outside the payload"),
            ({"$blob": [0, 12], "dtype": "<f4", "shape": [2, 3]}, "does not hold"),
            ({"$blob": [0, 12], "dtype": "<c16", "shape": [1]}, "not one this SDK decodes"),
            ({"$blob": "x", "dtype": "<f4", "shape": [1]}, "malformed"),
            ({"$blob": [0, 4], "shape": [1]}, "malformed"),
            ({"$blob": [-1, 4], "dtype": "<f4", "shape": [1]}, "outside"),
        ]
        for ref, why in bad:
            with self.assertRaisesRegex(BadRequest, why, msg=str(ref)):
                decode_blob(ref, PAYLOAD, np=None)


@unittest.skipIf(np is None, "numpy is not installed")
class WithNumpy(unittest.TestCase):
    def test_a_blob_is_a_zero_copy_read_only_array(self):
        a = decode_blob(DEPTH, PAYLOAD, np=np)
        self.assertEqual((a.dtype, a.shape), (np.dtype("<f4"), (1, 3)))
        self.assertEqual(a.tolist(), [[0.0, 2.75, -1.5]])
        self.assertFalse(a.flags.writeable)
        self.assertTrue(np.shares_memory(a, np.frombuffer(PAYLOAD, dtype=np.uint8)))
        rgb = decode_blob(RGB, PAYLOAD, np=np)
        self.assertEqual((rgb.dtype, rgb.shape), (np.dtype(np.uint8), (1, 2, 3)))
        self.assertEqual(rgb[0, 0].tolist(), [255, 0, 17])

    def test_numpy_is_the_default_when_installed(self):
        with mock.patch.dict(os.environ, {"VLNBOUND_PLUGIN_NUMPY": "1"}):
            self.assertIsInstance(decode_blobs([DEPTH], PAYLOAD)[0], np.ndarray)

    def test_bad_references_are_bad_requests_too(self):
        with self.assertRaisesRegex(BadRequest, "does not hold"):
            decode_blob({"$blob": [0, 12], "dtype": "<f8", "shape": [3]}, PAYLOAD, np=np)
        with self.assertRaisesRegex(BadRequest, "not a NumPy type"):
            decode_blob({"$blob": [0, 12], "dtype": "nonsense", "shape": [3]}, PAYLOAD, np=np)

    def test_encode_then_decode_gives_the_arrays_back(self):
        depth = np.linspace(0, 5, 12, dtype=np.float32).reshape(3, 4)
        rgb = np.arange(36, dtype=np.uint8).reshape(3, 4, 3)
        builder = PayloadBuilder()
        value = encode_blobs({"frames": [{"depth_m": depth, "rgb": rgb, "w": 4}], "t": 1}, builder)
        self.assertEqual(value["frames"][0]["depth_m"]["dtype"], "<f4")
        self.assertEqual(value["frames"][0]["rgb"]["$blob"][0] % 8, 0)  # aligned
        payload = memoryview(builder.payload()).toreadonly()
        back = decode_blobs(value, payload, np=np)
        np.testing.assert_array_equal(back["frames"][0]["depth_m"], depth)
        np.testing.assert_array_equal(back["frames"][0]["rgb"], rgb)
        # And the same bytes read without numpy.
        blob = decode_blobs(value, payload, np=None)["frames"][0]["depth_m"]
        self.assertEqual(blob.tolist(), depth.tolist())


if __name__ == "__main__":
    unittest.main()
