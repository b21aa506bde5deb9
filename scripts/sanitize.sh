#!/usr/bin/env bash
# Builds refold with AddressSanitizer and UndefinedBehaviorSanitizer (Debug, -O1, gcc) in
# build-asan and runs tests under them; any report fails the run (docs/reliability.md).
#   scripts/sanitize.sh          the libraries without LibTorch and their tests: core, manip,
#                                render, sim, data, perception
#   scripts/sanitize.sh --all    every test, the CLI tests and the Python tests too (compiles the
#                                LibTorch modules at -O1 with ASan: much longer; LibTorch itself is
#                                not instrumented), except the check of the committed reports
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-asan
all=false
[ "${1:-}" = "--all" ] && all=true
export CCACHE_BASEDIR=$PWD
flags="-O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
tests=(core_test manip_test render_test sim_test data_test perception_test)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1}
# leaks inside third-party libraries that refold cannot free (HDF5's failed H5Fopen)
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export REFOLD_SOURCE_DIR=$PWD
start=$(date +%s)
if $all; then
  cmake --build "$build" -j "${REFOLD_JOBS:-$(nproc)}"
  # reports_cli_test compares with the committed reports, made by the Release build: -O1
  # rounds differently, so a fold may end elsewhere without any fault
  ctest --test-dir "$build" -j1 --output-on-failure -E '^(python_bindings|reports_cli_test)$'
  # Python loads the instrumented module after its own start, so the sanitizers' runtimes are
  # preloaded, and the interpreter's own leaks at exit are not refold's
  echo "sanitize: python_bindings"
  LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)" \
    ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 PYTHONPATH="$PWD/$build/python" \
    REFOLD_CLI="$PWD/$build/refold" python3 -m pytest -q -p no:cacheprovider python/tests
else
  cmake --build "$build" -j "${REFOLD_JOBS:-$(nproc)}" --target "${tests[@]}"
  for t in "${tests[@]}"; do
    bin=$(find "$build/src" -name "$t" -type f -perm -u+x | head -1)
    echo "sanitize: $t"
    "$bin" --gtest_brief=1
  done
fi
echo "sanitize: clean ($(( $(date +%s) - start )) s)"
