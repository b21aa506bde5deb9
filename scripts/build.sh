#!/usr/bin/env bash
# Configures and builds refold into build/ (Release, ccache when present).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${REFOLD_BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "${REFOLD_JOBS:-$(nproc)}" "$@"
