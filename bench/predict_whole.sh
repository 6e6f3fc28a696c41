#!/usr/bin/env bash
# predict and fit of one 3,000-frame recording timed as a user runs them: the whole process, from
# exec to exit (start-up, reading, fitting, printing), beside Crawl_Model's fit of the same frames
# under GNU Octave.
#   bench/predict_whole.sh [BUILD_DIR=build] [RUNS=40]
# Data, made in a temporary folder (nothing is kept):
#   n2.wcon, n2.csv  the first 3,000 frames of ../shared/data/eigenworms/N2_2010-10-01___11_43_48.mat
#                    (wormcrawl convert; the frames bench/octave_fit_bench.m fits, 5.4 MB: the
#                    reconstructed coordinates print with 17 digits);
#   wt2.wcon         a 3,000-frame recording as a Worm Tracker 2 export writes it (bench_paper gen:
#                    real postures moved by RFT, coordinates rounded to 1 nm; 2.9 MB).
# Per command: hyperfine's median wall time and mean user+system time (RUNS runs), and the
# instructions executed (callgrind), all of them and before main() (start-up).
# Octave: OCTAVE_S seconds for its fit of the same frames (default 72.6, the median of
# BENCHMARKS.md's RFT table; 26 in issue 14's measurement); with CRAWL_MODEL_DIR and MOTIF_DIR set
# it is measured now (bench/octave_fit_bench.m, BENCH_RUNS runs). Load: the machine is shared, so
# the load average is printed beside the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
runs=${2:-40}
shared=${SHARED_DATA:-../shared/data}
n2="$shared/eigenworms/N2_2010-10-01___11_43_48.mat"
[ -f "$n2" ] || { echo "bench: $n2 is absent (needs ../shared/data)" >&2; exit 1; }
command -v hyperfine >/dev/null || { echo "bench: needs hyperfine" >&2; exit 1; }
cli=$(realpath "$build/wormcrawl")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$cli" convert "$n2" --frames 3000 -o "$tmp/n2.wcon" -q
"$cli" convert "$tmp/n2.wcon" -o "$tmp/n2.csv" -q
SHARED_DATA="$shared" "$build/bench/bench_paper" gen "$tmp/gen" 1 3000 >/dev/null
cp "$tmp/gen/wcon/rec_0000.wcon" "$tmp/wt2.wcon"
oct=${OCTAVE_S:-72.6}
oct_src="BENCHMARKS.md (RFT table)"
if command -v octave-cli >/dev/null && [ -n "${CRAWL_MODEL_DIR:-}" ] && [ -n "${MOTIF_DIR:-}" ]; then
  out=$(SHARED_DATA="$shared" BENCH_RUNS=${BENCH_RUNS:-3} octave-cli bench/octave_fit_bench.m 2>&1)
  oct=$(echo "$out" | awk '/median wall time/ {for (i=1;i<=NF;i++) if ($i=="kinematics+fit") {print $(i+1); exit}}')
  oct_src="measured now"
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "Octave's fit of the 3,000 frames: $oct s ($oct_src)"
printf '%-44s %8s %8s %8s %12s %11s %9s\n' command size_MB wall_ms cpu_ms instructions before_main x_Octave
row() { # label, file or -, args...
  local label=$1 file=$2; shift 2
  local mb=- med cpu ins pre
  [ "$file" != - ] && mb=$(stat -c %s "$file" | awk '{printf "%.1f", $1 / 1e6}')
  hyperfine -N --warmup 3 --runs "$runs" --export-json "$tmp/h.json" "$cli $*" >/dev/null 2>&1
  read -r med cpu < <(python3 -c 'import json,sys
r=json.load(open(sys.argv[1]))["results"][0]
print("%.1f %.1f" % (1e3*r["median"], 1e3*(r["user"]+r["system"])))' "$tmp/h.json")
  ins=- pre=-
  if command -v valgrind >/dev/null; then
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$cli" "$@" >/dev/null 2>"$tmp/vg.txt"
    ins=$(awk '/Collected/{print $NF}' "$tmp/vg.txt")
    local m
    m=$(callgrind_annotate --inclusive=yes "$tmp/cg.out" 2>/dev/null | awk '/:main \[/ {gsub(",", "", $1); print $1; exit}')
    [ -n "$m" ] && pre=$((ins - m))
  fi
  printf '%-44s %8s %8s %8s %12s %11s %9s\n' "$label" "$mb" "$med" "$cpu" "$ins" "$pre" \
    "$(awk -v o="$oct" -v w="$med" 'BEGIN {printf "%.0f", o * 1000 / w}')"
}
row "--version" - --version
row "--help" - --help
row "predict wt2.wcon --json" "$tmp/wt2.wcon" predict "$tmp/wt2.wcon" --json
row "predict n2.wcon --json" "$tmp/n2.wcon" predict "$tmp/n2.wcon" --json
row "predict n2.csv --json" "$tmp/n2.csv" predict "$tmp/n2.csv" --json
row "fit wt2.wcon -o fit.csv" "$tmp/wt2.wcon" fit "$tmp/wt2.wcon" -o "$tmp/fit.csv"
row "fit n2.csv -o fit.csv" "$tmp/n2.csv" fit "$tmp/n2.csv" -o "$tmp/fit.csv"
echo "(x_Octave: Octave's fit time over the whole process's median wall time)"
