#!/usr/bin/env bash
# Installs what is missing, checks that no include crosses a layer upward and that the alignment's
# decision code stays small (before the build, as they take a second), builds with -Werror and runs every test suite through CTest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
/usr/bin/python3 "$root/scripts/check-layers.py" "$root"
/usr/bin/python3 "$root/scripts/decision-code-size.py"
"$root/scripts/build.sh"
cd "$root/build"
ctest --output-on-failure -j "${SGALIGN_JOBS:-$(nproc)}"
