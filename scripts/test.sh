#!/usr/bin/env bash
# Build wormcrawl and run the whole test suite (CTest + cmocka).
#   scripts/test.sh             Release build in build/, all tests
#   scripts/test.sh --sanitize  ASan+UBSan Debug build in build-asan/, all tests
# Tests that need ../shared/data (beside the checkout) print "SKIP: ..." when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
if [ "${1:-}" = "--sanitize" ]; then
  dir=build-asan
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Debug -DWORMCRAWL_SANITIZE=ON >/dev/null
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp  # third-party leaks only, each justified there
else
  dir=build
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$dir" -j"$(nproc)"
status=0
# (valgrind memcheck, label memcheck, is run by .ci/run: ctest --test-dir build -L memcheck)
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" -LE memcheck || status=$?
# show what was skipped (e.g. tests that need ../shared/data when it is absent)
log="$dir/Testing/Temporary/LastTest.log"
if [ -f "$log" ] && grep -qE 'SKIP( \([^)]*\))?: ' "$log"; then
  echo "skipped checks:"
  grep -hoE 'SKIP( \([^)]*\))?: [^\\]*' "$log" | sort | uniq -c
fi
exit $status
