#!/usr/bin/env bash
# Installs what is missing, builds with -Werror and runs every test suite through CTest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
cd "$root/build"
ctest --output-on-failure -j "${SGALIGN_JOBS:-$(nproc)}"
