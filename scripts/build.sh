#!/usr/bin/env bash
# Configures and builds sgalign into ./build (Release with debug info, warnings as errors).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=${SGALIGN_JOBS:-$(nproc)}
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSGALIGN_WERROR=ON >/dev/null
cmake --build "$root/build" -j "$jobs"
