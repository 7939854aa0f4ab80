"""Frames: round trips, the end of the stream, truncation, limits, and header checks."""

import io
import struct
import unittest

import support  # noqa: F401  (the in-tree SDK on sys.path)
from vlnbound_plugin.errors import ProtocolError
from vlnbound_plugin.framing import MAX_HEADER_BYTES, decode_header, encode_header, read_frame, write_frame


def frames_of(data: bytes) -> list:
    """Every frame of a byte string."""
    stream, out = io.BytesIO(data), []
    while True:
        f = read_frame(stream)
        if f is None:
            return out
        out.append((f[0], bytes(f[1])))


class FramingTests(unittest.TestCase):
    def test_frames_round_trip_with_and_without_payload(self):
        buf = io.BytesIO()
        write_frame(buf, {"type": "hello", "protocol": 1, "n": [1, 2.5, None, "é"]})
        write_frame(buf, {"type": "call", "method": "observe"}, b"\x00\x01\x02" * 1000)
        write_frame(buf, {"type": "shutdown"}, b"")
        got = frames_of(buf.getvalue())
        self.assertEqual(got, [
            ({"type": "hello", "protocol": 1, "n": [1, 2.5, None, "é"]}, b""),
            ({"type": "call", "method": "observe"}, b"\x00\x01\x02" * 1000),
            ({"type": "shutdown"}, b""),
        ])

    def test_the_prefix_is_two_little_endian_u32(self):
        buf = io.BytesIO()
        write_frame(buf, {"type": "x"}, b"abc")
        data = buf.getvalue()
        header = b'{"type":"x"}'
        self.assertEqual(data, struct.pack("<II", len(header), 3) + header + b"abc")

    def test_end_of_stream_between_frames_is_none_and_inside_is_an_error(self):
        self.assertIsNone(read_frame(io.BytesIO(b"")))
        buf = io.BytesIO()
        write_frame(buf, {"type": "x"}, b"abcdef")
        data = buf.getvalue()
        for cut in (3, 8, 12, len(data) - 1):
            with self.assertRaises(ProtocolError, msg=f"cut at {cut}"):
                read_frame(io.BytesIO(data[:cut]))

    def test_lengths_beyond_the_limits_are_protocol_errors(self):
        with self.assertRaisesRegex(ProtocolError, "header of"):
            read_frame(io.BytesIO(struct.pack("<II", MAX_HEADER_BYTES + 1, 0)))
        with self.assertRaisesRegex(ProtocolError, "payload of"):
            read_frame(io.BytesIO(struct.pack("<II", 2, (2 << 30) + 1) + b"{}"))

    def test_a_header_must_be_an_object_with_a_string_type(self):
        for raw, why in [(b"[1]", "not a JSON object"), (b'{"t": 1}', "string `type`"),
                         (b'{"type": 3}', "string `type`"), (b"{nope", "not UTF-8 JSON"),
                         (b"\xff\xfe", "not UTF-8 JSON")]:
            with self.assertRaisesRegex(ProtocolError, why):
                decode_header(raw)

    def test_payload_views_are_read_only(self):
        buf = io.BytesIO()
        write_frame(buf, {"type": "x"}, b"abcd")
        _, payload = read_frame(io.BytesIO(buf.getvalue()))
        self.assertTrue(payload.readonly)
        with self.assertRaises(TypeError):
            payload[0] = 1

    def test_non_finite_numbers_are_refused_and_numpy_values_encoded(self):
        with self.assertRaises(ValueError):
            encode_header({"type": "ok", "value": float("nan")})
        if support.numpy is not None:
            np = support.numpy
            raw = encode_header({"type": "ok", "value": [np.float32(0.5), np.arange(3), np.int64(7)]})
            self.assertEqual(decode_header(raw)["value"], [0.5, [0, 1, 2], 7])


if __name__ == "__main__":
    unittest.main()
