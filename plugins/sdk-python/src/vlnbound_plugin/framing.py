"""Frames of the process protocol: ``u32le header_len, u32le payload_len, header, payload``.

The header is one JSON object (UTF-8) with a string ``"type"``; the payload is binary data the
header refers to through blobs (:mod:`vlnbound_plugin.blobs`). Limits follow PROTOCOL.md.
"""

from __future__ import annotations

import json
import struct

from .errors import ProtocolError

#: Largest header either side accepts, bytes.
MAX_HEADER_BYTES = 256 << 20
#: Largest payload either side accepts, bytes.
MAX_PAYLOAD_BYTES = 2 << 30

_PREFIX = struct.Struct("<II")


def _read_exactly(stream, n: int, what: str, before: int = 0) -> bytearray:
    """Reads exactly ``n`` bytes into a fresh buffer (``readinto``: no intermediate copies of a
    payload of megabytes); ``before`` bytes of the item were read already (for the message)."""
    buf = bytearray(n)
    view = memoryview(buf)
    got = 0
    while got < n:
        k = stream.readinto(view[got:])
        if not k:
            raise ProtocolError(f"the stream ended inside a frame ({what}: {before + got} of {before + n} bytes)")
        got += k
    return buf


def read_frame(stream):
    """Reads one frame from a binary stream: ``(header: dict, payload: memoryview)``, or ``None``
    at the end of the stream between frames. The payload view is read-only, so arrays made from
    it cannot be changed behind the SDK's slot cache."""
    first = stream.read(1)
    if not first:
        return None
    prefix = bytes(first) + bytes(_read_exactly(stream, _PREFIX.size - 1, "prefix", 1))
    header_len, payload_len = _PREFIX.unpack(prefix)
    if header_len > MAX_HEADER_BYTES:
        raise ProtocolError(f"a header of {header_len} bytes (at most {MAX_HEADER_BYTES})")
    if payload_len > MAX_PAYLOAD_BYTES:
        raise ProtocolError(f"a payload of {payload_len} bytes (at most {MAX_PAYLOAD_BYTES})")
    raw = _read_exactly(stream, header_len, "header")
    payload = memoryview(_read_exactly(stream, payload_len, "payload")).toreadonly()
    return decode_header(raw), payload


def decode_header(raw) -> dict:
    """Parses header bytes: a JSON object with a string ``"type"``, else :class:`ProtocolError`."""
    try:
        header = json.loads(bytes(raw).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise ProtocolError(f"a header that is not UTF-8 JSON: {e}") from None
    if not isinstance(header, dict):
        raise ProtocolError(f"a header that is not a JSON object: {type(header).__name__}")
    if not isinstance(header.get("type"), str):
        raise ProtocolError("a header without a string `type`")
    return header


def encode_header(header: dict) -> bytes:
    """Serializes a header: compact JSON, numpy values converted, NaN and infinity refused
    (``ValueError``: JSON has no such numbers and the host would refuse them)."""
    return json.dumps(header, separators=(",", ":"), allow_nan=False, default=_to_json).encode("utf-8")


def _to_json(value):
    """``json.dumps`` fallback: numpy scalars and arrays, tuples-in-disguise, sets."""
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return value.tolist()
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    raise TypeError(f"a {type(value).__name__} is not JSON: {value!r}")


def write_frame(stream, header: dict, payload=b"") -> None:
    """Writes one frame and flushes. ``header`` is a dict (encoded here) or ready bytes."""
    raw = header if isinstance(header, (bytes, bytearray)) else encode_header(header)
    if len(raw) > MAX_HEADER_BYTES or len(payload) > MAX_PAYLOAD_BYTES:
        raise ValueError("a frame beyond the protocol's limits")
    stream.write(_PREFIX.pack(len(raw), len(payload)))
    stream.write(raw)
    if len(payload):
        stream.write(payload)
    stream.flush()
