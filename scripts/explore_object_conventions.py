#!/usr/bin/env python3
"""Test the conventions of the per-view object data against the annotated scan 5q7pvUzZiYa.

The object tables of vlnbound (adapters/r2r/src/objects) estimate 3D boxes from REVERIE's 2D boxes
and NavGPT's object lists. Both come without a written convention; this script tests each
hypothesis against the VLA-3D boxes of 5q7pvUzZiYa, which are real and in the world frame of the
Matterport connectivity poses, and prints the evidence:

1. VLA-3D `object_bbox_heading`: counter-clockwise yaw of the box x axis (vs clockwise), checked
   against the 8 corners of `<scan>_objects.json`.
2. REVERIE `visible_pos` = row * 12 + step: heading 30 * step degrees, absolute, clockwise from +y
   (vs counter-clockwise, vs relative to the panorama's camera pose); rows at elevation -30/0/+30.
3. NavGPT `distance`: 3D distance from the camera to the object's centre (vs horizontal distance).
4. NavGPT `heading`: absolute, clockwise from +y, but only a rough per-sector direction; names are
   REVERIE's with `_k` added per sector, so one object is found by (name, distance).

Standard library only. Usage: python3 scripts/explore_object_conventions.py [DATA_DIR]
(DATA_DIR defaults to $VLNBOUND_DATA).
"""

import csv
import json
import math
import os
import re
import statistics
import sys

SCAN = "5q7pvUzZiYa"
FOCAL_PX = 240.0 / math.tan(math.radians(30.0))  # 640 x 480 images, vertical FOV 60 degrees


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def heading_cw_from_y(v):
    return math.degrees(math.atan2(v[0], v[1]))


def pixel_heading(view, u, v):
    """Heading (deg, clockwise from +y) of pixel (u, v) of view `view` under hypothesis 2."""
    row, step = divmod(view, 12)
    e, h = math.radians(-30 + 30 * row), math.radians(30 * step)
    fwd = [math.sin(h) * math.cos(e), math.cos(h) * math.cos(e), math.sin(e)]
    right = [math.cos(h), -math.sin(h), 0.0]
    up = [right[1] * fwd[2] - right[2] * fwd[1], right[2] * fwd[0] - right[0] * fwd[2], right[0] * fwd[1] - right[1] * fwd[0]]
    s, t = (u - 320) / FOCAL_PX, (v - 240) / FOCAL_PX
    d = [s * r - t * q + f for r, q, f in zip(right, up, fwd)]
    return heading_cw_from_y(d)


def pct(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, int(math.ceil(p / 100 * len(v))) - 1)]


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("VLNBOUND_DATA")
    if not data:
        sys.exit("usage: explore_object_conventions.py DATA_DIR (or set VLNBOUND_DATA)")
    vla_dir = os.path.join(data, "vla3d", "Matterport", SCAN)
    rows = {r["object_id"]: r for r in csv.DictReader(open(os.path.join(vla_dir, f"{SCAN}_object_result.csv")))}
    center = {k: [float(r[f"object_bbox_c{a}"]) for a in "xyz"] for k, r in rows.items()}
    reverie = json.load(open(os.path.join(data, "reverie_bbox", f"{SCAN}.json")))
    navgpt = json.load(open(os.path.join(data, "navgpt", "objects_list", f"{SCAN}.json")))
    poses = {c["image_id"]: c["pose"] for c in json.load(open(os.path.join(data, "mp3d", "connectivity", f"{SCAN}_connectivity.json")))}
    pos = {k: [p[3], p[7], p[11]] for k, p in poses.items()}

    # 1. VLA-3D heading.
    corners_json = {oid: o["bbox"] for region in json.load(open(os.path.join(vla_dir, f"{SCAN}_objects.json"))).values() for oid, o in region.items()}
    for name, sign in (("counter-clockwise", 1.0), ("clockwise", -1.0)):
        worst = []
        for oid, expected in corners_json.items():
            r = rows[oid]
            c, yaw = center[oid], sign * float(r["object_bbox_heading"])
            half = [float(r[f"object_bbox_{a}length"]) / 2 for a in "xyz"]
            ours = []
            for sx in (-1, 1):
                for sy in (-1, 1):
                    for sz in (-1, 1):
                        lx, ly = sx * half[0], sy * half[1]
                        ours.append([c[0] + lx * math.cos(yaw) - ly * math.sin(yaw), c[1] + lx * math.sin(yaw) + ly * math.cos(yaw), c[2] + sz * half[2]])
            worst.append(max(min(norm(sub(o, e)) for o in ours) for e in expected))
        print(f"1. VLA-3D heading as {name} yaw: corner error median {statistics.median(worst):.3g} m, max {max(worst):.3g} m ({len(worst)} objects)")

    # 2. REVERIE view headings.
    pose_heading = {k: heading_cw_from_y([p[2], p[6]]) for k, p in poses.items()}  # camera z axis
    hyps = {
        "absolute, clockwise from +y": lambda vp, view, u, v: pixel_heading(view, u, v),
        "absolute, counter-clockwise": lambda vp, view, u, v: -pixel_heading(view, u, v),
        "relative to the pose's camera axis": lambda vp, view, u, v: pose_heading[vp] + pixel_heading(view, u, v),
    }
    for name, fn in hyps.items():
        errs = []
        for vp, objs in reverie.items():
            for oid, o in objs.items():
                truth = heading_cw_from_y(sub(center[oid], pos[vp]))
                for view, (x, y, w, h) in zip(o["visible_pos"], o["bbox2d"]):
                    errs.append(abs(wrap_deg(fn(vp, view, x + w / 2, y + h / 2) - truth)))
        print(f"2. REVERIE box-centre heading, {name}: error median {statistics.median(errs):.1f} deg, p90 {pct(errs, 90):.1f} deg")

    # 3 and 4. NavGPT distance and heading, matched to REVERIE objects by name and distance.
    d3, dxy, head_err, sector_off, suffixed = [], [], [], [], 0
    for vp, sectors in navgpt.items():
        for k, sector in enumerate(sectors):
            for name, e in sector.items():
                m = re.match(r"^(.*?)(?:_(\d+))?$", name)
                base = m.group(1).strip()
                suffixed += m.group(2) is not None
                cands = [oid for oid, o in reverie.get(vp, {}).items() if o["name"].replace("#", " ").strip() == base and o["visible_pos"]]
                if not cands:
                    continue
                oid = min(cands, key=lambda i: abs(norm(sub(center[i], pos[vp])) - e["distance"]))
                v = sub(center[oid], pos[vp])
                d3.append(abs(norm(v) - e["distance"]))
                dxy.append(abs(norm(v[:2]) - e["distance"]))
                head_err.append(abs(wrap_deg(e["heading"] - heading_cw_from_y(v))))
                sector_off.append(abs(wrap_deg(e["heading"] - 45 * k)))
    print(f"3. NavGPT distance vs 3D camera-to-centre distance: error median {statistics.median(d3):.3f} m, p90 {pct(d3, 90):.3f} m;"
          f" vs horizontal distance: median {statistics.median(dxy):.3f} m ({len(d3)} entries)")
    print(f"4. NavGPT heading vs absolute clockwise heading of the centre: median {statistics.median(head_err):.1f} deg;"
          f" within {max(sector_off):.1f} deg of its sector's centre 45*k; {suffixed} entries carry a `_k` suffix")


if __name__ == "__main__":
    main()
