#!/usr/bin/env bash
# Builds refold and runs every test (unit tests and CLI tests) through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --test-dir "${REFOLD_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)" "$@"
