#!/usr/bin/env bash
# Provides a Python venv with mmdetection3d's metric code (numpy only) under
# $VLNBOUND_CACHE/venv, for the perception-eval reference tests. mmdet3d is installed with
# --no-deps: scripts/reference/ loads its pure-numpy files by path, so torch and mmcv are
# never needed. Prints `export VLNBOUND_PYTHON=...` on stdout; progress goes to stderr.
set -euo pipefail
. "$(dirname "$0")/common.sh"

# numpy must stay below 2.4: mmdet3d 1.4.0 calls np.in1d, which 2.4 removed.
NUMPY_VERSION="2.3.5"
MMDET3D_VERSION="1.4.0"

# The stamp names both pins, so changing either rebuilds the packages.
STAMP="$VENV_DIR/.vlnbound-numpy-$NUMPY_VERSION-mmdet3d-$MMDET3D_VERSION"

if [[ -f "$STAMP" && -x "$VENV_PYTHON" ]]; then
    log "python venv (numpy $NUMPY_VERSION, mmdet3d $MMDET3D_VERSION): cached at $VENV_DIR"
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
    # Check the files the reference driver loads are where it expects them.
    "$VENV_PYTHON" "$(dirname "$0")/../reference/mmdet3d_ap.py" --locate >&2 \
        || die "mmdet3d's evaluation files not found in $VENV_DIR"
    touch "$STAMP"
    log "python venv: ready at $VENV_DIR"
fi

echo "export VLNBOUND_PYTHON=$VENV_PYTHON"
