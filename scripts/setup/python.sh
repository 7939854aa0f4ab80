#!/usr/bin/env bash
# Provides a Python venv with mmdetection3d's metric code (numpy only) under
# $VLNBOUND_CACHE/venv, for the perception-eval reference tests. mmdet3d is installed with
# --no-deps: scripts/reference/ loads its pure-numpy files by path, so torch and mmcv are
# never needed. The venv also gets onnx (with its protobuf) and onnxruntime for
# scripts/train/ (numpy training, ONNX export, ORT cross-check), and a pinned setuptools to
# install the Python plugin SDK (plugins/sdk-python) offline. Prints
# `export VLNBOUND_PYTHON=...` on stdout; progress goes to stderr.
set -euo pipefail
. "$(dirname "$0")/common.sh"

# numpy must stay below 2.4: mmdet3d 1.4.0 calls np.in1d, which 2.4 removed.
NUMPY_VERSION="2.3.5"
MMDET3D_VERSION="1.4.0"
# onnx 1.23.2's generated *_pb2.py files are protobuf 6.31.1 gencode (it requires
# protobuf>=6.31.1); pin the newest 6.x runtime, the same major as that gencode.
ONNX_VERSION="1.23.2"
PROTOBUF_VERSION="6.33.6"
# The same version as the shared library the Rust side loads (ORT_VERSION in common.sh).
ONNXRUNTIME_VERSION="$ORT_VERSION"
# The build backend of plugins/sdk-python (the Python plugin SDK), so that
# `pip install --no-index --no-build-isolation --no-deps plugins/sdk-python` works offline:
# setuptools 70.1+ builds wheels without the `wheel` package, which venvs do not bundle
# (and Python 3.12+ venvs bundle no setuptools at all).
SETUPTOOLS_VERSION="80.9.0"

# The stamp names every pin, so changing any of them rebuilds the packages.
STAMP="$VENV_DIR/.vlnbound-numpy-$NUMPY_VERSION-mmdet3d-$MMDET3D_VERSION"
STAMP+="-onnx-$ONNX_VERSION-protobuf-$PROTOBUF_VERSION-onnxruntime-$ONNXRUNTIME_VERSION"
PINS="numpy $NUMPY_VERSION, mmdet3d $MMDET3D_VERSION, onnx $ONNX_VERSION, protobuf $PROTOBUF_VERSION, onnxruntime $ONNXRUNTIME_VERSION"

if [[ -f "$STAMP" && -x "$VENV_PYTHON" ]]; then
    log "python venv ($PINS): cached at $VENV_DIR"
else
    if [[ ! -x "$VENV_PYTHON" ]]; then
        log "python venv: creating $VENV_DIR"
        "$PYTHON" -m venv "$VENV_DIR" >&2 || die "could not create a venv with $PYTHON (is python3-venv installed?)"
    fi
    rm -f "$VENV_DIR"/.vlnbound-*
    log "python venv: installing numpy==$NUMPY_VERSION"
    "$VENV_PYTHON" -m pip install --quiet --disable-pip-version-check "numpy==$NUMPY_VERSION" >&2 \
        || die "pip could not install numpy==$NUMPY_VERSION"
    log "python venv: installing mmdet3d==$MMDET3D_VERSION (--no-deps)"
    "$VENV_PYTHON" -m pip install --quiet --disable-pip-version-check --no-deps "mmdet3d==$MMDET3D_VERSION" >&2 \
        || die "pip could not install mmdet3d==$MMDET3D_VERSION"
    # numpy is named again so the resolver keeps the pin instead of upgrading it.
    log "python venv: installing onnx==$ONNX_VERSION protobuf==$PROTOBUF_VERSION onnxruntime==$ONNXRUNTIME_VERSION"
    "$VENV_PYTHON" -m pip install --quiet --disable-pip-version-check "numpy==$NUMPY_VERSION" \
        "onnx==$ONNX_VERSION" "protobuf==$PROTOBUF_VERSION" "onnxruntime==$ONNXRUNTIME_VERSION" >&2 \
        || die "pip could not install onnx==$ONNX_VERSION protobuf==$PROTOBUF_VERSION onnxruntime==$ONNXRUNTIME_VERSION"
    # Check the files the reference driver loads are where it expects them.
    "$VENV_PYTHON" "$(dirname "$0")/../reference/mmdet3d_ap.py" --locate >&2 \
        || die "mmdet3d's evaluation files not found in $VENV_DIR"
    # Check the training stack imports at the pinned versions.
    "$VENV_PYTHON" - "$NUMPY_VERSION" "$ONNX_VERSION" "$PROTOBUF_VERSION" "$ONNXRUNTIME_VERSION" <<'PY' >&2 \
        || die "the onnx/onnxruntime stack in $VENV_DIR does not import at the pinned versions"
import sys
import numpy, onnx, onnxruntime
from google import protobuf
want = dict(zip(["numpy", "onnx", "protobuf", "onnxruntime"], sys.argv[1:]))
have = {"numpy": numpy.__version__, "onnx": onnx.__version__,
        "protobuf": protobuf.__version__, "onnxruntime": onnxruntime.__version__}
bad = {k: (have[k], v) for k, v in want.items() if have[k] != v}
if bad:
    sys.exit(f"version mismatch (have, want): {bad}")
PY
    touch "$STAMP"
    log "python venv: ready at $VENV_DIR"
fi

# Its own stamp, so adding or changing this pin leaves the packages above alone.
SETUPTOOLS_STAMP="$VENV_DIR/.vlnbound-setuptools-$SETUPTOOLS_VERSION"
if [[ ! -f "$SETUPTOOLS_STAMP" ]]; then
    log "python venv: installing setuptools==$SETUPTOOLS_VERSION (the Python plugin SDK's build backend)"
    "$VENV_PYTHON" -m pip install --quiet --disable-pip-version-check "setuptools==$SETUPTOOLS_VERSION" >&2 \
        || die "pip could not install setuptools==$SETUPTOOLS_VERSION"
    rm -f "$VENV_DIR"/.vlnbound-setuptools-*
    touch "$SETUPTOOLS_STAMP"
fi

echo "export VLNBOUND_PYTHON=$VENV_PYTHON"
