#!/usr/bin/env bash
# Runs every test of vlnbound from a fresh clone: native setup (cached under
# ~/.cache/vlnbound), the workspace build (which produces the plugin cdylibs the tests load),
# then the whole test suite.
#
#   bash scripts/test.sh
#
# Real-data tests read $VLNBOUND_DATA and are skipped with a notice when it is unset, unless
# VLNBOUND_REQUIRE_DATA=1 (CI sets both, see .ci/run). Tests of the real local LLM need the
# llama-server and weights that setup builds; VLNBOUND_REQUIRE_LLM=1 makes them mandatory.
# Reference checks against mmdetection3d need the Python venv setup makes;
# VLNBOUND_REQUIRE_PYTHON=1 makes them mandatory.
set -euo pipefail
# Tests run with each crate's directory as their working directory: a relative data path is
# made absolute here, against the directory this script was started from.
if [[ -n "${VLNBOUND_DATA:-}" && "${VLNBOUND_DATA}" != /* ]]; then
    VLNBOUND_DATA="$(cd "$VLNBOUND_DATA" 2>/dev/null && pwd)" || { echo "VLNBOUND_DATA=$VLNBOUND_DATA is not a directory" >&2; exit 2; }
    export VLNBOUND_DATA
fi
cd "$(dirname "$0")/.."
start=$SECONDS
log() { printf '[test.sh %4ds] %s\n' "$((SECONDS - start))" "$*" >&2; }

log "cargo fmt --all --check"
cargo fmt --all --check

log "setup: ONNX Runtime, the GGUF weights, the Python reference environment"
bash scripts/setup.sh ort gguf python >/dev/null
# llama-server is a long C++ build on a cold cache: run it beside the cargo build.
mkdir -p target
log "setup: llama-server (background, log in target/setup-llama.log)"
bash scripts/setup.sh llama >target/setup-llama.log 2>&1 &
llama_pid=$!

log "cargo build --workspace --all-targets"
cargo build --workspace --all-targets

log "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

log "waiting for llama-server setup"
if ! wait "$llama_pid"; then
    tail -n 40 target/setup-llama.log >&2
    echo "llama-server setup failed (see target/setup-llama.log)" >&2
    exit 1
fi
eval "$(bash scripts/setup.sh ort llama gguf python 2>/dev/null)"

log "cargo test --workspace"
cargo test --workspace
log "all tests passed"
