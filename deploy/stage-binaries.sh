#!/bin/sh
# Stages the three binaries of a build folder for the image: BUILD_DIR/service/sgalign-server,
# BUILD_DIR/worker/sgalign-worker and BUILD_DIR/client/sgalign go to OUT_DIR/bin/ with their
# debug information stripped (symbols kept, for stack traces), the map viewer's files go to
# OUT_DIR/share/sgalign/viewer/, and OUT_DIR/runtime-packages.txt
# lists the Debian packages that hold the shared libraries they load (runtime-packages.sh:
# ldd, then dpkg -S), so it has to run where the binaries were built. deploy/Dockerfile's
# build stage runs it; for an image of binaries built on a Debian 12 host (scripts/build.sh),
# run it on that host and pass OUT_DIR as the build context `binaries` (docs/deploy.md).
set -eu
[ "$#" = 2 ] || { echo "usage: $0 BUILD_DIR OUT_DIR" >&2; exit 2; }
build=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out/bin"
for binary in service/sgalign-server worker/sgalign-worker client/sgalign; do
  [ -x "$build/$binary" ] || { echo "no executable $build/$binary" >&2; exit 1; }
  install -m 0755 "$build/$binary" "$out/bin/"
  strip --strip-debug "$out/bin/${binary##*/}"
done
# The map viewer's files (page, script, three.js) that sgalign-server serves at /viewer, found
# from /usr/local/bin at ../share/sgalign/viewer; the folder stays empty for a build without
# them (no libjs-three at configure time: the server then says it has no viewer).
mkdir -p "$out/share/sgalign/viewer"
if [ -f "$build/service/viewer/index.html" ]; then
  cp "$build"/service/viewer/* "$out/share/sgalign/viewer/"
fi
sh "$here/runtime-packages.sh" "$out/bin/sgalign-server" "$out/bin/sgalign-worker" \
  "$out/bin/sgalign" >"$out/runtime-packages.txt"
