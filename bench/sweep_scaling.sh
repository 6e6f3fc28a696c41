#!/usr/bin/env bash
# Sweep scaling: `wormcrawl sweep scenes/drag-sweep.scene` (13 K values from 1.5 to 1000, 10 s of
# forward crawling each, unless overridden) with -j 1 and -j 2 (hyperfine, medians), in tasks/s;
# checks that the two tables are identical (--no-timing). SCENE=scenes/gait-sweep.scene for the
# proprioceptive gait study.
#   bench/sweep_scaling.sh [BUILD_DIR] [SWEEP_ARGS...]
#   e.g. bench/sweep_scaling.sh build-sweep --ratio 1.5:1000:26log --seconds 20
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
args=("$@")
command -v hyperfine >/dev/null || { echo "bench: needs hyperfine (apt-get install hyperfine)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cli=$(realpath "$build/wormcrawl")
scene=${SCENE:-scenes/drag-sweep.scene}
"$cli" sweep "$scene" "${args[@]}" --no-timing -o "$tmp/count.csv"
ntasks=$(($(wc -l <"$tmp/count.csv") - 1))
hyperfine -N --warmup 1 --runs "${RUNS:-10}" --export-json "$tmp/h.json" \
  "$cli sweep $scene ${args[*]} --no-timing -j 1 -o $tmp/t1.csv" \
  "$cli sweep $scene ${args[*]} --no-timing -j 2 -o $tmp/t2.csv"
cmp -s "$tmp/t1.csv" "$tmp/t2.csv" && echo "tables from -j 1 and -j 2 are identical"
python3 - "$tmp/h.json" "$ntasks" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
m1, m2 = r[0]["median"], r[1]["median"]
n = int(sys.argv[2])
print(f"{n} tasks: median -j 1: {m1:.3f} s ({n/m1:.1f} tasks/s), -j 2: {m2:.3f} s ({n/m2:.1f} tasks/s), speed-up {m1/m2:.2f}x")
PY
