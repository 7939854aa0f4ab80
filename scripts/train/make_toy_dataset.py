#!/usr/bin/env python3
"""Writes a small synthetic point-classifier dataset in the layout of the Rust exporter.

For developing and testing scripts/train/train_detector.py without the simulator. The layout
is the one the real exporter writes (see train_detector.py's docstring):

  OUT/dataset.npz   features float32 [N, F], labels int64 [N] (index into classes),
                    group int64 [N] (viewpoint index)
  OUT/dataset.json  {"feature_names", "classes", "vocabulary", "void_classes", "source"}

The data: every class is a mixture of --blobs-per-class Gaussian blobs in F dimensions (unit
covariance, centres drawn N(0, --separation^2)), so an MLP beats a linear model; each group
(viewpoint) shifts all its points by its own offset N(0, --group-shift^2), so held-out groups
are harder than held-out points; class frequencies follow a Zipf law (exponent --zipf) in a
seeded random order, so class balancing matters; each feature then gets its own scale
(10^U(-2, 2)) and offset, so standardisation matters. Everything comes from
np.random.default_rng(--seed): the same arguments write the same bytes.

Class names: "void" first, then the vocabulary's labels from the vocab-mapper tables
(plugins/vocab-mapper/data/scannet20.tsv or scannet200.tsv) when --classes is 21 or 201
(scannet20 / scannet200), else "class_000"...; void_classes are those of void, wall, floor,
ceiling present. Feature names: FEATURE_NAMES of plugins/onnx-detector/src/features.rs when
it has --features of them (so a toy model passes the plugin's metadata check), else
"toy_f00"...

Usage:
  make_toy_dataset.py --out DIR [--samples 60000] [--features 18] [--classes 21]
                      [--groups 40] [--blobs-per-class 2] [--separation 1.2]
                      [--group-shift 0.3] [--zipf 0.8] [--seed 0]
numpy only.
"""
import argparse
import json
import os
import re
import sys
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent.parent
VOID_CANDIDATES = ["void", "wall", "floor", "ceiling"]


def vocabulary_labels(vocabulary):
    """The labels of a vocab-mapper table, in file order, or None without the file."""
    path = ROOT / "plugins" / "vocab-mapper" / "data" / f"{vocabulary}.tsv"
    if not path.is_file():
        return None
    labels = []
    for line in path.read_text().splitlines():
        if not line or line.startswith("#") or line.startswith("label\t"):
            continue
        labels.append(line.split("\t")[0])
    return labels


def class_names(count):
    """(classes, vocabulary): void + the vocabulary's labels when the count fits, else generic names."""
    vocabulary, size = ("scannet20", 20) if count <= 21 else ("scannet200", 200)
    labels = vocabulary_labels(vocabulary) if count == size + 1 else None
    if labels is None or len(labels) != size or "void" in labels:
        labels = [f"class_{i:03d}" for i in range(1, count)]
    return ["void"] + labels, vocabulary


def feature_names(count):
    path = ROOT / "plugins" / "onnx-detector" / "src" / "features.rs"
    if path.is_file():
        match = re.search(r"FEATURE_NAMES\s*:\s*\[&str;[^\]]*\]\s*=\s*\[(.*?)\];", path.read_text(), re.S)
        if match:
            names = re.findall(r'"([^"]*)"', match.group(1))
            if len(names) == count:
                return names
    return [f"toy_f{i:02d}" for i in range(count)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, type=Path, help="output directory (created)")
    ap.add_argument("--samples", type=int, default=60000)
    ap.add_argument("--features", type=int, default=18)
    ap.add_argument("--classes", type=int, default=21, help="including void (21: scannet20, 201: scannet200)")
    ap.add_argument("--groups", type=int, default=40, help="viewpoints")
    ap.add_argument("--blobs-per-class", type=int, default=2)
    ap.add_argument("--separation", type=float, default=1.2, help="std of the blob centres")
    ap.add_argument("--group-shift", type=float, default=0.3, help="std of the per-group offset")
    ap.add_argument("--zipf", type=float, default=0.8, help="class frequency ~ rank^-zipf")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.samples < 1 or args.features < 1 or args.classes < 2 or args.groups < 1 or args.blobs_per_class < 1:
        sys.exit("make_toy_dataset: --samples, --features, --groups, --blobs-per-class >= 1 and --classes >= 2")

    rng = np.random.default_rng(args.seed)
    n, f, c, k = args.samples, args.features, args.classes, args.blobs_per_class
    freq = np.arange(1, c + 1, dtype=np.float64) ** -args.zipf
    freq = rng.permutation(freq)
    freq /= freq.sum()
    labels = rng.choice(c, size=n, p=freq).astype(np.int64)
    blob = rng.integers(0, k, size=n)
    group = rng.integers(0, args.groups, size=n).astype(np.int64)
    centres = rng.normal(0.0, args.separation, size=(c, k, f))
    shifts = rng.normal(0.0, args.group_shift, size=(args.groups, f))
    x = centres[labels, blob] + shifts[group] + rng.normal(0.0, 1.0, size=(n, f))
    scale = 10.0 ** rng.uniform(-2.0, 2.0, size=f)
    offset = rng.normal(0.0, 5.0, size=f) * scale
    features = (x * scale + offset).astype(np.float32)

    classes, vocabulary = class_names(c)
    meta = {
        "feature_names": feature_names(f),
        "classes": classes,
        "vocabulary": vocabulary,
        "void_classes": [name for name in VOID_CANDIDATES if name in classes],
        "source": {
            "generator": "scripts/train/make_toy_dataset.py",
            "seed": args.seed,
            "samples": n,
            "groups": args.groups,
            "blobs_per_class": k,
            "separation": args.separation,
            "group_shift": args.group_shift,
            "zipf": args.zipf,
        },
    }
    args.out.mkdir(parents=True, exist_ok=True)
    np.savez(args.out / "dataset.npz", features=features, labels=labels, group=group)
    (args.out / "dataset.json").write_text(json.dumps(meta, indent=2) + "\n")
    counts = np.bincount(labels, minlength=c)
    print(f"make_toy_dataset: {n} samples x {f} features, {c} classes ({vocabulary}), {args.groups} groups, "
          f"class counts {counts.min()}..{counts.max()} -> {args.out}")


if __name__ == "__main__":
    main()
