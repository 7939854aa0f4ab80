"""Per-point features of a depth (+ colour) frame, in numpy: the inputs of the example's model.

They are the local features of the onnx-detector (`plugins/onnx-detector/src/features.rs`,
columns 0-7 of its contract), computed the same way in the same float precision, so that
`train.py` and `detector.py` (and the Rust exporter, see the README) agree on them: the frame
is sampled every `stride` pixels at the cell centres, samples with depth below 0.1 m are
dropped, and each point gets

| # | name | meaning |
|---|---|---|
| 0 | `height_m` | world z minus the camera's z |
| 1 | `range_m` | distance to the camera |
| 2 | `normal_z` | z of the unit surface normal (world frame, facing the camera); 0 when unknown |
| 3 | `normal_h` | horizontal length of that normal |
| 4-6 | `r`, `g`, `b` | colour in [0, 1] (0 without colour) |
| 7 | `depth_edge` | the largest relative depth jump to a grid neighbour, capped at 1 |

Normals come from central differences over grid neighbours on the same smooth surface (the
inverse-depth step below 0.012 per pixel of spacing).
"""

import numpy as np

FEATURE_NAMES = ["height_m", "range_m", "normal_z", "normal_h", "r", "g", "b", "depth_edge"]
MIN_DEPTH_M = np.float32(0.1)


def rotation_of_quaternion(q) -> np.ndarray:
    """The 3 x 3 rotation of a unit quaternion `[i, j, k, w]` (the protocol's order)."""
    x, y, z, w = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


class FramePoints:
    """The sampled points of one frame: `features` float32 [n, 8], `points` float32 [n, 3]
    (world), `pixels` int64 [n] (row-major pixel index), `grid` (gh, gw) and `cell` [n]."""

    def __init__(self, features, points, pixels, cell, grid):
        self.features, self.points, self.pixels, self.cell, self.grid = features, points, pixels, cell, grid

    def __len__(self):
        return len(self.pixels)


def frame_points(depth, rgb, rotation, translation, vfov_rad: float, stride: int = 4) -> FramePoints:
    """Samples a frame and computes the features (see the module docs).

    `depth` float32 [h, w] (metres along the optical axis, 0 = no return), `rgb` uint8
    [h, w, 3] or None, `rotation` 3 x 3 and `translation` [3]: `world_from_camera`.
    """
    depth = np.asarray(depth, dtype=np.float32)
    h, w = depth.shape
    stride = max(1, int(stride))
    gh, gw = h // stride, w // stride
    fy = 0.5 * h / np.tan(0.5 * vfov_rad)
    fx, cx, cy = fy, 0.5 * w, 0.5 * h
    rot = np.asarray(rotation, dtype=np.float64)
    cam_pos = np.asarray(translation, dtype=np.float64)

    vs = np.arange(gh) * stride + stride // 2
    us = np.arange(gw) * stride + stride // 2
    z_grid = depth[np.ix_(vs, us)]
    valid = np.isfinite(z_grid) & (z_grid >= MIN_DEPTH_M)
    gv, gu = np.nonzero(valid)  # row-major order, as the Rust loop
    u, v, z = us[gu], vs[gv], z_grid[gv, gu]
    n = len(z)
    cell_point = np.full((gh, gw), -1, dtype=np.int64)
    cell_point[gv, gu] = np.arange(n)
    cam = np.stack([(u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, np.ones(n)], axis=1) * z.astype(np.float64)[:, None]
    world = cam @ rot.T + cam_pos
    points = world.astype(np.float32)

    # Grid neighbours (right, left, down, up) that have points: index or -1.
    def neighbour(du, dv):
        nu, nv = gu + du, gv + dv
        ok = (nu >= 0) & (nu < gw) & (nv >= 0) & (nv < gh)
        out = np.full(n, -1, dtype=np.int64)
        out[ok] = cell_point[nv[ok], nu[ok]]
        return out

    nb = {d: neighbour(*d) for d in [(1, 0), (-1, 0), (0, 1), (0, -1)]}
    limit = np.float32(0.012) * np.float32(stride)

    def near(d):
        j = nb[d]
        has = j >= 0
        zj = np.where(has, z[np.maximum(j, 0)], np.float32(1.0))
        smooth = np.abs(np.float32(1.0) / z - np.float32(1.0) / zj) < limit
        return np.where(has & smooth, j, -1)

    def span(a, b):
        """Central difference where both sides exist, one-sided where one does."""
        ia, ib = near(a), near(b)
        pa = np.where((ia >= 0)[:, None], cam[np.maximum(ia, 0)], cam)
        pb = np.where((ib >= 0)[:, None], cam[np.maximum(ib, 0)], cam)
        return pa - pb, (ia >= 0) | (ib >= 0)

    du, has_u = span((1, 0), (-1, 0))
    dv, has_v = span((0, 1), (0, -1))
    normal = np.cross(du, dv)
    norm = np.linalg.norm(normal, axis=1)
    has_n = has_u & has_v & (norm > 1e-12)
    normal = normal / np.where(has_n, norm, 1.0)[:, None]
    flip = np.einsum("ij,ij->i", normal, cam) > 0.0  # face the camera (its origin)
    normal[flip] *= -1.0
    normal = normal @ rot.T
    normal[~has_n] = 0.0

    pixels = (v * w + u).astype(np.int64)
    if rgb is not None:
        colour = np.asarray(rgb, dtype=np.uint8).reshape(h * w, 3)[pixels].astype(np.float32) / np.float32(255.0)
    else:
        colour = np.zeros((n, 3), dtype=np.float32)
    cam32 = cam_pos.astype(np.float32)
    diff = points - cam32
    rng = np.sqrt(diff[:, 0] ** 2 + diff[:, 1] ** 2 + diff[:, 2] ** 2)
    edge = np.zeros(n, dtype=np.float32)
    for j in nb.values():
        has = j >= 0
        jump = np.abs(z[np.maximum(j, 0)] - z) / z
        edge = np.maximum(edge, np.where(has, jump, np.float32(0.0)))
    edge = np.minimum(edge, np.float32(1.0))
    features = np.column_stack([
        points[:, 2] - cam32[2], rng,
        normal[:, 2].astype(np.float32), np.sqrt(normal[:, 0] ** 2 + normal[:, 1] ** 2).astype(np.float32),
        colour, edge,
    ]).astype(np.float32)
    return FramePoints(features, points, pixels, (gv * gw + gu).astype(np.int64), (gh, gw))


def protocol_frame_points(frame: dict, stride: int = 4) -> FramePoints:
    """:func:`frame_points` of a frame as the SDK hands it to `observe`."""
    iso = frame["world_from_camera"]
    return frame_points(frame["depth_m"], frame["rgb"], rotation_of_quaternion(iso["rotation"]),
                        iso["translation"], frame["vfov_rad"], stride)
