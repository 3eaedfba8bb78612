#!/usr/bin/env bash
# Installs what is missing, checks that no include crosses a layer upward (before the build, as
# it takes a second), builds with -Werror and runs every test suite through CTest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
/usr/bin/python3 "$root/scripts/check-layers.py" "$root"
"$root/scripts/build.sh"
cd "$root/build"
ctest --output-on-failure -j "${SGALIGN_JOBS:-$(nproc)}"
