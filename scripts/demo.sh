#!/usr/bin/env bash
# The main job end to end: install, build, generate a small 3RScan-like benchmark, inspect it
# and print its statistics.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
out=${SGALIGN_DEMO_DIR:-$root/out/demo}
rm -rf "$out"
"$root/build/client/sgalign" generate --preset small --seed 1 --out "$out/data"
"$root/build/client/sgalign" stats "$out/data"
