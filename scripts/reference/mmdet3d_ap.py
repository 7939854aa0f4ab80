#!/usr/bin/env python3
"""Runs mmdetection3d 1.4.0's own metric code on cases written by perception-eval's tests.

Usage: mmdet3d_ap.py CASES.json OUT.json   (or --locate to check the install)

Only mmdet3d's numpy files are loaded, by path: the package __init__ imports torch and mmcv.
evaluate_semantic_instance.py does `from . import util_3d`, so both are loaded under a stub
package; indoor_eval.py imports torch, mmengine and terminaltables at the top, which get
stubs, and it is fed stub box objects whose `overlaps` is the axis-aligned IoU defined in
perception-eval (mmdet3d's own goes through mmcv's rotated-box op in float32).
"""
import importlib.util
import json
import math
import sys
import types

import numpy as np


def mmdet3d_dir():
    spec = importlib.util.find_spec("mmdet3d")  # finds the package without running it
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("mmdet3d is not installed in this interpreter")
    return spec.submodule_search_locations[0] + "/evaluation/functional"


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def load_mmdet3d():
    base = mmdet3d_dir()
    package = types.ModuleType("_mmdet3d_su")
    package.__path__ = []
    sys.modules["_mmdet3d_su"] = package
    package.util_3d = load("_mmdet3d_su.util_3d", base + "/scannet_utils/util_3d.py")
    esi = load("_mmdet3d_su.evaluate_semantic_instance", base + "/scannet_utils/evaluate_semantic_instance.py")

    torch = types.ModuleType("torch")
    torch.float32 = np.float64  # the stub keeps box corners in float64
    torch.zeros = lambda shape, dtype=None: np.zeros(shape, dtype=np.float64)
    sys.modules["torch"] = torch
    mmengine = types.ModuleType("mmengine")
    logging = types.ModuleType("mmengine.logging")
    logging.print_log = lambda *args, **kwargs: None
    mmengine.logging = logging
    sys.modules["mmengine"] = mmengine
    sys.modules["mmengine.logging"] = logging
    tables = types.ModuleType("terminaltables")

    class AsciiTable:
        def __init__(self, data):
            self.table = ""

    tables.AsciiTable = AsciiTable
    sys.modules["terminaltables"] = tables
    indoor = load("_mmdet3d_indoor_eval", base + "/indoor_eval.py")
    return esi, indoor


def aabb_iou(a, b):
    """IoU of [x1,y1,z1,x2,y2,z2,(pad)] boxes; union clamped at 1e-8 as mmdet3d does."""
    inter = 1.0
    for k in range(3):
        inter *= max(0.0, min(a[k + 3], b[k + 3]) - max(a[k], b[k]))
    va = (a[3] - a[0]) * (a[4] - a[1]) * (a[5] - a[2])
    vb = (b[3] - b[0]) * (b[4] - b[1]) * (b[5] - b[2])
    return inter / max(va + vb - inter, 1e-8)


class StubBoxes:
    def __init__(self, tensor):
        self.tensor = np.asarray(tensor, dtype=np.float64)

    def __len__(self):
        return len(self.tensor)

    def __getitem__(self, i):
        return StubBoxes(self.tensor[i])

    def new_box(self, tensor):
        return StubBoxes(tensor)

    def convert_to(self, mode):
        return self

    @staticmethod
    def overlaps(a, b):
        return np.array([[aabb_iou(x, y) for y in b.tensor] for x in a.tensor])


class StubTensor:
    def __init__(self, values, dtype):
        self.values = np.asarray(values, dtype=dtype)

    def __len__(self):
        return len(self.values)

    def numpy(self):
        return self.values


def nan_to_none(x):
    x = float(x)
    return None if math.isnan(x) else x


def instance_case(esi, case, agnostic):
    class_ids = list(case["class_ids"])
    class_names = list(case["class_names"])
    scenes = case["scenes"]
    if agnostic:
        # The documented class-agnostic mapping: every labelled GT becomes class 1 (order kept),
        # groups become void, id 0 keeps its meaning; every prediction is class 1.
        valid = set(class_ids)
        keep_zero = 0 in valid
        mapped = []
        for scene in scenes:
            ids = np.asarray(scene["gt_ids"], dtype=np.int64)
            labelled = sorted(int(i) for i in np.unique(ids) if i >= 1000 and i // 1000 in valid)
            out = np.full(len(ids), 999999, dtype=np.int64)
            out[ids == 0] = 0
            for rank, i in enumerate(labelled):
                out[ids == i] = 1000 + rank
            preds = [dict(p, label_id=1) for p in scene["preds"]]
            mapped.append({"gt_ids": out, "preds": preds})
        scenes = mapped
        class_ids = ([0] if keep_zero else []) + [1]
        class_names = (["unlabelled"] if keep_zero else []) + ["object"]
    id_to_label = {class_ids[i]: class_names[i] for i in range(len(class_ids))}
    preds, gts = [], []
    for s, scene in enumerate(scenes):
        gt_ids = np.asarray(scene["gt_ids"], dtype=np.int64)
        info = {}
        for i, p in enumerate(scene["preds"]):
            mask = np.zeros(len(gt_ids), dtype=np.int64)
            mask[np.asarray(p["mask"], dtype=np.int64)] = 1
            # The same file names as instance_seg_eval's aggregate_predictions.
            info[f"{s}_{i}"] = {"mask": mask, "label_id": int(p["label_id"]), "conf": float(p["conf"])}
        preds.append(info)
        gts.append(gt_ids)
    options = {"min_region_sizes": np.array([case["min_region_size"]])}
    avgs = esi.scannet_eval(preds, gts, options, tuple(class_ids), tuple(class_names), id_to_label)
    return {
        "ap": nan_to_none(avgs["all_ap"]),
        "ap50": nan_to_none(avgs["all_ap_50%"]),
        "ap25": nan_to_none(avgs["all_ap_25%"]),
        "classes": {
            name: {"ap": nan_to_none(v["ap"]), "ap50": nan_to_none(v["ap50%"]), "ap25": nan_to_none(v["ap25%"])}
            for name, v in avgs["classes"].items()
        },
    }


def box_case(indoor, case, agnostic):
    label2cat = {0: "object"} if agnostic else {int(k): v for k, v in zip(case["class_ids"], case["class_names"])}
    gt_annos, dt_annos = [], []
    for scene in case["scenes"]:
        pad = lambda b: list(b) + [0.0]
        gl = [0 if agnostic else g["label"] for g in scene["gt"]]
        dl = [0 if agnostic else d["label"] for d in scene["pred"]]
        gt_annos.append({
            "gt_bboxes_3d": StubBoxes(np.array([pad(g["box"]) for g in scene["gt"]]).reshape(-1, 7)),
            "gt_labels_3d": np.array(gl, dtype=np.int64),
        })
        dt_annos.append({
            "labels_3d": StubTensor(dl, np.int64),
            "bboxes_3d": StubBoxes(np.array([pad(d["box"]) for d in scene["pred"]]).reshape(-1, 7)),
            "scores_3d": StubTensor([d["score"] for d in scene["pred"]], np.float64),
        })
    ret = indoor.indoor_eval(gt_annos, dt_annos, [0.25, 0.5], label2cat)
    return {k: nan_to_none(v) for k, v in ret.items() if "_AP_" in k or k.startswith("mAP_")}


def main():
    if sys.argv[1:] == ["--locate"]:
        load_mmdet3d()
        print(f"mmdet3d evaluation files: {mmdet3d_dir()} (numpy {np.__version__})")
        return
    cases_path, out_path = sys.argv[1:3]
    esi, indoor = load_mmdet3d()
    with open(cases_path) as f:
        cases = json.load(f)["cases"]
    results = []
    with np.errstate(all="ignore"):
        import warnings

        warnings.simplefilter("ignore")
        for case in cases:
            result = {}
            if "instance" in case:
                result["instance"] = instance_case(esi, case["instance"], False)
                result["instance_agnostic"] = instance_case(esi, case["instance"], True)
            if "box" in case:
                result["box"] = box_case(indoor, case["box"], False)
                result["box_agnostic"] = box_case(indoor, case["box"], True)
            results.append(result)
    overlaps = [float(x) for x in esi.get_options()["overlaps"]]
    with open(out_path, "w") as f:
        json.dump({"overlaps": overlaps, "numpy": np.__version__, "results": results}, f)


if __name__ == "__main__":
    main()
