#!/usr/bin/env bash
# Regenerates the README's "What to expect" tables from the configs, one block per config,
# each stamped with the commit it was made at:
#
#   bash scripts/readme_tables.sh               # the fast configs (seconds each)
#   bash scripts/readme_tables.sh --all         # also the slow ones (detectors, R2R: minutes)
#   bash scripts/readme_tables.sh NAME...       # these configs only
#   bash scripts/readme_tables.sh --resume NAME # keep runs/readme/NAME's finished episodes
#                                               # (only when the episode code is unchanged:
#                                               # the analyses and tables are redone)
#
# A block is README.md's text between `<!-- expect:NAME begin -->` and
# `<!-- expect:NAME end -->`: a stamp line, then `report/expect.md` of a fresh run of
# configs/NAME.toml (`vlnbound report` writes it). `tests/readme_tables.rs` reruns the fast
# ones and fails when README.md's block differs from what the code produces; the slow ones are
# rerun by hand with this script (the stamp says when).
set -euo pipefail
cd "$(dirname "$0")/.."
fast=(quickstart paper_grounded_retention_synthetic)
slow=(paper_esam_validation quickstart_sensor_visible paper_slow_retention paper_fast_drift paper_grounded_retention)
names=()
resume=0
if [[ "${1:-}" == "--resume" ]]; then
    resume=1
    shift
fi
case "${1:-}" in
    "") names=("${fast[@]}") ;;
    --all) names=("${fast[@]}" "${slow[@]}") ;;
    *) names=("$@") ;;
esac
bin="${VLNBOUND_BIN:-target/release/vlnbound}"
if [[ ! -x "$bin" ]]; then
    cargo build --release --workspace
fi
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
for name in "${names[@]}"; do
    config="configs/$name.toml"
    [[ -f "$config" ]] || { echo "readme_tables: no config $config" >&2; exit 2; }
    grep -q "<!-- expect:$name begin -->" README.md || { echo "readme_tables: README.md has no block for $name" >&2; exit 2; }
    out="runs/readme/$name"
    if [[ "$resume" == 1 ]]; then
        echo "[readme_tables] $name: resuming $out" >&2
        "$bin" run "$config" --out "$out" -q --resume
    else
        rm -rf "$out"
        echo "[readme_tables] $name: running $config" >&2
        "$bin" run "$config" --out "$out" -q
    fi
    "$bin" report "$out" >/dev/null
    python3 - "$name" "$out/report/expect.md" "$commit" "$(date -u +%Y-%m-%d)" <<'PY'
import sys
name, block_file, commit, day = sys.argv[1:5]
block = open(block_file).read()
begin, end = f"<!-- expect:{name} begin -->", f"<!-- expect:{name} end -->"
text = open("README.md").read()
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
stamp = f"`configs/{name}.toml`, made by `scripts/readme_tables.sh {name}` at commit {commit} ({day}):\n\n"
open("README.md.tmp", "w").write(head + begin + "\n" + stamp + block + end + tail)
PY
    mv README.md.tmp README.md
done
