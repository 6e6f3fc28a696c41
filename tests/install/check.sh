#!/usr/bin/env bash
# The library as the README documents it, against the installed tree: `cmake --install` into a
# temporary prefix, then the README's example program (tests/install/example.c, which must be
# the README's code block verbatim) built four ways and run on a small WCON file:
#   1. cc app.c $(pkg-config --cflags --libs wormcrawl)          (the README's line, as written)
#   2. cc app.c $(pkg-config --cflags --libs [--static] wormcrawl-static)
#   3. and 4. find_package(wormcrawl) in tests/install/consumer/, shared and static targets.
# Checks that the shared builds load libwormcrawl.so from the prefix and the static ones do not
# need it, and that the installed CLI runs.
#   check.sh BUILD_DIR SOURCE_DIR      (WC_EXTRA_CFLAGS: e.g. the sanitizer flags of that build)
set -euo pipefail
build=$1; src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
DESTDIR= cmake --install "$build" --prefix "$prefix" >/dev/null
fail() { echo "FAIL: $*"; exit 1; }
for f in bin/wormcrawl include/wormcrawl/wormcrawl.h include/wormcrawl/base/base.h include/wormcrawl/rft/rft.h include/wormcrawl/io/io.h; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
libdir=$(dirname "$(find "$prefix" -name 'libwormcrawl.so' | head -1)")
[ -n "$libdir" ] && [ -e "$libdir/libwormcrawl.a" ] || fail "libwormcrawl.so and .a not installed together"
[ -e "$libdir/pkgconfig/wormcrawl.pc" ] && [ -e "$libdir/pkgconfig/wormcrawl-static.pc" ] || fail "no .pc files"
[ -e "$libdir/cmake/wormcrawl/wormcrawlConfig.cmake" ] || fail "no CMake package config"

# the README's example is this file, verbatim
awk '/^## Library use/ { s = 1; next } s && /^## / { exit }
     s && /^```c/ { b = 1; next } s && b && /^```/ { exit } s && b { print }' "$src/README.md" > "$tmp/readme.c"
diff -u "$src/tests/install/example.c" "$tmp/readme.c" || fail "README.md's library example differs from tests/install/example.c"
grep -qF 'cc app.c $(pkg-config --cflags --libs wormcrawl)' "$src/README.md" || fail "README.md lost its pkg-config line"

data="$src/tests/fixtures/render/tiny.wcon"
run_app() { # NAME BINARY [env...]: runs it, checks the answer line
  local out
  out=$(env "${@:3}" "$2" "$data") || fail "$1: exit status $?"
  echo "$1: $out"
  case "$out" in "K = "*" frames") ;; *) fail "$1: unexpected output";; esac
}
needs_lib() { local d; d=$(readelf -d "$1"); [[ $d == *"(NEEDED)"*"[libwormcrawl.so"* ]]; }

export PKG_CONFIG_PATH="$libdir/pkgconfig"
mkdir "$tmp/app"
cp "$src/tests/install/example.c" "$tmp/app/app.c"
cd "$tmp/app"
# 1. exactly the README's command (sanitizer builds add their runtime's flags)
if [ -n "${WC_EXTRA_CFLAGS:-}" ]; then
  cc ${WC_EXTRA_CFLAGS} app.c $(pkg-config --cflags --libs wormcrawl)
else
  cc app.c $(pkg-config --cflags --libs wormcrawl)
fi
needs_lib a.out || fail "pkg-config wormcrawl did not link the shared library"
[[ $(LD_LIBRARY_PATH="$libdir" ldd a.out) == *"=> $libdir/libwormcrawl.so"* ]] || fail "a.out does not load the installed libwormcrawl.so"
run_app "pkg-config wormcrawl" ./a.out LD_LIBRARY_PATH="$libdir"
# 2. the static library
cc -std=c11 ${WC_EXTRA_CFLAGS:-} app.c -o app_static $(pkg-config --cflags --libs wormcrawl-static)
needs_lib app_static && fail "pkg-config wormcrawl-static linked the shared library"
run_app "pkg-config wormcrawl-static" ./app_static
# ... with every dependency's own private libraries too (what a fully static link names: each
# must be installed, e.g. libzip's -lbz2 -llzma -lzstd -lssl on Debian 12/13: scripts/deps.sh)
cc -std=c11 ${WC_EXTRA_CFLAGS:-} app.c -o app_static_all $(pkg-config --cflags --libs --static wormcrawl-static)
run_app "pkg-config --static wormcrawl-static" ./app_static_all
# every object of libwormcrawl.a, not only those the example pulls in: a module whose dependency
# is missing from WC_LIB_PC (so from the .pc files and the CMake package) fails here
cc -std=c11 ${WC_EXTRA_CFLAGS:-} app.c -o app_whole $(pkg-config --cflags wormcrawl-static) \
  -Wl,--whole-archive "$libdir/libwormcrawl.a" -Wl,--no-whole-archive \
  $(pkg-config --libs wormcrawl-static | sed 's/-l:libwormcrawl\.a//') \
  || fail "libwormcrawl.a's objects need more than wormcrawl-static.pc names (a dependency missing from WC_LIB_PC?)"
run_app "every object of libwormcrawl.a" ./app_whole
# 3, 4. find_package(wormcrawl)
cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_C_FLAGS="${WC_EXTRA_CFLAGS:-}" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/consumer" >/dev/null
needs_lib "$tmp/consumer/app_shared" || fail "wormcrawl::wormcrawl is not the shared library"
needs_lib "$tmp/consumer/app_static" && fail "wormcrawl::wormcrawl_static linked the shared library"
run_app "find_package wormcrawl::wormcrawl" "$tmp/consumer/app_shared"   # CMake's build rpath finds it
run_app "find_package wormcrawl::wormcrawl_static" "$tmp/consumer/app_static"
"$prefix/bin/wormcrawl" --version
# the Python package, when built: installed beside the library, importable from there alone
if [ -e "$build/python/wormcrawl/__init__.py" ] && [ -z "${WC_EXTRA_CFLAGS:-}" ]; then  # (sanitizer builds: test_python)
  core=$(find "$prefix" -name '_core*.so' -path '*/wormcrawl/*' | head -1)
  [ -n "$core" ] || fail "the Python package was built but not installed"
  pydir=$(dirname "$(dirname "$core")")
  case "$pydir" in "$prefix"/lib*/python3*/dist-packages) ;; *) fail "Python package installed in $pydir";; esac
  PYTHONPATH="$pydir" /usr/bin/python3 -c 'import sys, wormcrawl
r = wormcrawl.fit(sys.argv[1])
print("python (installed):", wormcrawl.__file__.startswith(sys.argv[2]), "K =", r["K"])
assert wormcrawl.__file__.startswith(sys.argv[2])' "$data" "$pydir" || fail "the installed Python package does not work"
fi
