#!/usr/bin/env bash
# Configures and builds refold into build/ (Release, ccache when present).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${REFOLD_BUILD_DIR:-build}
# ccache: relative paths so clones in other folders (CI) hit the same cache; precompiled
# headers need the pch sloppiness to be cached at all.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "${REFOLD_JOBS:-$(nproc)}" "$@"
