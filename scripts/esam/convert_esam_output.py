#!/usr/bin/env python3
"""Converts ESAM's per-scene predictions into esam-replay's JSON recordings (one per scan).

ESAM (xuxw98/ESAM, `oneformer3d/mixformer3d.py`, `predict`) leaves its results on the data
sample of each scene: `pred_bbox`, an (N, 6) array of axis-aligned boxes (x1, y1, z1, x2, y2, z2)
in the scene's metres, and `pred_pts_seg` with `instance_labels` (N,) (indices into the
model's instance classes), `instance_scores` (N,) and `pts_instance_mask` ([one (N, P) bool
array], over the scene's points). ESAM writes none of it to disk; save it per scene, e.g. in a
hook or after `model.test_step`:

    s = data_sample
    np.savez(f"{out}/{scene}.npz", pred_bbox=s.pred_bbox,
             instance_labels=s.pred_pts_seg.instance_labels,
             instance_scores=s.pred_pts_seg.instance_scores)

Each scene file (`<scenes>/<scene>.npz`, or with --allow-pickle a `.npy` / `.pkl` dict, such as
`data_sample.to_dict()` with tensors turned to numpy) holds, at the top level or under
`pred_pts_seg`:

- boxes: `pred_bbox`, (N, 6) corners as ESAM writes them, or (N, 7+) mmdet3d boxes
  (x, y, z, dx, dy, dz, yaw, ...): then --box-origin says whether (x, y, z) is the box centre or
  the bottom centre (mmdet3d's DepthInstance3DBoxes), and a nonzero yaw is refused unless
  --rotated envelope (the axis-aligned box around the rotated one);
- scores: `instance_scores` or `scores` (N,), in [0, 1];
- labels: `instance_labels` or `labels` (N,), indices into --classes;
- optional `instance` (N,) integer ids, written as each detection's `instance`;
- optional, with --with-points: `points` (P, 3+) and `pts_instance_mask` (N, P) bool (or a list
  holding one such array, as ESAM keeps it): up to --max-points points per detection.

The mapping CSV has a header `scene,scan,viewpoint` and one row per scene: the Matterport scan
and R2R viewpoint the scene was reconstructed at (several scenes may share a viewpoint; their
detections are concatenated in CSV order). Scene files the CSV does not name are ignored.

Coordinates must end up in the scan's Matterport world frame (z up, metres), the frame of
R2R's connectivity graphs. --habitat-to-matterport maps Habitat's y-up frame onto it:
(x, y, z)_mp = (x, -z, y)_habitat. --transform M.json applies any 4x4 row-major matrix
(after the Habitat mapping, if both are given); boxes become the axis-aligned box around their
eight transformed corners, exact for axis permutations and flips.

Output: `<out>/<scan>.json` in the format `vlnbound-detections/1` (plugins/esam-replay/README.md),
viewpoints in sorted order. Every problem is reported with the scene file and the row, and
nothing is written unless every scene converts.

Usage:
    convert_esam_output.py --scenes DIR --mapping scenes.csv --classes scannet18 --out DIR
    convert_esam_output.py ... --classes classes.txt --vocabulary scannet200 --habitat-to-matterport

Needs Python 3.11 and numpy only.
"""
import argparse
import csv
import json
import math
import pickle
import sys
from pathlib import Path

import numpy as np

FORMAT = "vlnbound-detections/1"

# ESAM's class-aware ScanNet configs (configs/ESAM/ESAM_online_scannet.py): the instance
# classes are class_names[2:] (wall and floor are stuff); `showercurtrain` is mmdet3d's spelling.
SCANNET18 = [
    "cabinet", "bed", "chair", "sofa", "table", "door", "window", "bookshelf", "picture",
    "counter", "desk", "curtain", "refrigerator", "showercurtrain", "toilet", "sink", "bathtub",
    "otherfurniture",
]
PRESETS = {"scannet18": (SCANNET18, "scannet20"), "agnostic": (["object"], "scannet200")}

HABITAT_TO_MATTERPORT = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=np.float64)


class ConversionError(Exception):
    """A problem with the input, naming the file and the item."""


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", type=Path, required=True, help="directory of per-scene prediction files")
    p.add_argument("--mapping", type=Path, required=True, help="CSV with header scene,scan,viewpoint")
    p.add_argument("--out", type=Path, required=True, help="directory for <scan>.json (created)")
    p.add_argument("--classes", required=True,
                   help="label names: a preset (scannet18, agnostic), a text file (one per line) or a JSON list")
    p.add_argument("--vocabulary", help="vocabulary of the class names (default: the preset's, else scannet200)")
    p.add_argument("--box-origin", choices=["center", "bottom"],
                   help="for (N, 7+) boxes: whether (x, y, z) is the centre or the bottom centre")
    p.add_argument("--rotated", choices=["error", "envelope"], default="error",
                   help="(N, 7+) boxes with a nonzero yaw: refuse them, or take the axis-aligned envelope")
    p.add_argument("--habitat-to-matterport", action="store_true", help="map Habitat's y-up frame to z-up")
    p.add_argument("--transform", type=Path, help="JSON 4x4 row-major matrix applied to boxes and points")
    p.add_argument("--with-points", action="store_true", help="write each detection's point mask")
    p.add_argument("--max-points", type=int, default=256, help="points kept per detection (evenly spaced)")
    p.add_argument("--allow-pickle", action="store_true", help="also read .npy/.pkl dicts (only trusted files)")
    p.add_argument("--source", help="free text written as the recording's `source`")
    return p.parse_args(argv)


def load_classes(spec, vocabulary):
    if spec in PRESETS:
        names, default_vocab = PRESETS[spec]
        return names, vocabulary or default_vocab
    path = Path(spec)
    if not path.is_file():
        raise ConversionError(f"--classes {spec}: neither a preset ({', '.join(PRESETS)}) nor a file")
    text = path.read_text(encoding="utf-8")
    if text.lstrip().startswith("["):
        names = json.loads(text)
        if not all(isinstance(n, str) for n in names):
            raise ConversionError(f"{path}: the JSON list must hold strings")
    else:
        names = [line.strip() for line in text.splitlines() if line.strip()]
    return names, vocabulary or "scannet200"


def load_mapping(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows or [c.strip() for c in rows[0]] != ["scene", "scan", "viewpoint"]:
        raise ConversionError(f"{path}: line 1: the header must be scene,scan,viewpoint")
    mapping, seen = [], set()
    for line, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != 3 or not all(c.strip() for c in row):
            raise ConversionError(f"{path}: line {line}: expected scene,scan,viewpoint, got {row}")
        scene, scan, viewpoint = (c.strip() for c in row)
        if scene in seen:
            raise ConversionError(f"{path}: line {line}: scene `{scene}` is mapped twice")
        seen.add(scene)
        mapping.append((scene, scan, viewpoint))
    return mapping


def to_numpy(value):
    if isinstance(value, (list, tuple)) and len(value) == 1:
        value = value[0]  # ESAM keeps pts_instance_mask as a one-element list
    if hasattr(value, "detach"):  # a torch tensor in a pickle
        value = value.detach().cpu().numpy()
    return np.asarray(value)


def load_scene(scenes_dir, scene, allow_pickle):
    for suffix in [".npz", ".npy", ".pkl"]:
        path = scenes_dir / f"{scene}{suffix}"
        if not path.is_file():
            continue
        if suffix != ".npz" and not allow_pickle:
            raise ConversionError(f"{path}: a pickled file; pass --allow-pickle to read it (trusted files only)")
        try:
            if suffix == ".npz":
                with np.load(path, allow_pickle=False) as z:
                    data = {k: z[k] for k in z.files}
            elif suffix == ".npy":
                data = np.load(path, allow_pickle=True).item()
            else:
                with open(path, "rb") as f:
                    data = pickle.load(f)
        except Exception as e:  # numpy, zipfile and pickle raise many kinds
            raise ConversionError(f"{path}: cannot read: {e}") from e
        if not isinstance(data, dict):
            raise ConversionError(f"{path}: expected a dict of arrays, got {type(data).__name__}")
        seg = data.get("pred_pts_seg") or {}
        if not isinstance(seg, dict):
            if not hasattr(seg, "to_dict"):
                raise ConversionError(f"{path}: `pred_pts_seg` is a {type(seg).__name__}, not a dict")
            seg = seg.to_dict()
        flat = dict(seg)
        flat.update({k: v for k, v in data.items() if k != "pred_pts_seg"})
        return path, flat
    raise ConversionError(f"scene `{scene}`: no {scene}.npz (or .npy/.pkl) in {scenes_dir}")


def pick(path, data, names, n=None):
    for name in names:
        if name in data:
            a = to_numpy(data[name])
            if a.ndim != 1 or (n is not None and a.shape[0] != n):
                raise ConversionError(f"{path}: array `{name}`: shape {list(a.shape)}, expected [{n}]")
            return name, a
    raise ConversionError(f"{path}: none of the arrays {', '.join(names)} (found: {', '.join(sorted(data))})")


def corners_of(path, boxes, args):
    if boxes.ndim != 2 or boxes.shape[1] < 6:
        raise ConversionError(f"{path}: array `pred_bbox`: shape {list(boxes.shape)}, expected [N, 6] or [N, 7+]")
    boxes = boxes.astype(np.float64)
    if boxes.shape[1] == 6:
        return boxes
    if args.box_origin is None:
        raise ConversionError(f"{path}: array `pred_bbox` has {boxes.shape[1]} columns (x, y, z, dx, dy, dz, yaw):"
                              " say --box-origin center or bottom")
    center, size, yaw = boxes[:, 0:3].copy(), boxes[:, 3:6], boxes[:, 6]
    if args.box_origin == "bottom":
        center[:, 2] += size[:, 2] / 2
    rotated = np.flatnonzero(np.abs(np.sin(yaw)) > 1e-9)
    if len(rotated) and args.rotated == "error":
        raise ConversionError(f"{path}: array `pred_bbox` row {rotated[0]}: yaw {yaw[rotated[0]]} is not 0;"
                              " pass --rotated envelope for the axis-aligned box around it")
    c, s = np.abs(np.cos(yaw)), np.abs(np.sin(yaw))
    half = np.stack([c * size[:, 0] + s * size[:, 1], s * size[:, 0] + c * size[:, 1], size[:, 2]], axis=1) / 2
    return np.concatenate([center - half, center + half], axis=1)


def transform_boxes(corners, matrix):
    if matrix is None:
        return corners
    lo, hi = corners[:, :3], corners[:, 3:]
    picks = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    eight = np.stack([np.where(picks[:, a][None, :] == 0, lo[:, a][:, None], hi[:, a][:, None]) for a in range(3)], -1)
    moved = eight @ matrix[:3, :3].T + matrix[:3, 3]
    return np.concatenate([moved.min(axis=1), moved.max(axis=1)], axis=1)


def scene_detections(path, data, classes, args, matrix):
    if "pred_bbox" not in data:
        raise ConversionError(f"{path}: no array `pred_bbox` (found: {', '.join(sorted(data))})")
    corners = corners_of(path, to_numpy(data["pred_bbox"]), args)
    n = corners.shape[0]
    score_name, scores = pick(path, data, ["instance_scores", "scores"], n)
    label_name, labels = pick(path, data, ["instance_labels", "labels"], n)
    instance = pick(path, data, ["instance"], n)[1] if "instance" in data else None
    corners = transform_boxes(corners, matrix)
    masks = points = None
    if args.with_points:
        if "points" not in data or "pts_instance_mask" not in data:
            raise ConversionError(f"{path}: --with-points needs arrays `points` and `pts_instance_mask`")
        points, masks = to_numpy(data["points"])[:, :3].astype(np.float64), to_numpy(data["pts_instance_mask"])
        if masks.shape != (n, points.shape[0]):
            raise ConversionError(f"{path}: array `pts_instance_mask`: shape {list(masks.shape)},"
                                  f" expected [{n}, {points.shape[0]}]")
        if matrix is not None:
            points = points @ matrix[:3, :3].T + matrix[:3, 3]
    out = []
    for i in range(n):
        b = corners[i]
        if not np.all(np.isfinite(b)):
            raise ConversionError(f"{path}: array `pred_bbox` row {i}: not finite: {b.tolist()}")
        if np.any(b[3:] < b[:3]):
            raise ConversionError(f"{path}: array `pred_bbox` row {i}: a max corner below the min: {b.tolist()}")
        score = float(scores[i])
        if not (math.isfinite(score) and 0.0 <= score <= 1.0):
            raise ConversionError(f"{path}: array `{score_name}` row {i}: score {score} is not in [0, 1]")
        label = int(labels[i])
        if not 0 <= label < len(classes):
            raise ConversionError(f"{path}: array `{label_name}` row {i}: index {label} outside the"
                                  f" {len(classes)} classes")
        d = {"label": classes[label], "score": score, "bbox": [float(v) for v in b]}
        if instance is not None:
            d["instance"] = int(instance[i])
        if masks is not None:
            mine = points[np.asarray(masks[i], dtype=bool)]
            step = max(1, math.ceil(len(mine) / max(1, args.max_points)))
            d["points"] = [[float(v) for v in p] for p in mine[::step][: args.max_points]]
        out.append(d)
    return out


def convert(args):
    classes, vocabulary = load_classes(args.classes, args.vocabulary)
    matrix = HABITAT_TO_MATTERPORT.copy() if args.habitat_to_matterport else None
    if args.transform is not None:
        m = np.asarray(json.loads(args.transform.read_text(encoding="utf-8")), dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ConversionError(f"{args.transform}: expected a finite 4x4 matrix, got shape {list(m.shape)}")
        matrix = m if matrix is None else m @ matrix
    scans = {}
    for scene, scan, viewpoint in load_mapping(args.mapping):
        path, data = load_scene(args.scenes, scene, args.allow_pickle)
        scans.setdefault(scan, {}).setdefault(viewpoint, []).extend(
            scene_detections(path, data, classes, args, matrix))
    args.out.mkdir(parents=True, exist_ok=True)
    for scan, viewpoints in sorted(scans.items()):
        doc = {"format": FORMAT, "vocabulary": vocabulary}
        if args.source:
            doc["source"] = args.source
        doc["viewpoints"] = {vp: viewpoints[vp] for vp in sorted(viewpoints)}
        target = args.out / f"{scan}.json"
        tmp = target.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
        tmp.replace(target)
    total = sum(len(d) for v in scans.values() for d in v.values())
    print(f"wrote {len(scans)} scans, {total} detections to {args.out}", file=sys.stderr)


def main(argv=None):
    args = parse_args(argv)
    try:
        convert(args)
    except ConversionError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
