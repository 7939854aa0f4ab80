#!/usr/bin/env python3
"""Derive the per-category object sizes of the synthetic world from annotated 3D boxes.

Reads the VLA-3D object boxes of the Matterport scan 5q7pvUzZiYa and of the ScanNet scene
scene0010_01 (both in the data directory, see the data README), and the Matterport category
mapping, and writes `adapters/synth/data/category_sizes.json`, which the synthetic world embeds.

For every synthetic category (a Matterport raw label) it records, over the boxes whose raw label is
one of the category's source labels: the number of samples, and the 25th percentile, median and
75th percentile of the box's long horizontal side (`length_m`), short horizontal side (`depth_m`)
and height (`height_m`). Categories without any sample fall back to a documented prior
(`"source": "prior"`); so does any dimension whose measured median is more than a factor 1.6 from
the prior (annotation boxes that merge several items or cover only part of one), and the entry says so.

Usage: python3 scripts/derive_synth_sizes.py [DATA_DIR] [OUT_JSON]
DATA_DIR defaults to $VLNBOUND_DATA; OUT_JSON to adapters/synth/data/category_sizes.json.
"""

import csv
import json
import os
import statistics
import sys
from pathlib import Path

MP_SCAN = "5q7pvUzZiYa"
SCANNET_SCENE = "scene0010_01"

# Synthetic category (a Matterport raw label) -> source labels per dataset, and a prior
# (length, depth, height in metres: long horizontal side, short horizontal side, height) used when
# there is no sample. Priors are typical retail dimensions of the item.
CATALOGUE = {
    "door": ({"mp": ["door"]}, (0.90, 0.17, 2.10)),
    "bed": ({"mp": ["bed"]}, (2.05, 1.60, 0.60)),
    "nightstand": ({"mp": ["nightstand"]}, (0.50, 0.40, 0.55)),
    "wardrobe": ({}, (1.20, 0.60, 2.00)),
    "dresser": ({"mp": ["dresser"]}, (1.20, 0.50, 0.85)),
    "lamp": ({"mp": ["lamp", "table lamp"]}, (0.30, 0.30, 0.50)),
    "picture": ({"mp": ["picture"]}, (0.80, 0.04, 0.80)),
    "mirror": ({"mp": ["mirror"]}, (0.60, 0.04, 0.80)),
    "plant": ({"mp": ["plant"]}, (0.40, 0.40, 0.80)),
    "chair": ({"mp": ["chair"]}, (0.50, 0.50, 0.90)),
    "sofa chair": ({"mp": ["sofa chair", "armchair"]}, (0.85, 0.80, 0.85)),
    "couch": ({"mp": ["couch", "sofa"]}, (2.10, 0.90, 0.80)),
    "coffee table": ({"mp": ["coffee table"]}, (1.10, 0.60, 0.45)),
    "tv": ({"mp": ["tv"]}, (1.20, 0.10, 0.70)),
    "tv stand": ({"mp": ["tv stand"]}, (1.60, 0.45, 0.50)),
    "bookshelf": ({"mp": ["bookshelf", "shelf", "shelving", "storage shelving"], "scannet": ["shelf"]}, (0.90, 0.35, 1.80)),
    "desk": ({"mp": ["desk"], "scannet": ["desk"]}, (1.40, 0.70, 0.75)),
    "office chair": ({"scannet": ["chair"]}, (0.65, 0.65, 1.00)),
    "monitor": ({"scannet": ["monitor"]}, (0.55, 0.18, 0.40)),
    "file cabinet": ({"scannet": ["file cabinet"]}, (0.45, 0.60, 0.70)),
    "toilet": ({"mp": ["toilet"]}, (0.70, 0.40, 0.60)),
    "vanity": ({"mp": ["vanity", "bath cabinet"]}, (0.90, 0.50, 0.85)),
    "sink": ({"mp": ["sink", "washbasin"]}, (0.55, 0.45, 0.18)),
    "bathtub": ({"mp": ["bathtub"]}, (1.70, 0.75, 0.55)),
    "towel": ({"mp": ["towel"]}, (0.50, 0.08, 0.70)),
    "refrigerator": ({"mp": ["refrigerator", "fridge"]}, (0.75, 0.70, 1.80)),
    "stove": ({"mp": ["stove", "oven"]}, (0.75, 0.65, 0.90)),
    "kitchen counter": ({"mp": ["kitchen counter", "countertop"]}, (2.00, 0.62, 0.92)),
    "kitchen cabinet": ({"mp": ["kitchen cabinet"]}, (1.60, 0.35, 0.70)),
    "microwave": ({"mp": ["microwave"]}, (0.50, 0.38, 0.30)),
    "kitchen island": ({"mp": ["kitchen island"]}, (1.80, 0.90, 0.92)),
    "stool": ({"mp": ["stool"]}, (0.40, 0.40, 0.65)),
    "trashcan": ({"mp": ["trashcan"], "scannet": ["trash can"]}, (0.40, 0.35, 0.45)),
    "dining table": ({"mp": ["dining table"]}, (1.80, 0.90, 0.75)),
    "dining chair": ({"mp": ["chair"]}, (0.50, 0.50, 0.90)),
    "cabinet": ({"mp": ["cabinet"]}, (1.40, 0.45, 0.85)),
    "bench": ({"mp": ["bench"]}, (1.20, 0.40, 0.45)),
    "coat rack": ({}, (0.50, 0.50, 1.75)),
    "stair": ({"mp": ["stair"]}, (2.60, 1.00, 2.60)),
    "railing": ({"mp": ["railing", "handrail", "banister"]}, (2.40, 0.08, 1.00)),
}

# A measured median further than this factor from the prior (either way) is an annotation artefact
# for our use (a box spanning several items, a countertop slab without its cabinet, an oven front):
# that dimension falls back to the prior and the entry says so.
PLAUSIBLE_FACTOR = 1.6

def percentile(sorted_vals, q):
    """Linear-interpolation percentile of a sorted list (q in [0, 1])."""
    if len(sorted_vals) == 1:
        return sorted_vals[0]
    pos = q * (len(sorted_vals) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(sorted_vals) - 1)
    frac = pos - lo
    return sorted_vals[lo] * (1 - frac) + sorted_vals[hi] * frac


def read_boxes(path):
    """(raw_label, (length, depth, height)) per row of a VLA-3D object_result.csv."""
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            x = float(row["object_bbox_xlength"])
            y = float(row["object_bbox_ylength"])
            z = float(row["object_bbox_zlength"])
            out.append((row["raw_label"].strip(), (max(x, y), min(x, y), z)))
    return out


def read_mapping(path):
    """raw_category -> (mpcat40, nyu40class) from matterport_category_mappings.tsv."""
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            out[row["raw_category"].strip()] = (row["mpcat40"].strip(), row["nyu40class"].strip())
    return out


def stats(values):
    v = sorted(values)
    return {
        "p25": round(percentile(v, 0.25), 3),
        "median": round(statistics.median(v), 3),
        "p75": round(percentile(v, 0.75), 3),
    }


def prior_stats(value):
    return {"p25": round(value * 0.9, 3), "median": round(value, 3), "p75": round(value * 1.1, 3)}


def main():
    data = Path(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("VLNBOUND_DATA", ""))
    if not str(data) or not data.is_dir():
        sys.exit("error: pass the data directory or set VLNBOUND_DATA")
    out_path = Path(sys.argv[2] if len(sys.argv) > 2 else Path(__file__).resolve().parent.parent / "adapters/synth/data/category_sizes.json")
    mp_csv = data / "vla3d/Matterport" / MP_SCAN / f"{MP_SCAN}_object_result.csv"
    sn_csv = data / "vla3d/Scannet" / SCANNET_SCENE / f"{SCANNET_SCENE}_object_result.csv"
    boxes = {"mp": read_boxes(mp_csv), "scannet": read_boxes(sn_csv)}
    source_names = {"mp": f"vla3d/Matterport/{MP_SCAN}", "scannet": f"vla3d/Scannet/{SCANNET_SCENE}"}
    mapping = read_mapping(data / "labels/matterport_category_mappings.tsv")

    categories = {}
    for name in sorted(CATALOGUE):
        sources, prior = CATALOGUE[name]
        if name not in mapping:
            sys.exit(f"error: synthetic category `{name}` is not a raw label of matterport_category_mappings.tsv")
        mpcat40, nyu40 = mapping[name]
        samples = []
        used = []
        for ds, labels in sorted(sources.items()):
            for label in labels:
                got = [dims for raw, dims in boxes[ds] if raw == label]
                if got:
                    used.append(f"{source_names[ds]}:{label} x{len(got)}")
                samples.extend(got)
        entry = {"mpcat40": mpcat40, "nyu40": nyu40 or None, "samples": len(samples), "measured_from": used}
        if samples:
            entry["source"] = "measured"
            fallback = []
            for k, (key, p) in enumerate(zip(("length_m", "depth_m", "height_m"), prior)):
                st = stats([s[k] for s in samples])
                if not (p / PLAUSIBLE_FACTOR <= st["median"] <= p * PLAUSIBLE_FACTOR):
                    fallback.append(f"{key} median {st['median']} vs prior {p}")
                    st = prior_stats(p)
                entry[key] = st
            if fallback:
                entry["source"] = "measured, partly prior"
                entry["note"] = "prior used for implausible measured medians: " + "; ".join(fallback)
        else:
            entry["source"] = "prior"
            entry["length_m"] = prior_stats(prior[0])
            entry["depth_m"] = prior_stats(prior[1])
            entry["height_m"] = prior_stats(prior[2])
        categories[name] = entry

    doc = {
        "about": "Per-category box sizes of the synthetic world (metres): long horizontal side, short "
        "horizontal side, height. Written by scripts/derive_synth_sizes.py; do not edit by hand.",
        "sources": [source_names["mp"] + f"/{MP_SCAN}_object_result.csv", source_names["scannet"] + f"/{SCANNET_SCENE}_object_result.csv", "labels/matterport_category_mappings.tsv"],
        "categories": categories,
    }
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
    print(f"wrote {out_path}: {len(categories)} categories, "
          f"{sum(1 for c in categories.values() if c['source'] != 'prior')} measured")


if __name__ == "__main__":
    main()
