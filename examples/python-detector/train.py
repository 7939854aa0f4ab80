"""Trains the example detector's point classifier with numpy and exports it to ONNX.

The data is the onnx-detector's training set (its exporter renders synthetic houses with the
sensor, computes per-point features and labels each point from the sensor's ground-truth
instance images); this script uses its first 8 columns, the local features that
`features.py` recomputes identically from depth, pose and colour. Houses are split by index:
the last `--val-houses` houses are never trained on, and the accuracy reported is theirs.

    cargo run --release -p vlnbound-onnx-detector --example training_data -- --seed 9001 \\
        --houses 24 --viewpoints 10 --vocabulary scannet20 --view both --points-per-frame 60 \\
        --out target/detector-data/s20-svmv
    python examples/python-detector/train.py --data target/detector-data/s20-svmv/dataset.npz

The model: standardisation, a 2-hidden-layer MLP (ReLU), softmax, then ArgMax and ReduceMax
inside the graph (`label` int64 [n], `score` float32 [n]); opset 17. Metadata names the
contract, the features, the classes and the vocabulary; `detector.py` refuses a model whose
metadata does not match its features.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from features import FEATURE_NAMES  # noqa: E402

CONTRACT = "vlnbound-python-detector/1"
VOID = ("void", "wall", "floor", "ceiling")


def load(path: Path, val_houses: int):
    """Features (the 8 local columns), labels, house index; class metadata; the split."""
    meta = json.loads(path.with_suffix(".json").read_text())
    names = meta["feature_names"][: len(FEATURE_NAMES)]
    if names != FEATURE_NAMES:
        sys.exit(f"{path}: the first features are {names}, expected {FEATURE_NAMES}")
    d = np.load(path)
    x = d["features"][:, : len(FEATURE_NAMES)].astype(np.float32)
    y = d["labels"].astype(np.int64)
    per_house = meta["source"]["viewpoints_per_house"]
    house = d["group"] // per_house
    houses = int(house.max()) + 1
    val = house >= houses - val_houses
    return x, y, val, meta, houses


def init(rng, sizes):
    """He-initialised weights and zero biases."""
    return [[rng.normal(0, np.sqrt(2.0 / a), (a, b)).astype(np.float32), np.zeros(b, np.float32)]
            for a, b in zip(sizes[:-1], sizes[1:])]


def forward(params, x):
    """Logits and the hidden activations (for the backward pass)."""
    acts = [x]
    for i, (w, b) in enumerate(params):
        x = x @ w + b
        if i < len(params) - 1:
            x = np.maximum(x, 0.0)
        acts.append(x)
    return x, acts


def train(x, y, classes, args):
    """Mini-batch Adam on a class-weighted cross-entropy (weights 1/sqrt(frequency), so the
    objects are not drowned by walls); returns the parameters."""
    rng = np.random.default_rng(args.seed)
    params = init(rng, [x.shape[1]] + [args.hidden] * args.layers + [classes])
    counts = np.bincount(y, minlength=classes).astype(np.float64)
    weight = np.where(counts > 0, 1.0 / np.sqrt(np.maximum(counts, 1.0)), 0.0)
    weight = (weight / (weight[y].mean())).astype(np.float32)
    m = [[np.zeros_like(p) for p in layer] for layer in params]
    v = [[np.zeros_like(p) for p in layer] for layer in params]
    step, b1, b2 = 0, 0.9, 0.999
    for epoch in range(args.epochs):
        order = rng.permutation(len(y))
        lr = args.lr * (0.5 * (1 + np.cos(np.pi * epoch / args.epochs)))
        total = 0.0
        for s in range(0, len(y), args.batch):
            idx = order[s:s + args.batch]
            xb, yb = x[idx], y[idx]
            logits, acts = forward(params, xb)
            logits -= logits.max(axis=1, keepdims=True)
            p = np.exp(logits)
            p /= p.sum(axis=1, keepdims=True)
            wb = weight[yb]
            total += float(-(wb * np.log(p[np.arange(len(yb)), yb] + 1e-9)).sum())
            grad = p
            grad[np.arange(len(yb)), yb] -= 1.0
            grad *= (wb / len(yb))[:, None]
            step += 1
            for i in reversed(range(len(params))):
                w, b = params[i]
                gw, gb = acts[i].T @ grad, grad.sum(axis=0)
                if i > 0:
                    grad = (grad @ w.T) * (acts[i] > 0)
                gw += args.weight_decay * w
                for k, g in enumerate((gw, gb)):
                    m[i][k] = b1 * m[i][k] + (1 - b1) * g
                    v[i][k] = b2 * v[i][k] + (1 - b2) * g * g
                    mh, vh = m[i][k] / (1 - b1 ** step), v[i][k] / (1 - b2 ** step)
                    params[i][k] -= (lr * mh / (np.sqrt(vh) + 1e-8)).astype(np.float32)
        print(f"epoch {epoch + 1}/{args.epochs}: weighted loss {total / len(y):.4f}", file=sys.stderr)
    return params


def evaluate(params, x, y, classes, names):
    """Point accuracy; per-class recall and precision; their means over the object classes
    present (what instances are grown from)."""
    pred = np.argmax(forward(params, x)[0], axis=1)
    per = {}
    for c in range(classes):
        n = int((y == c).sum())
        if n:
            hits = int(((pred == c) & (y == c)).sum())
            per[names[c]] = {"points": n, "recall": round(hits / n, 3),
                             "precision": round(hits / max(1, int((pred == c).sum())), 3)}
    objects = [r for n, r in per.items() if n not in VOID]
    mean = lambda k: round(float(np.mean([r[k] for r in objects])), 3) if objects else None  # noqa: E731
    return {"point_accuracy": round(float((pred == y).mean()), 3), "object_mean_recall": mean("recall"),
            "object_mean_precision": mean("precision"), "per_class": per}


def export(params, mean, std, meta, training, out: Path):
    """The ONNX graph (opset 17, IR 8) with its metadata."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    inits = [numpy_helper.from_array(mean.astype(np.float32), "mean"),
             numpy_helper.from_array(std.astype(np.float32), "std")]
    nodes = [helper.make_node("Sub", ["features", "mean"], ["centred"]),
             helper.make_node("Div", ["centred", "std"], ["h0"])]
    for i, (w, b) in enumerate(params):
        inits += [numpy_helper.from_array(w, f"w{i}"), numpy_helper.from_array(b, f"b{i}")]
        nodes.append(helper.make_node("Gemm", [f"h{i}", f"w{i}", f"b{i}"], [f"z{i}"]))
        if i < len(params) - 1:
            nodes.append(helper.make_node("Relu", [f"z{i}"], [f"h{i + 1}"]))
    last = f"z{len(params) - 1}"
    nodes += [helper.make_node("Softmax", [last], ["prob"], axis=1),
              helper.make_node("ArgMax", ["prob"], ["label"], axis=1, keepdims=0),
              helper.make_node("ReduceMax", ["prob"], ["score"], axes=[1], keepdims=0)]
    n = len(FEATURE_NAMES)
    graph = helper.make_graph(
        nodes, "python-detector",
        [helper.make_tensor_value_info("features", TensorProto.FLOAT, ["n", n])],
        [helper.make_tensor_value_info("label", TensorProto.INT64, ["n"]),
         helper.make_tensor_value_info("score", TensorProto.FLOAT, ["n"])],
        inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8,
                              producer_name="examples/python-detector/train.py")
    classes = meta["classes"]
    props = {
        "vlnbound.contract": CONTRACT,
        "vlnbound.vocabulary": meta["vocabulary"],
        "vlnbound.classes": json.dumps(classes),
        "vlnbound.void_classes": json.dumps([c for c in classes if c in VOID]),
        "vlnbound.features": json.dumps(FEATURE_NAMES),
        "vlnbound.training": json.dumps(training, sort_keys=True),
    }
    onnx.helper.set_model_props(model, props)
    onnx.checker.check_model(model)
    out.write_bytes(model.SerializeToString())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="dataset.npz of the onnx-detector's exporter")
    ap.add_argument("--out", type=Path, default=HERE / "model.onnx")
    ap.add_argument("--val-houses", type=int, default=4, help="last houses held out for the reported accuracy")
    ap.add_argument("--hidden", type=int, default=48)
    ap.add_argument("--layers", type=int, default=2)
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--batch", type=int, default=2048)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--weight-decay", type=float, default=1e-5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    x, y, val, meta, houses = load(args.data, args.val_houses)
    classes = len(meta["classes"])
    mean, std = x[~val].mean(axis=0), np.maximum(x[~val].std(axis=0), 1e-6)
    start = time.time()
    params = train((x[~val] - mean) / std, y[~val], classes, args)
    seconds = time.time() - start
    train_m = evaluate(params, (x[~val] - mean) / std, y[~val], classes, meta["classes"])
    val_m = evaluate(params, (x[val] - mean) / std, y[val], classes, meta["classes"])
    training = {
        "data": str(args.data), "source": meta.get("source"), "houses": houses, "val_houses": args.val_houses,
        "train_points": int((~val).sum()), "val_points": int(val.sum()),
        "hidden": args.hidden, "layers": args.layers, "epochs": args.epochs, "batch": args.batch, "lr": args.lr,
        "seed": args.seed, "train_point_accuracy": train_m["point_accuracy"],
        "val_point_accuracy": val_m["point_accuracy"], "val_object_mean_recall": val_m["object_mean_recall"],
        "val_object_mean_precision": val_m["object_mean_precision"],
    }
    export(params, mean, std, meta, training, args.out)
    # The exported graph must give the numpy model's answers.
    import onnxruntime as ort
    sess = ort.InferenceSession(str(args.out), providers=["CPUExecutionProvider"])
    label, _ = sess.run(["label", "score"], {"features": x[val][:5000]})
    agree = float((label == np.argmax(forward(params, (x[val][:5000] - mean) / std)[0], axis=1)).mean())
    print(json.dumps({"seconds": round(seconds, 1), "onnx_agrees": agree, "train": train_m, "val": val_m,
                      "bytes": args.out.stat().st_size}, indent=1))


if __name__ == "__main__":
    main()
