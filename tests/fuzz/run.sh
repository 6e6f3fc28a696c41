#!/usr/bin/env bash
# Build the libFuzzer targets (clang, ASan+UBSan, build-fuzz/) and fuzz each for a while.
#   tests/fuzz/run.sh [--seconds N] [--jobs J] [--long] [--no-build] [TARGET...]
# TARGET: wcon wcon_zip csv npy tierpsy mat5 mat73 scene rft (default: all).
#   --seconds N  fuzzing time per target (default 60)
#   --jobs J     targets fuzzed at the same time (default 2)
#   --long       keep going after a finding (libFuzzer -fork=1 -ignore_crashes/ooms/timeouts), for
#                the long runs; without it the first finding stops that target and fails the run
# Each target starts from its seeds (written by fuzz_seeds, plus the committed fixtures, the
# regression inputs in tests/bad of its format, and ../shared/data's WCON conformance files when
# present) and the corpus kept in build-fuzz/fuzz/corpus/TARGET from earlier runs. Before fuzzing,
# every tests/bad input of the target's format is run once (no crash allowed). Findings go to
# build-fuzz/fuzz/findings/TARGET/; logs to build-fuzz/fuzz/logs/TARGET.log.
# Limits that make a finding: a crash or sanitizer report, a broken library promise (see
# fuzz_common.h), more than 30 s for one input (-timeout: wall time, generous for a busy machine;
# test_bad_limits holds commands to 5 s of CPU), one allocation over 256 MB
# (-malloc_limit_mb) or 1 GB resident (-rss_limit_mb): inputs are at most 64 kB.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
seconds=60 jobs=2 long=0 build=1 targets=()
all=(wcon wcon_zip csv npy tierpsy mat5 mat73 scene rft)
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --long) long=1; shift ;;
    --no-build) build=0; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    -*) echo "run.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
bd=${WC_FUZZ_BUILD:-build-fuzz}  # another build directory for a long run while build-fuzz is rebuilt
if [ $build = 1 ]; then
  command -v clang >/dev/null || { echo "run.sh: clang is needed (Debian: clang libclang-rt-14-dev)" >&2; exit 1; }
  CC=clang CXX=clang++ cmake -S . -B $bd -DCMAKE_BUILD_TYPE=Debug -DWORMCRAWL_FUZZ=ON -DWORMCRAWL_TESTS=OFF \
    -DWORMCRAWL_BENCH=OFF -DWORMCRAWL_PYTHON=OFF >/dev/null
  cmake --build $bd -j"$(nproc)" --target fuzz_seeds $(printf 'fuzz_%s ' "${targets[@]}") >/dev/null
fi
fz=$bd/fuzz
mkdir -p $fz/seeds $fz/corpus $fz/findings $fz/logs
rm -rf $fz/seeds/*
$bd/tests/fuzz/fuzz_seeds $fz/seeds >/dev/null
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1:quarantine_size_mb=64 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/lsan.supp

# the tests/bad inputs of a target's format (mat73: the part after the 512-byte header)
bad_inputs() {
  local t=$1 f
  for f in tests/bad/*; do
    [ -f "$f" ] || continue
    case "$t:$f" in
      wcon:*.wcon|wcon:*.json) echo "$f" ;;
      wcon_zip:*.zip) echo "$f" ;;
      csv:*.csv) echo "$f" ;;
      npy:*.npy) echo "$f" ;;
      tierpsy:*.hdf5|tierpsy:*.h5) echo "$f" ;;
      scene:*.scene) echo "$f" ;;
      rft:*.rft) echo "$f" ;;
      mat5:*.mat) head -c 10 "$f" | grep -q "MATLAB 5" && echo "$f" ;;
      mat73:*.mat) head -c 10 "$f" | grep -q "MATLAB 7" && echo "$f" ;;
    esac
  done
  return 0
}

# seeds of one target
seed() {
  local t=$1 d=$fz/seeds/$1 f
  mkdir -p "$d"
  case $t in
    wcon) cp tests/fixtures/wcon/*.wcon tests/fixtures/render/*.wcon "$d"/
          if [ -d ../shared/data/wcon-conformance ]; then
            for f in ../shared/data/wcon-conformance/*.wcon; do cp "$f" "$d/shared-$(basename "$f")"; done
          fi ;;
    wcon_zip) cp tests/fixtures/wcon/*.zip "$d"/
          [ -d ../shared/data/wcon-conformance ] && cp ../shared/data/wcon-conformance/*.zip "$d"/ ;;
    scene) cp scenes/*.scene "$d"/ ;;
  esac
  for f in $(bad_inputs "$t"); do
    if [ "$t" = mat73 ]; then tail -c +513 "$f" > "$d/bad-$(basename "$f")"; else cp "$f" "$d/bad-$(basename "$f")"; fi
  done
  return 0
}

maxlen() {
  case $1 in
    tierpsy|mat73) echo 65536 ;;
    npy|rft|wcon_zip|mat5) echo 16384 ;;
    *) echo 32768 ;;
  esac
}

dict() {
  case $1 in
    wcon|wcon_zip) echo "-dict=tests/fuzz/wcon.dict" ;;
    npy) echo "-dict=tests/fuzz/npy.dict" ;;
    csv) echo "-dict=tests/fuzz/csv.dict" ;;
    scene) # every section and key of the scene format, from the CLI's own key table
      if [ ! -s $fz/scene.dict ]; then
        "$bd/wormcrawl" run --keys 2>/dev/null | awk '/^\[/ {print "\"" $1 "\""} /^  [a-z]/ {split($1, k, "."); print "\"" k[2] " = \""}' \
          | sort -u > $fz/scene.dict || true
      fi
      [ -s $fz/scene.dict ] && echo "-dict=$fz/scene.dict" ;;
  esac
  return 0
}

run_one() {
  local t=$1 bin=$bd/tests/fuzz/fuzz_$1 log=$fz/logs/$1.log
  mkdir -p "$fz/corpus/$t" "$fz/findings/$t"
  seed "$t"
  : > "$log"
  # the regression inputs first: each must run cleanly
  local reg=() f
  while read -r f; do [ -n "$f" ] && reg+=("$f"); done < <(bad_inputs "$t")
  if [ ${#reg[@]} -gt 0 ]; then
    local tmp
    tmp=$(mktemp -d)
    for f in "${reg[@]}"; do
      if [ "$t" = mat73 ]; then tail -c +513 "$f" > "$tmp/$(basename "$f")"; else cp "$f" "$tmp/"; fi
    done
    if ! "$bin" -runs=1 "$tmp"/* >>"$log" 2>&1; then
      echo "FAIL fuzz_$t: a tests/bad input crashes (see $log)"; rm -rf "$tmp"; return 1
    fi
    rm -rf "$tmp"
  fi
  local opts=(-max_total_time="$seconds" -max_len="$(maxlen "$t")" -timeout=30 -rss_limit_mb=1024
              -malloc_limit_mb=256 -print_final_stats=1 -artifact_prefix="$fz/findings/$t/")
  local d
  d=$(dict "$t")
  [ -n "$d" ] && opts+=("$d")
  [ $long = 1 ] && opts+=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
  local rc=0
  "$bin" "${opts[@]}" "$fz/corpus/$t" "$fz/seeds/$t" >>"$log" 2>&1 || rc=$?
  local execs cov corp nfind
  # (|| true: a log without a statistics line must not end this function under set -e)
  execs=$(grep -a 'stat::number_of_executed_units' "$log" | tail -1 | awk '{print $2}' || true)
  [ -n "$execs" ] || execs=$(grep -aoE '^#[0-9]+' "$log" | tail -1 | tr -d '#' || true)
  cov=$(grep -aoE 'cov: [0-9]+' "$log" | tail -1 | awk '{print $2}' || true)
  corp=$(ls "$fz/corpus/$t" | wc -l)
  nfind=$(ls "$fz/findings/$t" | wc -l)
  printf '%-9s %4ss  execs %-10s cov %-6s corpus %-5s findings %s%s\n' "$t" "$seconds" "${execs:-?}" "${cov:-?}" \
    "$corp" "$nfind" "$([ $rc = 0 ] || echo "  (exit $rc, see $log)")"
  [ $rc = 0 ] && [ $long = 1 -o "$nfind" = 0 ]
}

status=0
running=0
pids=()
for t in "${targets[@]}"; do
  case " ${all[*]} " in *" $t "*) ;; *) echo "run.sh: unknown target $t" >&2; exit 2 ;; esac
  run_one "$t" &
  pids+=($!)
  running=$((running + 1))
  if [ $running -ge "$jobs" ]; then
    wait -n || status=1
    running=$((running - 1))
  fi
done
while [ $running -gt 0 ]; do
  wait -n || status=1
  running=$((running - 1))
done
[ $status = 0 ] && echo "fuzz: all targets clean" || echo "fuzz: FINDINGS (build-fuzz/fuzz/findings)"
exit $status
