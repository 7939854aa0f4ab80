"""py-detector: a perception plugin in Python that detects objects in the sensor frames.

Per viewpoint: every frame of the turn is lifted to world points with its per-point features
(`features.py`), an ONNX point classifier (`model.onnx`, built by `train.py`) labels each
point through onnxruntime, and the points of each object class are grouped into instances by
connected components on a voxel grid; each instance becomes an upright oriented box (yaw from
the points' horizontal principal axis) scored by its points' mean probability. Labels are in
the model's vocabulary (ScanNet20), which the experiment's vocab-mapper maps to navigation words.

It needs numpy and onnxruntime: the experiment starts it with
`command = ["${VLNBOUND_PYTHON:-python3}", "detector.py"]`, the project's venv when
`scripts/setup.sh python` set it up, else the `python3` on PATH.
"""

import json
import sys
from pathlib import Path

import numpy as np
import onnxruntime as ort

HERE = Path(__file__).resolve().parent

try:
    import vlnbound_plugin  # noqa: F401
except ImportError:
    # Not installed (pip install plugins/sdk-python): the SDK of the checkout this example is in.
    sys.path.insert(0, str(HERE.parents[1] / "plugins" / "sdk-python" / "src"))

sys.path.insert(0, str(HERE))
from features import FEATURE_NAMES, protocol_frame_points  # noqa: E402
from vlnbound_plugin import Incompatible, Param, Perception, detection, log, observation, serve  # noqa: E402

CONTRACT = "vlnbound-python-detector/1"
# The 13 forward neighbours of a voxel (the other 13 are their opposites): 26-connectivity.
OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                    if (dx, dy, dz) > (0, 0, 0)], dtype=np.int64)


def load_model(path: Path, threads: int):
    """The session and its metadata; refuses a model made for other features or another
    contract, naming the file and the difference."""
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    sess = ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])
    meta = sess.get_modelmeta().custom_metadata_map
    if meta.get("vlnbound.contract") != CONTRACT:
        raise ValueError(f"{path}: contract `{meta.get('vlnbound.contract')}`, expected `{CONTRACT}`")
    features = json.loads(meta.get("vlnbound.features", "null"))
    if features != FEATURE_NAMES:
        raise ValueError(f"{path}: the model was trained on features {features}, this plugin computes {FEATURE_NAMES}")
    classes = json.loads(meta["vlnbound.classes"])
    void = set(json.loads(meta.get("vlnbound.void_classes", "[]")))
    return sess, meta["vlnbound.vocabulary"], classes, void


def components(voxels: np.ndarray) -> np.ndarray:
    """Connected-component labels (26-connectivity) of distinct integer voxels [v, 3]."""
    v = len(voxels)
    lo = voxels.min(axis=0) - 1
    dims = voxels.max(axis=0) - lo + 2
    key = lambda c: ((c[:, 0] - lo[0]) * dims[1] + (c[:, 1] - lo[1])) * dims[2] + (c[:, 2] - lo[2])  # noqa: E731
    keys = key(voxels)
    order = np.argsort(keys)
    sorted_keys = keys[order]
    pairs_a, pairs_b = [], []
    for off in OFFSETS:
        k = key(voxels + off)
        pos = np.searchsorted(sorted_keys, k)
        pos = np.minimum(pos, v - 1)
        hit = sorted_keys[pos] == k
        pairs_a.append(np.nonzero(hit)[0])
        pairs_b.append(order[pos[hit]])
    a, b = np.concatenate(pairs_a), np.concatenate(pairs_b)
    label = np.arange(v)
    while True:  # min-label propagation with pointer jumping
        m = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, m)
        np.minimum.at(new, b, m)
        new = new[new]
        if np.array_equal(new, label):
            return label
        label = new


def upright_box(points: np.ndarray):
    """Centre, size and yaw of an upright box around points [n, 3]: the horizontal axes are
    the principal axes of the points' x-y spread."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    cov = xy.T @ xy / max(1, len(xy) - 1)
    evals, evecs = np.linalg.eigh(cov)
    major = evecs[:, int(np.argmax(evals))]
    yaw = float(np.arctan2(major[1], major[0]))
    c, s = np.cos(yaw), np.sin(yaw)
    local = points[:, :2] @ np.array([[c, -s], [s, c]])  # world -> box axes
    lo, hi = local.min(axis=0), local.max(axis=0)
    mid = (lo + hi) / 2
    z0, z1 = points[:, 2].min(), points[:, 2].max()
    centre = [c * mid[0] - s * mid[1], s * mid[0] + c * mid[1], (z0 + z1) / 2]
    size = np.maximum([hi[0] - lo[0], hi[1] - lo[1], z1 - z0], 0.05)
    return centre, size.tolist(), yaw


class PyDetector(Perception):
    """Classifies the frames' points with an ONNX model and boxes each class's voxel-connected
    clusters."""

    name = "py-detector"
    version = "0.1.0"
    description = "Per-point ONNX classification of the sensor frames, voxel-connected instances, upright boxes."
    inputs = "frames"
    params = [
        Param("model", "string", "model.onnx", "The ONNX model (train.py's contract); relative to detector.py's directory."),
        Param("stride", "integer", 4, "Sample every stride-th pixel of each frame (the training data's 4)."),
        Param("min_score", "float", 0.5, "Points whose class probability is below this are dropped."),
        Param("voxel_m", "float", 0.15, "Voxel edge for grouping points into instances, metres."),
        Param("min_points", "integer", 12, "Instances with fewer points are dropped."),
        Param("max_range_m", "float", 6.0, "Points farther than this from the camera are dropped, metres."),
        Param("threads", "integer", 1, "onnxruntime intra-op threads."),
    ]

    def __init__(self, params):
        super().__init__(params)
        for key, lo in (("stride", 1), ("min_points", 1), ("threads", 1)):
            if params[key] < lo:
                raise self.bad_param(key, f"must be at least {lo}")
        if not 0.0 <= params["min_score"] <= 1.0:
            raise self.bad_param("min_score", "must be in [0, 1]")
        if params["voxel_m"] <= 0 or params["max_range_m"] <= 0:
            raise self.bad_param("voxel_m" if params["voxel_m"] <= 0 else "max_range_m", "must be positive")
        path = Path(params["model"])
        path = path if path.is_absolute() else HERE / path
        if not path.is_file():
            raise self.bad_param("model", f"{path}: no such file")
        try:
            self.session, self.vocabulary, self.classes, self.void = load_model(path, params["threads"])
        except Exception as e:  # onnxruntime's own errors, bad metadata
            raise self.bad_param("model", f"{path}: {e}" if str(path) not in str(e) else str(e)) from None
        self.memo = {}  # (scan, viewpoint) -> detections: a viewpoint's frames never change
        log("info", f"loaded {path.name}: {len(self.classes)} {self.vocabulary} classes")

    def observe(self, input):
        """The detections of one viewpoint's turn."""
        if not input["frames"]:
            raise Incompatible("plugin `py-detector`: needs sensor frames; the arm gave none (is its perception "
                               "chain reading frames?)")
        key = (input["scan"], input["viewpoint"])
        if key not in self.memo:
            if len(self.memo) >= 256:
                self.memo.pop(next(iter(self.memo)))
            self.memo[key] = self.detect(input["frames"])
        return observation(self.vocabulary, self.memo[key])

    def detect(self, frames) -> list:
        """Points of every frame -> classes -> instances -> boxes."""
        feats, pts = [], []
        for f in frames:
            fp = protocol_frame_points(f, self.config["stride"])
            near = fp.features[:, 1] <= self.config["max_range_m"]
            feats.append(fp.features[near])
            pts.append(fp.points[near])
        x = np.concatenate(feats) if feats else np.zeros((0, len(FEATURE_NAMES)), np.float32)
        if len(x) == 0:
            return []
        points = np.concatenate(pts).astype(np.float64)
        label, score = self.session.run(["label", "score"], {"features": x})
        out = []
        for c in np.unique(label):
            name = self.classes[int(c)]
            if name in self.void:
                continue
            sel = (label == c) & (score >= self.config["min_score"])
            if sel.sum() < self.config["min_points"]:
                continue
            p, s = points[sel], score[sel]
            vox = np.floor(p / self.config["voxel_m"]).astype(np.int64)
            uniq, inverse = np.unique(vox, axis=0, return_inverse=True)
            comp = components(uniq)[inverse.reshape(-1)]
            for k in np.unique(comp):
                members = comp == k
                if members.sum() < self.config["min_points"]:
                    continue
                centre, size, yaw = upright_box(p[members])
                out.append(detection(name, float(s[members].mean()), centre, size, yaw_rad=yaw))
        # Deterministic order: best first, ties by label and position.
        out.sort(key=lambda d: (-d["score"], d["label"], d["bbox"]["center"]))
        return out


if __name__ == "__main__":
    serve(PyDetector)
