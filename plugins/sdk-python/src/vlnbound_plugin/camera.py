"""Camera geometry of sensor frames (PROTOCOL.md): pinhole, principal point at the image
centre, square pixels, ``fy = fx = height / 2 / tan(vfov / 2)``; the camera looks along +z
with x right and y down; ``world_from_camera`` is a unit quaternion ``[i, j, k, w]`` and a
translation; world z is up. Pixel ``(u, v)`` has its centre at ``(u + 0.5, v + 0.5)``.

The matrix helpers are pure Python; :func:`lift_depth` needs numpy.
"""

from __future__ import annotations

import math


def intrinsics(width: int, height: int, vfov_rad: float):
    """``(fx, fy, cx, cy)`` of a frame."""
    fy = 0.5 * height / math.tan(0.5 * vfov_rad)
    return fy, fy, 0.5 * width, 0.5 * height


def frame_intrinsics(frame: dict):
    """:func:`intrinsics` of a frame dict."""
    return intrinsics(frame["width"], frame["height"], frame["vfov_rad"])


def quaternion_to_matrix(q) -> list:
    """The rotation matrix (rows) of a quaternion ``[i, j, k, w]`` (nalgebra's order),
    normalised first."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise ValueError("a zero quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def pose(frame: dict):
    """``(rotation rows, translation [x, y, z])`` of a frame's ``world_from_camera``."""
    iso = frame["world_from_camera"]
    return quaternion_to_matrix(iso["rotation"]), [float(v) for v in iso["translation"]]


def world_from_camera_matrix(frame: dict) -> list:
    """The frame's camera pose as a 4 x 4 homogeneous matrix (rows)."""
    r, t = pose(frame)
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def camera_to_world(frame: dict, point) -> list:
    """A point in the camera frame expressed in the world frame."""
    r, t = pose(frame)
    return [sum(r[i][j] * point[j] for j in range(3)) + t[i] for i in range(3)]


def pixel_ray(frame: dict, u: float, v: float) -> list:
    """The camera-frame ray through pixel ``(u, v)``'s centre, scaled to z = 1 (multiply by
    the depth to get the point)."""
    fx, fy, cx, cy = frame_intrinsics(frame)
    return [(u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1.0]


def lift_depth(frame: dict, stride: int = 1, min_depth_m: float = 0.1, np=None):
    """Back-projects a frame's depth into the world (numpy).

    Samples every ``stride``-th pixel at the cell centres (pixel ``v * stride + stride // 2``,
    as the onnx-detector does) and keeps depths of at least ``min_depth_m`` (0 is no return).
    Returns ``(points, pixels)``: ``points`` float64 ``[n, 3]`` in the world frame,
    ``pixels`` the row-major pixel indices (int64 ``[n]``) into the frame's images.
    """
    if np is None:
        import numpy as np
    h, w = int(frame["height"]), int(frame["width"])
    depth = np.asarray(frame["depth_m"], dtype=np.float32).reshape(h, w)
    stride = max(1, int(stride))
    gh, gw = h // stride, w // stride
    vs = np.arange(gh) * stride + stride // 2
    us = np.arange(gw) * stride + stride // 2
    vv, uu = np.meshgrid(vs, us, indexing="ij")
    z = depth[vv, uu]
    keep = np.isfinite(z) & (z >= np.float32(min_depth_m))
    u, v, z = uu[keep], vv[keep], z[keep].astype(np.float64)
    fx, fy, cx, cy = frame_intrinsics(frame)
    cam = np.stack([(u + 0.5 - cx) / fx * z, (v + 0.5 - cy) / fy * z, z], axis=1)
    r, t = pose(frame)
    points = cam @ np.asarray(r).T + np.asarray(t)
    return points, (v * w + u).astype(np.int64)
