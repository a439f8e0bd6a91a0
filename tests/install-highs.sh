#!/usr/bin/env bash
# Installs HiGHS (the MILP solver of the day-ahead schedule) once, as a shared library under
# /usr/local, from the source the `highs-sys` crate vendors (the version Cargo.lock names):
#   bash tests/install-highs.sh
# Why: `highs-sys` (with its `discover` feature, enabled by the schedule crate) finds an installed
# HiGHS through pkg-config and then only generates its bindings; without one it compiles HiGHS's
# C++ sources itself in every cargo profile that needs it (clippy's check, the tests, release),
# which was most of a fresh machine's test run. Without this script the build still works, only
# slower. Run by tests/setup-system.sh.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

if pkg-config --exists highs 2>/dev/null; then
    exit 0
fi

# The vendored source of the locked highs-sys (`cargo metadata` downloads and unpacks it).
manifest=$(cd "$root" && cargo metadata --format-version 1 --locked 2>/dev/null | python3 -c '
import json, sys
meta = json.load(sys.stdin)
print(next(p["manifest_path"] for p in meta["packages"] if p["name"] == "highs-sys"))')
src="$(dirname "$manifest")/HiGHS"
[[ -f "$src/CMakeLists.txt" ]] || { echo "install-highs: no HiGHS source at $src" >&2; exit 1; }

sudo_cmd=()
[[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
# The options highs-sys's own build uses (Release, FAST_BUILD, no zlib, no LTO, no executables),
# shared.
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DFAST_BUILD=ON -DBUILD_SHARED_LIBS=ON \
    -DBUILD_CXX_EXE=OFF -DBUILD_EXAMPLES=OFF -DZLIB=OFF -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=FALSE \
    -DCMAKE_INSTALL_PREFIX=/usr/local \
    -DCMAKE_INSTALL_LIBDIR=lib >/dev/null
cmake --build "$build" --parallel "$(nproc)" >/dev/null
"${sudo_cmd[@]}" cmake --install "$build" >/dev/null
"${sudo_cmd[@]}" ldconfig
pkg-config --exists highs || { echo "install-highs: installed, but pkg-config does not find highs" >&2; exit 1; }
echo "install-highs: HiGHS $(pkg-config --modversion highs) installed under /usr/local"
