#!/usr/bin/env python3
"""Trains a small per-point classifier (a numpy MLP) and exports it to ONNX for the onnx-detector plugin.

The Rust exporter writes a dataset of per-point features with ground-truth labels; this script
trains a multilayer perceptron on it with numpy alone, writes an ONNX model that ONNX Runtime
1.32 loads (the plugin runs it per point, then groups, NMS and merging happen in Rust), checks
the file with onnx.checker, runs it once with onnxruntime against the numpy forward pass, and
optionally writes a model card (JSON and Markdown). Python 3.11; numpy and onnx for training and
export, onnxruntime only for the cross-check (all three pinned by scripts/setup/python.sh).

INPUT: a dataset directory (--dataset DIR)
  dataset.npz   np.load-able arrays
                  features  float32 [N, F]   raw (not standardised) per-point features
                  labels    int64   [N]      index into "classes"
                  group     int64   [N]      viewpoint index (the held-out split is by group)
  dataset.json  {"feature_names": [F names, input order], "classes": [C names],
                 "vocabulary": "scannet20" | "scannet200",
                 "void_classes": [class names that are never objects, e.g. void, wall, floor],
                 "source": {free-form provenance: seeds, houses, frames, ...}}
  scripts/train/make_toy_dataset.py writes a synthetic one in this layout.

TRAINING
  Split   a fraction --holdout-groups of the distinct group values (rounded, at least one and
          at least one left for training when the fraction is > 0) is held out; validation
          accuracy is measured on all their points. 0 disables the holdout.
  Subset  --max-samples > 0 keeps that many training points, drawn without replacement.
  Scale   mean and std per feature over the training points (float64, std floored at 1e-6),
          rounded to float32; inputs are standardised as float32 (x - mean) / std, exactly
          what the plugin computes from the metadata, so train and inference see the same bits.
  Network --hidden 32,32: Linear(F, 32) ReLU Linear(32, 32) ReLU Linear(32, C) (He-normal
          weights N(0, 2 / fan_in), zero biases); trained in float64, exported as float32.
  Loss    softmax cross-entropy, each sample weighted by its class weight
          w_c = count_c^-balance (--balance in [0, 1]: 0 unweighted, 1 inverse frequency),
          normalised so the mean weight over the training points is 1; the batch loss is the
          mean of weight x cross-entropy.
  Optim   Adam (--lr, beta1 0.9, beta2 0.999, eps 1e-8), --steps steps of --batch points drawn
          with replacement.
  Determinism: every random draw comes from one np.random.default_rng(--seed), in this order:
          holdout split, subset, weight init, minibatches. OMP/OPENBLAS/MKL threads are forced
          to 1 before numpy is imported and ORT runs single-threaded, so two runs with the same
          arguments on the same machine write byte-identical ONNX files (the wall-clock time
          goes only into the card). Accuracies are those of the exported float32 weights.

OUTPUT: the ONNX model (--out FILE.onnx), opset 17, ir_version 8
  input   features  float32 [n, F]  ALREADY standardised by the caller: (x - mean) / std with
                                    vlnbound.feature_mean / vlnbound.feature_std
  graph   (MatMul, Add, Relu) per hidden layer, MatMul + Add -> logits, Softmax(axis 1) -> probs
  outputs label     int64   [n]     ArgMax(logits, axis 1, keepdims 0): the class index; equal to
                                    the argmax of probs except where probs tie after rounding
          score     float32 [n]     ReduceMax(probs, axes [1], keepdims 0): its probability
  producer_name "vlnbound-train", producer_version = CONTRACT, model_version 1, a doc_string.
  metadata_props (every value a string; JSON lists/objects where said):
    vlnbound.contract      "vlnbound-point-classifier/1"
    vlnbound.vocabulary    dataset.json's vocabulary
    vlnbound.classes       JSON list of the C class names (label i is classes[i])
    vlnbound.void_classes  JSON list (subset of classes: never reported as objects)
    vlnbound.features      JSON list of the F feature names, in input order
    vlnbound.feature_mean  JSON list of F floats (float32 values, shortest repr that round-trips)
    vlnbound.feature_std   JSON list of F floats (same)
    vlnbound.training      JSON object: steps, batch, lr, hidden, seed, balance, max_samples,
                           holdout_groups, samples_available (outside the holdout),
                           samples_used, holdout_samples, holdout_group_ids, parameters,
                           optimizer, final_loss (last batch), train_accuracy,
                           holdout_accuracy, holdout_class_mean_accuracy (null without a
                           holdout), dataset {npz_sha256, source (dataset.json's)}

CROSS-CHECK (always): up to --cross-check-samples (default 5000) standardised points, evenly
spaced over the dataset, through onnxruntime (CPU, one thread) and a float64 numpy forward of the
exported float32 weights: every label must agree except near-exact ties (numpy logit gap below
1e-5 x max(1, |logit|)) and max |score difference| must stay below 1e-5; otherwise the script
exits non-zero without writing --out or the cards (the model goes to OUT.rejected.onnx).

MODEL CARD (optional)
  --card FILE.json   {name, onnx, sha256, size_bytes, dataset (path as given), training (as in
                     the metadata), train_class_counts {class: count}, wall_clock_s {train, total},
                     ort_cross_check {...}, versions}; an existing card's "metrics" key (written
                     by the Rust side) is kept (with a warning when its sha256 differs).
  --card-md FILE.md  the same for people: data, seeds, steps, network, accuracy, intended use,
                     limits.

Usage:
  train_detector.py --dataset DIR --out MODEL.onnx [--name NAME] [--hidden 32,32]
                    [--steps 300] [--batch 1024] [--lr 0.003] [--seed 0] [--balance 0]
                    [--max-samples 0] [--holdout-groups 0.2] [--log-every 100]
                    [--cross-check-samples 5000] [--card CARD.json] [--card-md CARD.md]
Run it with the venv's interpreter: `$VLNBOUND_PYTHON scripts/train/train_detector.py ...`
(VLNBOUND_PYTHON is printed by `bash scripts/setup/python.sh`, ~/.cache/vlnbound/venv/bin/python).
Progress goes to stderr, a one-line summary to stdout.
"""
import os

# Before numpy: single-threaded BLAS, so float sums happen in one order (determinism).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

CONTRACT = "vlnbound-point-classifier/1"
PRODUCER = "vlnbound-train"
OPSET = 17
IR_VERSION = 8
STD_FLOOR = 1e-6
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8
EVAL_CHUNK = 16384
SCORE_TOLERANCE = 1e-5
TIE_TOLERANCE = 1e-5
VOCABULARIES = ("scannet20", "scannet200")


def log(message):
    print(f"[train] {message}", file=sys.stderr, flush=True)


def fail(message):
    print(f"[train] error: {message}", file=sys.stderr, flush=True)
    sys.exit(1)


def sha256_file(path):
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_atomic(path, data):
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


# ----------------------------------------------------------------------------------------- data


def load_dataset(directory):
    directory = Path(directory)
    npz_path, json_path = directory / "dataset.npz", directory / "dataset.json"
    for path in (npz_path, json_path):
        if not path.is_file():
            fail(f"{path} not found")
    meta = json.loads(json_path.read_text())
    for key in ("feature_names", "classes", "vocabulary", "void_classes", "source"):
        if key not in meta:
            fail(f"{json_path}: missing key {key!r}")
    with np.load(npz_path, allow_pickle=False) as npz:
        for key in ("features", "labels", "group"):
            if key not in npz:
                fail(f"{npz_path}: missing array {key!r}")
        features, labels, group = npz["features"], npz["labels"], npz["group"]
    n = features.shape[0] if features.ndim == 2 else -1
    if features.dtype != np.float32 or features.ndim != 2 or n < 1:
        fail(f"features must be float32 [N, F] with N >= 1, got {features.dtype} {features.shape}")
    for name, array in (("labels", labels), ("group", group)):
        if array.dtype != np.int64 or array.shape != (n,):
            fail(f"{name} must be int64 [{n}], got {array.dtype} {array.shape}")
    names, classes = meta["feature_names"], meta["classes"]
    if len(names) != features.shape[1]:
        fail(f"{len(names)} feature names for {features.shape[1]} features")
    if len(classes) < 2 or len(set(classes)) != len(classes):
        fail("classes must be at least 2 distinct names")
    if not set(meta["void_classes"]) <= set(classes):
        fail(f"void_classes not in classes: {sorted(set(meta['void_classes']) - set(classes))}")
    if meta["vocabulary"] not in VOCABULARIES:
        fail(f"vocabulary must be one of {VOCABULARIES}, got {meta['vocabulary']!r}")
    if labels.min() < 0 or labels.max() >= len(classes):
        fail(f"labels outside [0, {len(classes)})")
    if not np.isfinite(features).all():
        fail("features contain NaN or infinity")
    return features, labels, group, meta, npz_path


def split_groups(rng, group, fraction):
    """(train mask, held-out group ids) with round(fraction x groups) groups held out."""
    ids = np.unique(group)
    if fraction <= 0.0:
        return np.ones(group.shape[0], dtype=bool), ids[:0]
    if ids.size < 2:
        fail("--holdout-groups needs at least 2 distinct groups (use 0 to disable the holdout)")
    count = min(max(int(round(fraction * ids.size)), 1), ids.size - 1)
    held = np.sort(rng.permutation(ids)[:count])
    return ~np.isin(group, held), held


# -------------------------------------------------------------------------------------- network


def init_params(rng, sizes):
    params = []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
        weight = rng.normal(0.0, math.sqrt(2.0 / fan_in), size=(fan_in, fan_out))
        params.append([weight, np.zeros(fan_out)])
    return params


def forward_logits(params, x):
    h = x
    for i, (weight, bias) in enumerate(params):
        h = h @ weight + bias
        if i + 1 < len(params):
            h = np.maximum(h, 0.0)
    return h


def softmax(logits):
    z = logits - logits.max(axis=1, keepdims=True)
    np.exp(z, out=z)
    z /= z.sum(axis=1, keepdims=True)
    return z


def loss_and_grads(params, x, y, w):
    """Weighted mean cross-entropy of one batch and its gradients (same layout as params)."""
    activations = [x]
    h = x
    for i, (weight, bias) in enumerate(params):
        h = h @ weight + bias
        if i + 1 < len(params):
            h = np.maximum(h, 0.0)
            activations.append(h)
    rows = np.arange(y.shape[0])
    z = h - h.max(axis=1, keepdims=True)
    log_norm = np.log(np.exp(z).sum(axis=1))
    loss = float(np.mean(w * (log_norm - z[rows, y])))
    delta = np.exp(z - log_norm[:, None])  # probabilities
    delta[rows, y] -= 1.0
    delta *= (w / y.shape[0])[:, None]
    grads = [None] * len(params)
    for i in range(len(params) - 1, -1, -1):
        grads[i] = [activations[i].T @ delta, delta.sum(axis=0)]
        if i > 0:
            delta = delta @ params[i][0].T
            delta *= activations[i] > 0.0
    return loss, grads


def predict(params, x):
    """Labels (argmax of logits) and max probabilities, in chunks, float64."""
    labels = np.empty(x.shape[0], dtype=np.int64)
    scores = np.empty(x.shape[0], dtype=np.float64)
    for start in range(0, x.shape[0], EVAL_CHUNK):
        logits = forward_logits(params, x[start:start + EVAL_CHUNK].astype(np.float64))
        labels[start:start + EVAL_CHUNK] = logits.argmax(axis=1)
        scores[start:start + EVAL_CHUNK] = softmax(logits).max(axis=1)
    return labels, scores


def train(params, x, y, sample_weight, rng, args):
    moments = [[(np.zeros_like(p), np.zeros_like(p)) for p in layer] for layer in params]
    beta1, beta2 = ADAM_BETAS
    n = x.shape[0]
    smoothed = None
    loss = float("nan")
    for step in range(1, args.steps + 1):
        index = rng.integers(0, n, size=args.batch)
        loss, grads = loss_and_grads(params, x[index].astype(np.float64), y[index], sample_weight[index])
        if not math.isfinite(loss):
            fail(f"loss is {loss} at step {step} (lower --lr?)")
        correction1 = 1.0 - beta1 ** step
        correction2 = 1.0 - beta2 ** step
        for layer, layer_grads, layer_moments in zip(params, grads, moments):
            for j, (grad, (m, v)) in enumerate(zip(layer_grads, layer_moments)):
                m *= beta1
                m += (1.0 - beta1) * grad
                v *= beta2
                v += (1.0 - beta2) * grad * grad
                layer[j] = layer[j] - args.lr * (m / correction1) / (np.sqrt(v / correction2) + ADAM_EPS)
        smoothed = loss if smoothed is None else 0.95 * smoothed + 0.05 * loss
        if args.log_every > 0 and (step % args.log_every == 0 or step == args.steps):
            log(f"step {step}/{args.steps}: batch loss {loss:.4f} (smoothed {smoothed:.4f})")
    return loss


# --------------------------------------------------------------------------------------- export


def json_compact(value):
    return json.dumps(value, separators=(",", ":"), allow_nan=False)


def build_model(weights, metadata, doc):
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    f, c = weights[0][0].shape[0], weights[-1][0].shape[1]
    nodes, initializers = [], []
    h = "features"
    for i, (weight, bias) in enumerate(weights):
        initializers.append(numpy_helper.from_array(weight, name=f"layer{i}.weight"))
        initializers.append(numpy_helper.from_array(bias, name=f"layer{i}.bias"))
        nodes.append(helper.make_node("MatMul", [h, f"layer{i}.weight"], [f"layer{i}.matmul"], name=f"layer{i}_matmul"))
        last = i + 1 == len(weights)
        out = "logits" if last else f"layer{i}.linear"
        nodes.append(helper.make_node("Add", [f"layer{i}.matmul", f"layer{i}.bias"], [out], name=f"layer{i}_add"))
        if not last:
            nodes.append(helper.make_node("Relu", [out], [f"layer{i}.relu"], name=f"layer{i}_relu"))
            h = f"layer{i}.relu"
    nodes.append(helper.make_node("Softmax", ["logits"], ["probs"], name="softmax", axis=1))
    nodes.append(helper.make_node("ArgMax", ["logits"], ["label"], name="argmax", axis=1, keepdims=0))
    nodes.append(helper.make_node("ReduceMax", ["probs"], ["score"], name="reducemax", axes=[1], keepdims=0))
    graph = helper.make_graph(
        nodes,
        "vlnbound_point_classifier",
        [helper.make_tensor_value_info("features", TensorProto.FLOAT, ["n", f])],
        [
            helper.make_tensor_value_info("label", TensorProto.INT64, ["n"]),
            helper.make_tensor_value_info("score", TensorProto.FLOAT, ["n"]),
        ],
        initializer=initializers,
        doc_string=f"Per-point classifier: standardised features [n, {f}] -> label [n], score [n] over {c} classes.",
    )
    model = helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        ir_version=IR_VERSION,
        producer_name=PRODUCER,
        producer_version=CONTRACT,
        model_version=1,
        doc_string=doc,
    )
    helper.set_model_props(model, metadata)
    onnx.checker.check_model(model, full_check=True)
    return model.SerializeToString(deterministic=True)


def cross_check(model_bytes, weights, x):
    """Runs the model with onnxruntime and the float64 numpy forward of the float32 weights."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    session = ort.InferenceSession(model_bytes, sess_options=options, providers=["CPUExecutionProvider"])
    ort_label, ort_score = session.run(["label", "score"], {"features": x})
    params = [[w.astype(np.float64), b.astype(np.float64)] for w, b in weights]
    logits = forward_logits(params, x.astype(np.float64))
    np_label = logits.argmax(axis=1)
    np_score = softmax(logits.copy()).max(axis=1)
    result = {
        "onnxruntime_version": ort.__version__,
        "samples": int(x.shape[0]),
        "label_dtype": str(ort_label.dtype),
        "score_dtype": str(ort_score.dtype),
    }
    if ort_label.dtype != np.int64 or ort_label.shape != (x.shape[0],):
        return {**result, "passed": False, "reason": f"label is {ort_label.dtype} {ort_label.shape}"}
    if ort_score.dtype != np.float32 or ort_score.shape != (x.shape[0],):
        return {**result, "passed": False, "reason": f"score is {ort_score.dtype} {ort_score.shape}"}
    differ = np.nonzero(ort_label != np_label)[0]
    rows = differ
    gap = np.abs(logits[rows, np_label[rows]] - logits[rows, ort_label[rows]])
    allowed = TIE_TOLERANCE * np.maximum(1.0, np.abs(logits[rows, np_label[rows]]))
    real = int(np.count_nonzero(gap > allowed))
    max_diff = float(np.max(np.abs(ort_score.astype(np.float64) - np_score)))
    passed = real == 0 and max_diff < SCORE_TOLERANCE
    result.update({
        "label_mismatches": real,
        "tie_mismatches": int(differ.size - real),
        "max_abs_score_diff": max_diff,
        "score_tolerance": SCORE_TOLERANCE,
        "passed": bool(passed),
    })
    return result


# ----------------------------------------------------------------------------------------- card


def write_card_md(path, card, meta, args):
    t = card["training"]

    def pct(value):
        return "n/a" if value is None else f"{100.0 * value:.2f} %"

    counts = card["train_class_counts"]
    present = sum(1 for value in counts.values() if value > 0)
    rarest = sorted(((v, k) for k, v in counts.items() if v > 0))[:5]
    network = " -> ".join([str(len(meta["feature_names"]))] + [str(h) for h in t["hidden"]] + [str(len(meta["classes"]))])
    check = card["ort_cross_check"]
    lines = [
        f"# Model card: {card['name']}",
        "",
        f"- File: `{card['onnx']}` ({card['size_bytes']} bytes), sha256 `{card['sha256']}`",
        f"- Contract: `{CONTRACT}` (ONNX opset {OPSET}, IR version {IR_VERSION}); "
        f"input `features` float32 [n, {len(meta['feature_names'])}] standardised with the "
        "`vlnbound.feature_mean` / `vlnbound.feature_std` metadata; outputs `label` int64 [n], `score` float32 [n]",
        f"- Produced by `scripts/train/train_detector.py` in {card['wall_clock_s']['total']:.1f} s "
        f"(training {card['wall_clock_s']['train']:.1f} s)",
        "",
        "## Data",
        "",
        f"- Dataset: `{card['dataset']}`, npz sha256 `{t['dataset']['npz_sha256']}`",
        f"- Source: `{json_compact(t['dataset']['source'])}`",
        f"- Vocabulary: {meta['vocabulary']}, {len(meta['classes'])} classes "
        f"(void classes: {', '.join(meta['void_classes']) or 'none'}); {present} present in the training points",
        f"- Training points: {t['samples_used']} (of {t['samples_available']} outside the holdout; "
        f"--max-samples {t['max_samples']}); rarest classes: "
        + ", ".join(f"{k} ({v})" for v, k in rarest),
        f"- Holdout: {t['holdout_samples']} points from {len(t['holdout_group_ids'])} groups "
        f"(fraction {t['holdout_groups']}): {t['holdout_group_ids']}",
        f"- Features ({len(meta['feature_names'])}): {', '.join(meta['feature_names'])}",
        "",
        "## Training",
        "",
        f"- Network: MLP {network}, ReLU, float32 weights ({t['parameters']} parameters), He-normal init",
        f"- Loss: softmax cross-entropy, class weights count^-{t['balance']} (mean 1)",
        f"- Optimiser: Adam lr {t['lr']}, {t['steps']} steps of batch {t['batch']}; final batch loss {t['final_loss']:.4f}",
        f"- Seed: {t['seed']} (one numpy generator: holdout split, subset, init, minibatches); "
        "single-threaded, so the same arguments give the same bytes",
        "",
        "## Accuracy (per point, the exported float32 weights)",
        "",
        f"- Training points: {pct(t['train_accuracy'])}",
        f"- Held-out groups: {pct(t['holdout_accuracy'])} (mean per-class accuracy {pct(t['holdout_class_mean_accuracy'])})",
        f"- ONNX Runtime {check['onnxruntime_version']} cross-check on {check['samples']} points: "
        f"{'passed' if check['passed'] else 'FAILED'}, {check['label_mismatches']} label mismatches "
        f"({check['tie_mismatches']} ties), max |score diff| {check['max_abs_score_diff']:.2e}",
        "",
        "## Intended use",
        "",
        "Per-point semantic labels and confidences inside the onnx-detector plugin, which standardises the "
        "features with the metadata, runs this model per frame, and groups, filters and merges the points into "
        "object detections in Rust (the ESAM-shaped pipeline of shared/design/PERCEPTION-NOTES.md). A small, "
        "reproducible stand-in for a learned 3D detector, for measuring how detector quality moves navigation.",
        "",
        "## Limits",
        "",
        "- Per point only: no spatial context beyond what the features carry (superpoint statistics); instance "
        "grouping is not learned.",
        "- Trained on the simulator's frames and labels described under Data: accuracy elsewhere (other houses, "
        "sensors, noise models) is unmeasured; the held-out split is by viewpoint, not by house, unless the "
        "exporter's groups are houses.",
        "- Per-point accuracy is not detection AP: the perception metrics measured by the Rust side "
        "(the card's `metrics`) are the numbers to quote.",
        "- The inputs must be the exact features of the exporter, in the order of `vlnbound.features`, "
        "standardised with this model's own mean and std.",
    ]
    if "metrics" in card:
        lines += ["", "## Metrics (measured by the Rust side)", "", "```json", json.dumps(card["metrics"], indent=2), "```"]
    write_atomic(path, ("\n".join(lines) + "\n").encode())


# ----------------------------------------------------------------------------------------- main


def parse_args(argv):
    ap = argparse.ArgumentParser(
        description="Train a numpy MLP per-point classifier and export it to ONNX (see the module docstring).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("--dataset", required=True, type=Path, help="directory with dataset.npz and dataset.json")
    ap.add_argument("--out", required=True, type=Path, help="ONNX file to write")
    ap.add_argument("--name", help="model name for the card (None: the --out file stem)")
    ap.add_argument("--hidden", default="32,32", help="hidden layer sizes, comma-separated ('' for none)")
    ap.add_argument("--steps", type=int, default=300, help="Adam steps")
    ap.add_argument("--batch", type=int, default=1024, help="points per step (drawn with replacement)")
    ap.add_argument("--lr", type=float, default=3e-3, help="Adam learning rate")
    ap.add_argument("--seed", type=int, default=0, help="seed of the one numpy generator")
    ap.add_argument("--balance", type=float, default=0.0, help="class weight power in [0, 1] (weight = count^-power)")
    ap.add_argument("--max-samples", type=int, default=0, help="subsample the training points to this many (0: all)")
    ap.add_argument("--holdout-groups", type=float, default=0.2, help="fraction of groups held out (0: none)")
    ap.add_argument("--log-every", type=int, default=100, help="log the loss every this many steps (0: never)")
    ap.add_argument("--cross-check-samples", type=int, default=5000, help="points for the ORT cross-check (>= 1)")
    ap.add_argument("--card", type=Path, help="model card JSON to write (its 'metrics' key is kept)")
    ap.add_argument("--card-md", type=Path, help="human-readable model card (Markdown) to write")
    args = ap.parse_args(argv)
    try:
        args.hidden_sizes = [int(s) for s in args.hidden.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--hidden must be comma-separated integers, got {args.hidden!r}")
    if any(h < 1 for h in args.hidden_sizes):
        ap.error("--hidden sizes must be >= 1")
    if args.steps < 1 or args.batch < 1:
        ap.error("--steps and --batch must be >= 1")
    if not (args.lr > 0.0 and math.isfinite(args.lr)):
        ap.error("--lr must be a positive number")
    if not 0.0 <= args.balance <= 1.0:
        ap.error("--balance must be in [0, 1]")
    if args.max_samples < 0:
        ap.error("--max-samples must be >= 0")
    if not 0.0 <= args.holdout_groups < 1.0:
        ap.error("--holdout-groups must be in [0, 1)")
    if args.cross_check_samples < 1:
        ap.error("--cross-check-samples must be >= 1")
    if args.out.suffix != ".onnx":
        ap.error("--out must end in .onnx")
    return args


def main(argv=None):
    args = parse_args(argv)
    start = time.perf_counter()
    try:  # checked before training, not after it
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError as err:
        fail(f"{err}: run with the venv of `bash scripts/setup/python.sh` ($VLNBOUND_PYTHON)")
    features, labels, group, meta, npz_path = load_dataset(args.dataset)
    n, f = features.shape
    c = len(meta["classes"])
    log(f"dataset {args.dataset}: {n} points x {f} features, {c} classes ({meta['vocabulary']}), "
        f"{np.unique(group).size} groups")

    rng = np.random.default_rng(args.seed)
    train_mask, held_groups = split_groups(rng, group, args.holdout_groups)
    train_index = np.nonzero(train_mask)[0]
    hold_index = np.nonzero(~train_mask)[0]
    available = int(train_index.size)
    if args.max_samples and args.max_samples < train_index.size:
        train_index = np.sort(rng.choice(train_index, size=args.max_samples, replace=False))
    if train_index.size == 0:
        fail("no training points")
    x_raw = features[train_index]
    y = labels[train_index]

    mean64 = x_raw.mean(axis=0, dtype=np.float64)
    std64 = np.maximum(x_raw.std(axis=0, dtype=np.float64), STD_FLOOR)
    mean, std = mean64.astype(np.float32), std64.astype(np.float32)
    std = np.maximum(std, np.float32(STD_FLOOR))  # the float32 rounding must not go under the floor

    def standardise(x):
        return (x.astype(np.float32) - mean) / std

    x = standardise(x_raw)
    counts = np.bincount(y, minlength=c)
    class_weight = np.zeros(c)
    present = counts > 0
    class_weight[present] = counts[present].astype(np.float64) ** -args.balance
    class_weight *= y.size / float((counts * class_weight).sum())
    sample_weight = class_weight[y]

    sizes = [f] + args.hidden_sizes + [c]
    params = init_params(rng, sizes)
    log(f"training MLP {' -> '.join(map(str, sizes))} on {y.size} points ({hold_index.size} held out in "
        f"{held_groups.size} groups): {args.steps} steps x {args.batch}, lr {args.lr}, balance {args.balance}, "
        f"seed {args.seed}")
    train_start = time.perf_counter()
    final_loss = train(params, x, y, sample_weight, rng, args)
    train_seconds = time.perf_counter() - train_start
    log(f"training wall time: {train_seconds:.2f} s")

    weights = [(w.astype(np.float32), b.astype(np.float32)) for w, b in params]
    exported = [[w.astype(np.float64), b.astype(np.float64)] for w, b in weights]
    train_pred, _ = predict(exported, x)
    train_accuracy = float(np.mean(train_pred == y))
    holdout_accuracy = holdout_class_mean = None
    if hold_index.size:
        y_hold = labels[hold_index]
        hold_pred, _ = predict(exported, standardise(features[hold_index]))
        holdout_accuracy = float(np.mean(hold_pred == y_hold))
        hold_counts = np.bincount(y_hold, minlength=c)
        hits = np.bincount(y_hold[hold_pred == y_hold], minlength=c)
        seen = hold_counts > 0
        holdout_class_mean = float(np.mean(hits[seen] / hold_counts[seen]))
    log(f"accuracy: train {train_accuracy:.4f}, holdout "
        + ("n/a" if holdout_accuracy is None else f"{holdout_accuracy:.4f} (class mean {holdout_class_mean:.4f})"))

    training = {
        "steps": args.steps,
        "batch": args.batch,
        "lr": args.lr,
        "hidden": args.hidden_sizes,
        "seed": args.seed,
        "balance": args.balance,
        "max_samples": args.max_samples,
        "holdout_groups": args.holdout_groups,
        "samples_available": available,
        "samples_used": int(y.size),
        "holdout_samples": int(hold_index.size),
        "holdout_group_ids": [int(g) for g in held_groups],
        "parameters": int(sum(w.size + b.size for w, b in weights)),
        "optimizer": {"name": "adam", "beta1": ADAM_BETAS[0], "beta2": ADAM_BETAS[1], "eps": ADAM_EPS},
        "final_loss": final_loss,
        "train_accuracy": train_accuracy,
        "holdout_accuracy": holdout_accuracy,
        "holdout_class_mean_accuracy": holdout_class_mean,
        "dataset": {"npz_sha256": sha256_file(npz_path), "source": meta["source"]},
    }
    metadata = {
        "vlnbound.contract": CONTRACT,
        "vlnbound.vocabulary": meta["vocabulary"],
        "vlnbound.classes": json_compact(meta["classes"]),
        "vlnbound.void_classes": json_compact(meta["void_classes"]),
        "vlnbound.features": json_compact(meta["feature_names"]),
        "vlnbound.feature_mean": json_compact([float(v) for v in mean]),
        "vlnbound.feature_std": json_compact([float(v) for v in std]),
        "vlnbound.training": json_compact(training),
    }
    doc = (f"vlnbound per-point classifier ({CONTRACT}): MLP {' -> '.join(map(str, sizes))} over the "
           f"{meta['vocabulary']} classes, trained by scripts/train/train_detector.py. Input: features standardised "
           "with vlnbound.feature_mean / vlnbound.feature_std; outputs label (class index) and score (its probability).")
    model_bytes = build_model(weights, metadata, doc)
    digest = hashlib.sha256(model_bytes).hexdigest()

    check_index = np.unique(np.linspace(0, n - 1, num=min(args.cross_check_samples, n)).round().astype(np.int64))
    check = cross_check(model_bytes, weights, standardise(features[check_index]))
    log(f"ORT cross-check: {json_compact(check)}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if not check["passed"]:
        rejected = args.out.with_name(args.out.stem + ".rejected.onnx")
        write_atomic(rejected, model_bytes)
        fail(f"the ONNX model disagrees with the numpy forward pass: {json_compact(check)}; "
             f"{args.out} not written, the model is in {rejected} for inspection")
    write_atomic(args.out, model_bytes)
    log(f"wrote {args.out} ({len(model_bytes)} bytes, sha256 {digest})")
    total_seconds = time.perf_counter() - start

    if args.card or args.card_md:
        import onnx
        import onnxruntime

        card = {
            "name": args.name or args.out.stem,
            "onnx": args.out.name,
            "sha256": digest,
            "size_bytes": len(model_bytes),
            "contract": CONTRACT,
            "dataset": str(args.dataset),
            "training": training,
            "train_class_counts": {name: int(count) for name, count in zip(meta["classes"], counts)},
            "wall_clock_s": {"train": round(train_seconds, 3), "total": round(total_seconds, 3)},
            "ort_cross_check": check,
            "versions": {"python": sys.version.split()[0], "numpy": np.__version__, "onnx": onnx.__version__,
                         "onnxruntime": onnxruntime.__version__},
        }
        if args.card and args.card.is_file():
            try:
                old = json.loads(args.card.read_text())
            except (OSError, ValueError) as err:
                fail(f"{args.card} exists but is not JSON ({err}); move it away first")
            if isinstance(old, dict) and "metrics" in old:
                card["metrics"] = old["metrics"]
                if old.get("sha256") != digest:
                    log(f"warning: kept the 'metrics' of {args.card}, measured on a model with sha256 "
                        f"{old.get('sha256')}, not this one")
        if args.card:
            args.card.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(args.card, (json.dumps(card, indent=2, allow_nan=False) + "\n").encode())
            log(f"wrote {args.card}")
        if args.card_md:
            args.card_md.parent.mkdir(parents=True, exist_ok=True)
            write_card_md(args.card_md, card, meta, args)
            log(f"wrote {args.card_md}")

    print(f"train_detector: {args.out} sha256 {digest} size {len(model_bytes)} train_s {train_seconds:.2f} "
          f"train_acc {train_accuracy:.4f} holdout_acc "
          + ("n/a" if holdout_accuracy is None else f"{holdout_accuracy:.4f}"))


if __name__ == "__main__":
    main()
