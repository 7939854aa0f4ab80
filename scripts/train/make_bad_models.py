#!/usr/bin/env python3
"""Writes ONNX models that break the onnx-detector's contract in one way each, for the
bad-input tests (numpy + onnx, the venv of scripts/setup/python.sh):

  wrong_input.onnx          the input is called `x` and has 7 features
  no_metadata.onnx          a conforming graph without any vlnbound.* metadata
  unknown_vocabulary.onnx   conforming, but its vocabulary is `coco`
  fails_at_runtime.onnx     conforming, but it gathers row 1e9 of its input: out of range at run time
  nan_scores.onnx           conforming and runs, but every score it returns is NaN

Usage: python3 scripts/train/make_bad_models.py OUT_DIR
"""
import json
import re
import sys
from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

ROOT = Path(__file__).resolve().parents[2]


def feature_names():
    text = (ROOT / "plugins/onnx-detector/src/features.rs").read_text()
    block = text[text.index("pub const FEATURE_NAMES"):]
    block = block[: block.index("];")]
    return re.findall(r'"([a-z_]+)"', block)


def model(nodes, inits, input_name="features", features=18, metadata=None):
    inp = helper.make_tensor_value_info(input_name, TensorProto.FLOAT, ["n", features])
    outs = [helper.make_tensor_value_info("label", TensorProto.INT64, ["n"]),
            helper.make_tensor_value_info("score", TensorProto.FLOAT, ["n"])]
    g = helper.make_graph(nodes, "bad", [inp], outs, initializer=inits)
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)], producer_name="vlnbound-tests")
    m.ir_version = 8
    for k, v in (metadata or {}).items():
        p = m.metadata_props.add()
        p.key, p.value = k, v
    onnx.checker.check_model(m)
    return m


def metadata(vocabulary="scannet20"):
    f = feature_names()
    return {
        "vlnbound.contract": "vlnbound-point-classifier/1",
        "vlnbound.vocabulary": vocabulary,
        "vlnbound.classes": json.dumps(["void", "wall", "chair"]),
        "vlnbound.void_classes": json.dumps(["void", "wall"]),
        "vlnbound.features": json.dumps(f),
        "vlnbound.feature_mean": json.dumps([0.0] * len(f)),
        "vlnbound.feature_std": json.dumps([1.0] * len(f)),
    }


def classifier(input_name="features", features=18, reshape=False, nan=False):
    """A linear layer to 3 classes, softmax, arg-max and max (optionally a failing Reshape first)."""
    w = numpy_helper.from_array(np.linspace(-1, 1, features * 3, dtype=np.float32).reshape(features, 3), "w")
    nodes, inits, x = [], [w], input_name
    if reshape:
        # Gather row 10^9 (out of range for any real input: ONNX Runtime fails at run time) and
        # add it to every row, so the graph is valid and the failure only shows when run.
        inits += [numpy_helper.from_array(np.array([10**9], dtype=np.int64), "far")]
        nodes += [helper.make_node("Gather", [x, "far"], ["row"], axis=0), helper.make_node("Add", [x, "row"], ["shifted"])]
        x = "shifted"
    nodes += [helper.make_node("MatMul", [x, "w"], ["logits"]),
              helper.make_node("Softmax", ["logits"], ["p"], axis=1),
              helper.make_node("ArgMax", ["logits"], ["label"], axis=1, keepdims=0),
              helper.make_node("ReduceMax", ["p"], ["p_max" if nan else "score"], axes=[1], keepdims=0)]
    if nan:
        # Scores times NaN: a model whose numbers went bad (issue 25, item 9).
        inits += [numpy_helper.from_array(np.array([np.nan], dtype=np.float32), "nan")]
        nodes += [helper.make_node("Mul", ["p_max", "nan"], ["score"])]
    return nodes, inits


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    n = len(feature_names())
    onnx.save(model(*classifier("x", 7), input_name="x", features=7, metadata=metadata()), out / "wrong_input.onnx")
    onnx.save(model(*classifier(features=n), features=n), out / "no_metadata.onnx")
    onnx.save(model(*classifier(features=n), features=n, metadata=metadata("coco")), out / "unknown_vocabulary.onnx")
    onnx.save(model(*classifier(features=n, reshape=True), features=n, metadata=metadata()), out / "fails_at_runtime.onnx")
    onnx.save(model(*classifier(features=n, nan=True), features=n, metadata=metadata()), out / "nan_scores.onnx")
    print(f"wrote 5 models to {out}")


if __name__ == "__main__":
    main()
