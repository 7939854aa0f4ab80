"""The observe slot cache: the host sends a viewpoint's ideal objects and frames once
(``Store``) and afterwards only what changes (``Cached``); :class:`SlotCache` rebuilds the
complete ``PerceptionInput`` the module sees, whatever the request was."""

from __future__ import annotations

import array
from math import prod

from .blobs import Blob, decode_blobs, numpy_or_none
from .errors import BadRequest

#: Most cache slots a host may ask for (``MAX_CACHE_SLOTS`` of the Rust SDK).
MAX_CACHE_SLOTS = 1 << 16

_INPUT_FIELDS = ("scan", "viewpoint", "t", "position_in_world", "heading_rad", "ideal", "frames")


def _one_key(value, what: str):
    """The variant and content of a serde enum with data (``{"Variant": content}``)."""
    if isinstance(value, str):
        return value, None
    if not isinstance(value, dict) or len(value) != 1:
        raise BadRequest(f"{what}: expected an object with one key, got {str(value)[:200]}")
    return next(iter(value.items()))


def _slot(value) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value:
        raise BadRequest(f"cache slot {value!r} is not a slot number")
    if value >= MAX_CACHE_SLOTS:
        raise BadRequest(f"cache slot {value} is beyond {MAX_CACHE_SLOTS}")
    return value


def _from_numbers(values, dtype, shape, np):
    """A flat list of JSON numbers as an array (numpy) or a :class:`Blob`."""
    try:
        if np is not None:
            return np.asarray(values, dtype=dtype).reshape(shape)
        data = array.array("f" if dtype == "<f4" else "B", values)
    except (TypeError, ValueError, OverflowError) as e:
        raise BadRequest(f"pixels of shape {list(shape)}: {e}") from None
    if len(data) != prod(shape):
        raise BadRequest(f"{len(data)} pixel values for shape {list(shape)}")
    return Blob(memoryview(data).cast("B"), dtype, shape)


def decode_frames(frames, payload, np=False) -> list:
    """Frames of the JSON encoding with their blobs decoded. A frame whose pixels came as plain
    JSON numbers (serde's human-readable encoding) becomes an array too where numpy is there."""
    if not isinstance(frames, list):
        raise BadRequest(f"frames: expected a list, got {type(frames).__name__}")
    if np is False:
        np = numpy_or_none()
    out = []
    for i, f in enumerate(frames):
        if not isinstance(f, dict):
            raise BadRequest(f"frame {i}: expected an object")
        f = decode_blobs(f, payload, np)
        try:
            h, w = int(f["height"]), int(f["width"])
        except (KeyError, TypeError, ValueError):
            raise BadRequest(f"frame {i}: no integer `width` and `height`") from None
        for key, dtype, shape in (("depth_m", "<f4", (h, w)), ("rgb", "|u1", (h, w, 3))):
            if isinstance(f.get(key), list):
                f[key] = _from_numbers(f[key], dtype, shape, np)
        depth = f.get("depth_m")
        if depth is None or tuple(getattr(depth, "shape", ())) != (h, w):
            raise BadRequest(f"frame {i}: `depth_m` is not a {h} x {w} array")
        rgb = f.get("rgb")
        if rgb is not None and tuple(getattr(rgb, "shape", ())) != (h, w, 3):
            raise BadRequest(f"frame {i}: `rgb` is not a {h} x {w} x 3 array")
        out.append(f)
    return out


def decode_input(value, payload, np=False) -> dict:
    """A ``PerceptionInput`` of the JSON encoding, its frames decoded."""
    if not isinstance(value, dict):
        raise BadRequest("a perception input must be an object")
    missing = [k for k in _INPUT_FIELDS if k not in value]
    if missing:
        raise BadRequest(f"a perception input without {', '.join(f'`{k}`' for k in missing)}")
    out = dict(value)
    out["frames"] = decode_frames(value["frames"], payload, np)
    return out


class SlotCache:
    """The inputs kept per slot, and the rebuild of each observe request."""

    def __init__(self, np=False):
        self._slots = {}
        self._np = numpy_or_none() if np is False else np

    def __len__(self) -> int:
        return len(self._slots)

    def rebuild(self, request, payload) -> dict:
        """The complete input of an ``ObserveRequest`` (``Full``, ``Store`` or ``Cached``).
        Returns a fresh top-level dict each time (the module may add keys to it); the lists
        inside are shared with the cache. Raises :class:`BadRequest` on a malformed request or
        a ``Cached`` of an empty slot."""
        variant, body = _one_key(request, "an observe request")
        if variant == "Full":
            return decode_input(body, payload, self._np)
        if variant == "Store":
            if not isinstance(body, dict) or "input" not in body:
                raise BadRequest("Store: expected {\"slot\", \"input\"}")
            slot = _slot(body.get("slot"))
            stored = decode_input(body["input"], payload, self._np)
            self._slots[slot] = stored
            return dict(stored)
        if variant == "Cached":
            if not isinstance(body, dict):
                raise BadRequest("Cached: expected an object")
            slot = _slot(body.get("slot"))
            stored = self._slots.get(slot)
            if stored is None:
                raise BadRequest(f"cache slot {slot} is empty")
            missing = [k for k in ("t", "position_in_world", "heading_rad", "frames") if k not in body]
            if missing:
                raise BadRequest(f"Cached: no {', '.join(f'`{k}`' for k in missing)}")
            frames, new = _one_key(body["frames"], "Cached frames")
            if frames == "New":
                stored["frames"] = decode_frames(new, payload, self._np)
            elif frames != "Kept":
                raise BadRequest(f"Cached frames `{frames}`: expected \"Kept\" or {{\"New\": [...]}}")
            # The slot keeps the latest visit, as the Rust SDK's does.
            for k in ("t", "position_in_world", "heading_rad"):
                stored[k] = body[k]
            return dict(stored)
        raise BadRequest(f"observe request `{variant}`: expected Full, Store or Cached")
