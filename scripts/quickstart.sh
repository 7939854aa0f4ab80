#!/usr/bin/env bash
# The main job: build vlnbound and its plugins, run the quickstart experiment (the paper's two
# studies on the embedded synthetic world; no data needed), and write its report.
#
#   bash scripts/quickstart.sh            -> runs/quickstart/report/README.md and figures
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --workspace
# --resume makes the command safe to repeat: finished episodes are kept, not recomputed.
target/release/vlnbound run configs/quickstart.toml --resume
target/release/vlnbound report runs/quickstart
echo "report: runs/quickstart/report/README.md" >&2
