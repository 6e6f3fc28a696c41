#!/usr/bin/env bash
# Every installed header compiles on its own: a translation unit holding nothing but
#   #include "HEADER"  (twice: the include guard works)
# compiled with the project's warnings as errors, as C11 and (when a C++ compiler is there) as
# C++17, with only the repository root on the include path; and no installed header includes a
# private one (*_priv.h). Run by CTest (test_headers) with the list CMake installs.
#   bash tests/headers/check.sh SRC_ROOT CC [CXX] -- HEADER...
set -uo pipefail
src=$1; cc=$2; shift 2
cxx=
if [ "${1:-}" != "--" ]; then cxx=$1; shift; fi
[ "${1:-}" = "--" ] && shift
[ $# -gt 0 ] || { echo "check.sh: no headers given"; exit 2; }
fail=0
for h in "$@"; do
  bad=0
  unit=$(printf '#include "%s"\n#include "%s"\nint wc_header_check_%s;\n' "$h" "$h" "$(echo "$h" | tr -c 'A-Za-z0-9\n' _)")
  if ! echo "$unit" | "$cc" -std=c11 -Wall -Wextra -Werror -Wpedantic -Wshadow -Wstrict-prototypes -I "$src" \
      -fsyntax-only -x c - 2>/tmp/wc_header_err.$$; then
    echo "FAIL: $h does not compile on its own (C):"; sed 's/^/    /' /tmp/wc_header_err.$$; bad=1
  fi
  if [ -n "$cxx" ] && command -v "$cxx" >/dev/null 2>&1; then
    if ! echo "$unit" | "$cxx" -std=c++17 -Wall -Wextra -Werror -I "$src" -fsyntax-only -x c++ - 2>/tmp/wc_header_err.$$; then
      echo "FAIL: $h does not compile on its own (C++):"; sed 's/^/    /' /tmp/wc_header_err.$$; bad=1
    fi
  fi
  if grep -nE '#include +"[^"]*_priv\.h"' "$src/$h"; then
    echo "FAIL: $h (installed) includes a private header"; bad=1
  fi
  if [ $bad = 0 ]; then echo "ok: $h"; else fail=1; fi
done
rm -f /tmp/wc_header_err.$$
exit $fail
