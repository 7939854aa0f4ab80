"""Binary blobs: pixel arrays in a frame's payload, referred to from the header as
``{"$blob": [offset, length], "dtype": "<f4", "shape": [h, w]}``.

With numpy installed a blob decodes to a zero-copy, read-only ``numpy.ndarray`` of its dtype
and shape; without numpy to a :class:`Blob` (the bytes as a ``memoryview`` plus dtype and
shape). Set ``VLNBOUND_PLUGIN_NUMPY=0`` to get :class:`Blob` even where numpy is installed.
"""

from __future__ import annotations

import os
import sys
from math import prod

from .errors import BadRequest

# dtype string -> (struct format for memoryview.cast, item size); little-endian or byte types
# only, which is what the protocol sends.
_FORMATS = {
    "|u1": ("B", 1), "<u1": ("B", 1), "|i1": ("b", 1), "<i1": ("b", 1), "|b1": ("?", 1),
    "<i2": ("h", 2), "<u2": ("H", 2), "<f2": ("e", 2),
    "<i4": ("i", 4), "<u4": ("I", 4), "<f4": ("f", 4),
    "<i8": ("q", 8), "<u8": ("Q", 8), "<f8": ("d", 8),
}


def numpy_or_none():
    """The numpy module if it is importable and not switched off, else ``None``."""
    if os.environ.get("VLNBOUND_PLUGIN_NUMPY", "1") == "0":
        return None
    try:
        import numpy
    except ImportError:
        return None
    return numpy


class Blob:
    """A blob without numpy: ``data`` (a read-only ``memoryview`` of the payload's bytes),
    ``dtype`` (a NumPy type string) and ``shape`` (a tuple, C order)."""

    __slots__ = ("data", "dtype", "shape")

    def __init__(self, data, dtype: str, shape):
        self.data = memoryview(data)
        self.dtype = dtype
        self.shape = tuple(int(s) for s in shape)

    def view(self) -> memoryview:
        """The values as a typed, shaped ``memoryview`` (``view()[row, col]``); needs a
        little-endian machine for multi-byte types, as every vlnbound host is."""
        fmt, _ = _FORMATS[self.dtype]
        if sys.byteorder != "little" and fmt not in "Bb?":
            raise ValueError(f"a {self.dtype} blob on a big-endian machine: install numpy")
        return self.data.cast("B").cast(fmt, self.shape) if self.shape else self.data.cast(fmt)

    def tolist(self):
        """The values as nested lists (slow for images: use numpy there)."""
        return self.view().tolist()

    def __len__(self) -> int:
        return self.shape[0] if self.shape else 0

    def __repr__(self) -> str:
        return f"Blob(dtype={self.dtype!r}, shape={self.shape!r}, bytes={self.data.nbytes})"


def is_blob_ref(value) -> bool:
    """Whether a JSON value is a blob reference."""
    return isinstance(value, dict) and "$blob" in value


def decode_blob(ref: dict, payload, np=False):
    """The array a blob reference points at in ``payload``. ``np`` is the numpy module to use,
    ``None`` for a :class:`Blob`, or ``False`` (the default) for :func:`numpy_or_none`. Raises
    :class:`BadRequest` when the reference is malformed or lies outside the payload."""
    if np is False:
        np = numpy_or_none()
    try:
        offset, length = (int(x) for x in ref["$blob"])
        dtype = str(ref["dtype"])
        shape = tuple(int(s) for s in ref["shape"])
    except (KeyError, TypeError, ValueError):
        raise BadRequest(f"a malformed blob reference: {ref!r}") from None
    if offset < 0 or length < 0 or offset + length > len(payload):
        raise BadRequest(f"blob [{offset}, {length}] lies outside the payload of {len(payload)} bytes")
    count = prod(shape)
    if np is not None:
        try:
            itemsize = np.dtype(dtype).itemsize
        except TypeError:
            raise BadRequest(f"blob dtype `{dtype}` is not a NumPy type string") from None
        if count * itemsize != length:
            raise BadRequest(f"blob of {length} bytes does not hold {dtype} of shape {list(shape)}")
        return np.frombuffer(payload, dtype=dtype, count=count, offset=offset).reshape(shape)
    if dtype not in _FORMATS:
        raise BadRequest(f"blob dtype `{dtype}` is not one this SDK decodes without numpy")
    if count * _FORMATS[dtype][1] != length:
        raise BadRequest(f"blob of {length} bytes does not hold {dtype} of shape {list(shape)}")
    return Blob(memoryview(payload)[offset:offset + length], dtype, shape)


def decode_blobs(value, payload, np=False):
    """``value`` (decoded header JSON) with every blob reference replaced by its array."""
    if np is False:
        np = numpy_or_none()
    if isinstance(value, dict):
        if is_blob_ref(value):
            return decode_blob(value, payload, np)
        return {k: decode_blobs(v, payload, np) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_blobs(v, payload, np) for v in value]
    return value


class PayloadBuilder:
    """Collects arrays into one payload, handing out their blob references (the host side's
    job; the SDK uses it in :mod:`vlnbound_plugin.testing`)."""

    def __init__(self):
        self._parts = []
        self._size = 0

    def add(self, data, dtype: str = None, shape=None) -> dict:
        """Appends an array (numpy, :class:`Blob`, or bytes with ``dtype`` and ``shape``) and
        returns its reference. Offsets are aligned to 8 bytes, so views need no copy."""
        if isinstance(data, Blob):
            data, dtype, shape = data.data, data.dtype, data.shape
        elif hasattr(data, "dtype") and hasattr(data, "tobytes"):  # numpy
            dtype = dtype or data.dtype.str
            shape = list(data.shape) if shape is None else shape
            data = data.astype(dtype, copy=False).tobytes(order="C")
        if dtype is None or shape is None:
            raise ValueError("raw bytes need a dtype and a shape")
        pad = (-self._size) % 8
        if pad:
            self._parts.append(b"\0" * pad)
            self._size += pad
        raw = bytes(data)
        ref = {"$blob": [self._size, len(raw)], "dtype": dtype, "shape": [int(s) for s in shape]}
        self._parts.append(raw)
        self._size += len(raw)
        return ref

    def payload(self) -> bytes:
        """The payload so far."""
        return b"".join(self._parts)


def encode_blobs(value, builder: PayloadBuilder):
    """``value`` with every numpy array (of more than 0 dimensions) or :class:`Blob` replaced
    by a blob reference into ``builder``'s payload; the inverse of :func:`decode_blobs`."""
    if isinstance(value, Blob) or (hasattr(value, "dtype") and getattr(value, "ndim", 0) > 0):
        return builder.add(value)
    if isinstance(value, dict):
        return {k: encode_blobs(v, builder) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [encode_blobs(v, builder) for v in value]
    return value
