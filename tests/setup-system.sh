#!/usr/bin/env bash
# Installs the Debian packages the build needs when they are missing (run by tests/run-all.sh
# and before README's main job):
#   bash tests/setup-system.sh
set -euo pipefail

# System packages: libclang generates the bindings of HiGHS (highs-sys) and of the `fmi` crate;
# cmake builds HiGHS where its wheel does not fit (tests/install-highs.sh); libzstd-dev is the
# zstd the `fmi` crate's zip links (tests/run-all.sh sets ZSTD_SYS_USE_PKG_CONFIG, instead of
# compiling zstd's C sources); pkg-config, fontconfig and a font let plotters draw the text of
# the PNG figures of `ies run`.
missing=()
for pkg in cmake libclang-dev pkg-config libzstd-dev libfontconfig1-dev fontconfig fonts-dejavu-core chromium; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
# npm: the machine's Node.js usually brings its own (not Debian's package, which would conflict).
command -v npm >/dev/null 2>&1 || missing+=(npm)
if (( ${#missing[@]} )); then
    sudo_cmd=()
    [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
    "${sudo_cmd[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
fi

# The results page's plotly.js and its browser test's playwright-core (web/package.json),
# downloaded while HiGHS installs.
npm_log=$(mktemp)
(cd "$(dirname "$0")/../web" && npm install --silent --no-audit --no-fund) >"$npm_log" 2>&1 &
npm_pid=$!

# HiGHS as a shared library under /usr/local (the HiGHS project's build, from its highsbox
# wheel), so cargo does not compile its C++ sources in every profile.
bash "$(dirname "$0")/install-highs.sh"

if ! wait "$npm_pid"; then
    cat "$npm_log" >&2
    echo "setup-system: npm install in web/ failed" >&2
    exit 1
fi
cat "$npm_log"
rm -f "$npm_log"
