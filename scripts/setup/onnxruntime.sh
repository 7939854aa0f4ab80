#!/usr/bin/env bash
# Provides the ONNX Runtime shared library (for `ort` with `load-dynamic`) under
# $VLNBOUND_CACHE/onnxruntime, taken from the PyPI wheel for this platform.
set -euo pipefail
. "$(dirname "$0")/common.sh"

if [[ -s "$ORT_LIB" ]]; then
    log "onnxruntime $ORT_VERSION: cached at $ORT_LIB"
    exit 0
fi

log "onnxruntime $ORT_VERSION: downloading the wheel from PyPI"
make_scratch
tmp="$SCRATCH"
"$PYTHON" -m pip download --quiet --disable-pip-version-check --no-deps \
    "onnxruntime==$ORT_VERSION" -d "$tmp" >&2
wheel="$(ls "$tmp"/onnxruntime-"$ORT_VERSION"-*.whl 2>/dev/null | head -n1)"
[[ -n "$wheel" ]] || die "no onnxruntime $ORT_VERSION wheel for this platform in $tmp"
member="onnxruntime/capi/libonnxruntime.so.$ORT_VERSION"
mkdir -p "$ORT_DIR"
# unzip may be missing on a bare machine; Python's zipfile is always there.
"$PYTHON" - "$wheel" "$member" "$ORT_LIB.tmp" <<'PY'
import shutil, sys, zipfile
wheel, member, out = sys.argv[1:]
with zipfile.ZipFile(wheel) as z, z.open(member) as src, open(out, "wb") as dst:
    shutil.copyfileobj(src, dst)
PY
mv -f "$ORT_LIB.tmp" "$ORT_LIB"
ln -sfn "libonnxruntime.so.$ORT_VERSION" "$ORT_DIR/libonnxruntime.so"
log "onnxruntime $ORT_VERSION: extracted to $ORT_LIB ($(stat -c %s "$ORT_LIB") bytes)"
