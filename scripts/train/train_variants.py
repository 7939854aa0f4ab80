#!/usr/bin/env python3
"""Builds the onnx-detector variants of models/onnx-detector/variants.toml: training data
(the Rust exporter), training (train_detector.py), the held-out measurement (`vlnbound
perception measure`), each variant's card with its metrics, and TABLE_I.md.

    eval "$(bash scripts/setup.sh ort python)"
    cargo build --release --workspace --examples
    $VLNBOUND_PYTHON scripts/train/train_variants.py                 # every variant
    $VLNBOUND_PYTHON scripts/train/train_variants.py --only esam-mini-sv300
    $VLNBOUND_PYTHON scripts/train/train_variants.py --check esam-mini-sv300 --out-dir /tmp/x

--check NAME re-trains one variant into --out-dir (the committed files stay untouched),
measures it with the card's small `check` protocol and prints a JSON comparison with the
committed card: the re-training test runs this and asserts the stated tolerance.

Binaries come from --bin-dir (default target/release): `examples/training_data`, `vlnbound`
and `libvlnbound_onnx_detector.so`. Data sets are cached under target/detector-data by their
settings and the sources that make them (DATA_SOURCES). Everything is deterministic: the exporter and the trainer are seeded, the trainer
runs single-threaded.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models/onnx-detector"
TOLERANCE = 0.03  # absolute, on AP@25, AP@50, AP and instance IoU (fractions)


def run(cmd, **kw):
    """Runs a step; its output goes to stderr, so stdout holds only this script's result."""
    print("+", " ".join(str(c) for c in cmd), file=sys.stderr, flush=True)
    kw.setdefault("stdout", sys.stderr)
    return subprocess.run([str(c) for c in cmd], check=True, cwd=ROOT, **kw)


# The sources a data set depends on besides its settings: a change to any of them (a feature,
# the labels) makes a new data set instead of reusing a stale one.
DATA_SOURCES = ["plugins/onnx-detector/src/features.rs", "plugins/onnx-detector/src/grid.rs",
                "plugins/onnx-detector/examples/training_data.rs", "models/onnx-detector/synth_labels.tsv"]


def dataset(name, spec, bins, data_root):
    h = hashlib.sha256(json.dumps(spec, sort_keys=True).encode())
    for src in DATA_SOURCES:
        h.update((ROOT / src).read_bytes())
    key = h.hexdigest()[:12]
    out = data_root / f"{name}-{key}"
    if (out / "dataset.json").is_file() and (out / "dataset.npz").is_file():
        return out
    cmd = [bins / "examples/training_data", "--out", out, "--vocabulary", spec["vocabulary"], "--view", spec["view"],
           "--seed", spec["seed"], "--houses", spec["houses"], "--viewpoints", spec["viewpoints"]]
    if "points_per_frame" in spec:
        cmd += ["--points-per-frame", spec["points_per_frame"]]
    run(cmd)
    return out


def train(v, data, onnx, card, card_md, python):
    run([python, "scripts/train/train_detector.py", "--dataset", data, "--out", onnx, "--name", v["name"],
         "--hidden", v["hidden"], "--steps", v["steps"], "--batch", v["batch"], "--lr", v["lr"],
         "--balance", v["balance"], "--seed", v["seed"], "--log-every", 0, "--card", card, "--card-md", card_md])


def measure(onnx, vocabulary, ev, protocol, bins, out_json):
    houses = protocol.get("measure_houses", ev["measure_houses"])
    viewpoints = protocol.get("viewpoints", ev["viewpoints"])
    run([bins / "vlnbound", "perception", "measure", "--plugin", bins / "libvlnbound_onnx_detector.so",
         "--params", f'model = "{onnx}"', "--seed", ev["seed"], "--houses", ev["houses"],
         "--measure-houses", houses, "--viewpoints", viewpoints,
         "--classes", f"models/onnx-detector/synth_labels.tsv:{vocabulary}", "--json", out_json],
        stdout=subprocess.DEVNULL)
    m = json.loads(Path(out_json).read_text())
    inst, boxes = m["report"]["instance"], m["report"]["boxes"]
    return {
        "instance_iou": boxes["instance_iou"], "ap25": inst["ap25"], "ap50": inst["ap50"], "ap": inst["ap"],
        "box_ap25": m["box_ap25_gt_classes"], "box_ap50": m["box_ap50_gt_classes"],
        "gt_instances": m["totals"]["gt_instances"], "predictions": m["report"]["counts"]["predictions"],
        "protocol": {"world_seed": ev["seed"], "houses": ev["houses"], "measured_houses": houses,
                     "viewpoints_per_house": viewpoints, "classes": vocabulary, "sensor": "default (160x120, 40 frames)",
                     "plugin_params": "defaults"},
    }


VIEWS = {"single": "SV", "multi": "MV", "both": "SV+MV"}


def table(cards, variants):
    rows = ["| variant | training data | steps x batch | vocabulary | IoU | AP@25 | AP@50 | AP | paper (ESAM): IoU, AP@25, AP@50, AP |",
            "|---|---|---|---|---|---|---|---|---|"]
    for c in cards:
        t, m = c["training"], c["metrics"]["table"]
        src = t.get("dataset", {}).get("source", {})
        p = variants.get(c["name"], {}).get("paper", {})
        paper = ", ".join(f"{p[k]:.1f}" if k in p else "-" for k in ("iou", "ap25", "ap50", "ap"))
        rows.append(f"| {c['name']} | {VIEWS.get(src.get('view'), '?')}, {src.get('samples', '?')} points | "
                    f"{t['steps']} x {t['batch']} | {c['vocabulary']} | {100 * m['instance_iou']:.1f} | "
                    f"{100 * m['ap25']:.1f} | {100 * m['ap50']:.1f} | {100 * m['ap']:.1f} | {paper} |")
    return "\n".join(rows)


def write_table(variants, ev):
    cards = [json.loads((MODELS / f"{n}.card.json").read_text()) for n in variants if (MODELS / f"{n}.card.json").is_file()]
    text = table(cards, variants)
    (MODELS / "TABLE_I.md").write_text(
        "# Table I, reproduced: the onnx-detector variants on held-out synthetic houses\n\n"
        "Written by scripts/train/train_variants.py from the model cards. Measured with `vlnbound perception measure` "
        f"on the first {ev['measure_houses']} houses of the synthetic world seed {ev['seed']} (the validation study's "
        f"world; training used seed 9001), {ev['viewpoints']} viewpoints each, one GT scene per viewpoint, GT classes in "
        "the model's vocabulary (`synth_labels.tsv`). Instance AP as mmdetection3d computes it (predicted masks from "
        "boxes); IoU is the paper's instance box IoU. Rates x100. The last column is the paper's Table I row the "
        "variant mirrors (ESAM on ScanNet, not comparable in absolute terms).\n\n" + text + "\n")
    print(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", action="append", help="build only this variant (repeatable)")
    ap.add_argument("--table-only", action="store_true", help="only rewrite TABLE_I.md from the cards")
    ap.add_argument("--check", help="re-train this variant into --out-dir and compare with its card")
    ap.add_argument("--out-dir", type=Path, help="where --check writes")
    ap.add_argument("--bin-dir", type=Path, default=ROOT / "target/release")
    ap.add_argument("--data-dir", type=Path, default=ROOT / "target/detector-data")
    ap.add_argument("--python", default=os.environ.get("VLNBOUND_PYTHON", sys.executable))
    a = ap.parse_args()
    spec = tomllib.loads((MODELS / "variants.toml").read_text())
    ev = spec["evaluation"]
    variants = {v["name"]: v for v in spec["variants"]}
    bins = a.bin_dir.resolve()

    if a.table_only:
        write_table(variants, ev)
        return

    if a.check:
        v = variants.get(a.check) or sys.exit(f"no variant {a.check} in variants.toml")
        out = (a.out_dir or sys.exit("--check needs --out-dir")).resolve()
        out.mkdir(parents=True, exist_ok=True)
        data = dataset(v["dataset"], spec["datasets"][v["dataset"]], bins, a.data_dir)
        onnx = out / f"{v['name']}.onnx"
        train(v, data, onnx, out / "card.json", out / "card.md", a.python)
        vocabulary = spec["datasets"][v["dataset"]]["vocabulary"]
        got = measure(onnx, vocabulary, ev, ev["check"], bins, out / "measure.json")
        card = json.loads((MODELS / f"{v['name']}.card.json").read_text())
        want = card["metrics"]["check"]
        diff = {k: abs(got[k] - want[k]) for k in ("instance_iou", "ap25", "ap50", "ap")}
        print(json.dumps({"variant": v["name"], "tolerance": TOLERANCE, "got": got, "card": want, "diff": diff,
                          "same_bytes": hashlib.sha256(onnx.read_bytes()).hexdigest() == card["sha256"],
                          "within": all(d <= TOLERANCE for d in diff.values())}, indent=1))
        return

    for name in a.only or list(variants):
        v = variants.get(name) or sys.exit(f"no variant {name} in variants.toml")
        data = dataset(v["dataset"], spec["datasets"][v["dataset"]], bins, a.data_dir)
        onnx, card_path = MODELS / f"{name}.onnx", MODELS / f"{name}.card.json"
        # A fresh card: the trainer would carry an old card's metrics over (with a warning).
        card_path.unlink(missing_ok=True)
        train(v, data, onnx, card_path, MODELS / f"{name}.card.md", a.python)
        vocabulary = spec["datasets"][v["dataset"]]["vocabulary"]
        scratch = ROOT / "target/detector-eval"
        scratch.mkdir(parents=True, exist_ok=True)
        card = json.loads(card_path.read_text())
        card["vocabulary"] = vocabulary
        card["metrics"] = {
            "sha256": card["sha256"],
            "table": measure(onnx, vocabulary, ev, {}, bins, scratch / f"{name}.json"),
            "check": measure(onnx, vocabulary, ev, ev["check"], bins, scratch / f"{name}.check.json"),
        }
        card_path.write_text(json.dumps(card, indent=1) + "\n")
        m = card["metrics"]["table"]
        with open(MODELS / f"{name}.card.md", "a") as f:
            f.write(f"\n## Measured (held-out synthetic houses, `vlnbound perception measure`)\n\n"
                    f"World seed {ev['seed']}, its first {ev['measure_houses']} houses, {ev['viewpoints']} viewpoints each, "
                    f"GT classes in {vocabulary} (`synth_labels.tsv`).\n\n"
                    f"| instance box IoU | AP@25 | AP@50 | AP |\n|---|---|---|---|\n"
                    f"| {100 * m['instance_iou']:.1f} | {100 * m['ap25']:.1f} | {100 * m['ap50']:.1f} | {100 * m['ap']:.1f} |\n")
    write_table(variants, ev)


if __name__ == "__main__":
    main()
