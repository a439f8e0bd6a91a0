#!/usr/bin/env bash
# Installs HiGHS (the MILP solver of the day-ahead schedule) once, as a shared library under
# /usr/local:
#   bash tests/install-highs.sh
# Why: `highs-sys` (with its `discover` feature, enabled by the schedule crate) finds an installed
# HiGHS through pkg-config and then only generates its bindings from the installed headers;
# without one it compiles HiGHS's C++ sources itself in every cargo profile that needs it.
#
# Where from: the library the HiGHS project builds and publishes on PyPI as the `highsbox` wheel
# (version and hash pinned in tests/requirements-highs.txt): a 10 MB download, where compiling
# HiGHS from source took about four minutes of a fresh machine's two cores. The wheel's own
# pkg-config file names its build machine's folders, so this script writes one for /usr/local.
# Where no such wheel exists (another platform) or the download fails, HiGHS is built from the
# source the locked `highs-sys` vendors, with the options highs-sys's own build uses.
# Run by tests/setup-system.sh. Without this script the build still works, only slower.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
prefix=/usr/local
pinned=$(sed -n 's/^highsbox==\([0-9.]*\).*/\1/p' "$root/tests/requirements-highs.txt")

# The wheel is built for x86_64 Linux; elsewhere any installed HiGHS (the source build below) does.
wheel_platform=false
[[ "$(uname -s)-$(uname -m)" == Linux-x86_64 ]] && wheel_platform=true

if pkg-config --exists highs 2>/dev/null; then
    found=$(pkg-config --modversion highs)
    if [[ "$found" == "$pinned" ]] || ! $wheel_platform; then
        exit 0
    fi
    echo "install-highs: HiGHS $found is installed; the project's is $pinned: installing it under $prefix"
fi

sudo_cmd=()
[[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

from_wheel() {
    python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
        --require-hashes -r "$root/tests/requirements-highs.txt" -d "$work/wheel" || return 1
    python3 -m zipfile -e "$work"/wheel/highsbox-*.whl "$work/unpacked" || return 1
    local dist
    dist=$(find "$work/unpacked" -type d -name highs_dist | head -n 1)
    [[ -n "$dist" && -f "$dist/lib/libhighs.so" && -f "$dist/include/highs/interfaces/highs_c_api.h" ]] \
        || { echo "install-highs: the wheel has no libhighs.so or C API header" >&2; return 1; }
    # Only what linking and the bindings need: the library and the headers (the wheel's command-line
    # solver and its optional BLAS, used by the HiPO interior point solver, are not).
    "${sudo_cmd[@]}" install -d "$prefix/lib/pkgconfig" "$prefix/include"
    "${sudo_cmd[@]}" install -m 0755 "$dist/lib/libhighs.so" "$prefix/lib/libhighs.so"
    "${sudo_cmd[@]}" cp -R "$dist/include/highs" "$dist/include/highs_export.h" "$prefix/include/"
    cat >"$work/highs.pc" <<EOF
prefix=$prefix
libdir=\${prefix}/lib
includedir=\${prefix}/include/highs

Name: HiGHS
Description: Linear Optimization Software (highsbox wheel $pinned)
Version: $pinned
Libs: -L\${libdir} -lhighs
Cflags: -I\${includedir} -I\${prefix}/include
EOF
    "${sudo_cmd[@]}" install -m 0644 "$work/highs.pc" "$prefix/lib/pkgconfig/highs.pc"
}

from_source() {
    # The vendored source of the locked highs-sys (`cargo metadata` downloads and unpacks it).
    local manifest src
    manifest=$(cd "$root" && cargo metadata --format-version 1 --locked 2>/dev/null | python3 -c '
import json, sys
meta = json.load(sys.stdin)
print(next(p["manifest_path"] for p in meta["packages"] if p["name"] == "highs-sys"))')
    src="$(dirname "$manifest")/HiGHS"
    [[ -f "$src/CMakeLists.txt" ]] || { echo "install-highs: no HiGHS source at $src" >&2; exit 1; }
    # The options highs-sys's own build uses (Release, FAST_BUILD, no zlib, no LTO, no
    # executables), shared.
    cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DFAST_BUILD=ON \
        -DBUILD_SHARED_LIBS=ON -DBUILD_CXX_EXE=OFF -DBUILD_EXAMPLES=OFF -DZLIB=OFF \
        -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=FALSE -DCMAKE_INSTALL_PREFIX="$prefix" \
        -DCMAKE_INSTALL_LIBDIR=lib >/dev/null
    cmake --build "$work/build" --parallel "$(nproc)" >/dev/null
    "${sudo_cmd[@]}" cmake --install "$work/build" >/dev/null
}

if $wheel_platform && from_wheel; then
    how="from the highsbox wheel"
else
    echo "install-highs: no usable highsbox wheel here; building HiGHS from highs-sys's source (minutes)"
    from_source
    how="built from highs-sys's vendored source"
fi
"${sudo_cmd[@]}" ldconfig
pkg-config --exists highs || { echo "install-highs: installed, but pkg-config does not find highs" >&2; exit 1; }
echo "install-highs: HiGHS $(pkg-config --modversion highs) installed under $prefix ($how)"
