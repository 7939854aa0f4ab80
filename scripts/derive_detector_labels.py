#!/usr/bin/env python3
"""Derives models/onnx-detector/synth_labels.tsv: the class of each synthetic-house object
(its raw name) in the two detector vocabularies, from the label tables of the data directory.

- scannet200: the raw name when ScanNet200 (ESAM's list) has it, else the ScanNet200 name of
  the same object written differently (OVERRIDES_200, checked to be ScanNet200 names).
- scannet20: the object's NYU40 class in Matterport's category mapping when that class is one
  of the ScanNet20 names (`refridgerator` spelled as ScanNet20 does), else `void`: ScanNet20
  has no class for it (dresser, lamp, tv, ...), as in ScanNet's benchmark.
Structure (wall, floor, ceiling) is in both vocabularies as the sensor's structural classes.

Usage: python3 scripts/derive_detector_labels.py $VLNBOUND_DATA
"""
import csv
import json
import re
import sys
from pathlib import Path

OVERRIDES_200 = {
    "dining chair": "chair",
    "kitchen island": "kitchen counter",
    "railing": "rail",
    "stair": "stairs",
    "trashcan": "trash can",
    "vanity": "bathroom vanity",
}
NYU40_TO_S20 = {"refridgerator": "refrigerator"}


def main():
    data = Path(sys.argv[1])
    root = Path(__file__).resolve().parent.parent
    labels = json.loads((data / "labels/label_lists.json").read_text())
    s200 = labels["scannet200_esam"]["classes"]
    s20 = labels["scannet_seg20_mmdet3d_esam"]["classes"]
    nyu40 = {}
    with open(data / "labels/matterport_category_mappings.tsv") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            nyu40.setdefault(row["raw_category"].replace("_", " ").strip(), row["nyu40class"])
    catalog = (root / "adapters/synth/src/catalog.rs").read_text()
    raws = sorted(set(re.findall(r'"([a-z][a-z ]*)"', catalog)))
    rows = []
    for raw in raws:
        n200 = raw if raw in s200 else OVERRIDES_200.get(raw)
        if n200 is None or n200 not in s200:
            sys.exit(f"{raw}: no ScanNet200 name (add it to OVERRIDES_200)")
        cls = NYU40_TO_S20.get(nyu40.get(raw, ""), nyu40.get(raw, ""))
        n20 = cls if cls in s20 else "void"
        rows.append((raw, n200, n20))
    for s in ("wall", "floor", "ceiling"):
        rows.append((s, s if s in s200 else "void", s if s in s20 else "void"))
    out = root / "models/onnx-detector/synth_labels.tsv"
    with open(out, "w") as f:
        f.write("# Derived by scripts/derive_detector_labels.py from the label tables; do not edit by hand.\n")
        f.write("raw\tscannet200\tscannet20\n")
        for r in rows:
            f.write("\t".join(r) + "\n")
    print(f"wrote {out} ({len(rows)} rows)")


if __name__ == "__main__":
    main()
