#!/usr/bin/env bash
# The io and service test suites under AddressSanitizer and UndefinedBehaviorSanitizer, in the
# clang build folder that also holds the fuzz targets (build-fuzz, SGALIGN_FUZZ=ON: every library
# compiled with -fsanitize=address,undefined and libFuzzer's coverage hooks, which are no-ops in
# a test program). Builds only the programs of those suites (sgalign_suite_io,
# sgalign_suite_service) and the fuzz targets, so that fuzz/run.sh --no-build can follow.
# The `sgalign inspect` tests (label cli) need the whole command-line tool and run in the normal
# build only. Used by .ci/run; docs/reliability.md has the figures.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SGALIGN_FUZZ_BUILD:-$root/build-fuzz}
jobs=${SGALIGN_JOBS:-$(nproc)}
"$root/scripts/install-deps.sh"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSGALIGN_FUZZ=ON -DSGALIGN_WERROR=ON -DSGALIGN_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target sgalign_suite_io sgalign_suite_service sgalign_fuzzers
cd "$build"
# Any report fails its test: ASan and LSan abort, UBSan is built without recovery.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --output-on-failure -j "$jobs" -L '^(io|service)$' -LE '^cli$'
