#!/bin/sh
# Prints, one a line, the Debian packages that hold the shared libraries the given binaries
# load (ldd, then dpkg -S). The runtime stage of deploy/Dockerfile installs exactly these.
# Fails when a library is missing or belongs to no package (it would be missing at run time).
set -eu
[ "$#" -gt 0 ] || { echo "usage: $0 BINARY..." >&2; exit 2; }
libs=$(mktemp)
packages=$(mktemp)
trap 'rm -f "$libs" "$packages"' EXIT
for binary in "$@"; do
  [ -f "$binary" ] || { echo "no such binary: $binary" >&2; exit 1; }
  if ldd "$binary" | grep -q 'not found'; then
    ldd "$binary" | grep 'not found' >&2
    exit 1
  fi
  ldd "$binary" | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' >>"$libs"
done
for lib in $(sort -u "$libs"); do
  real=$(readlink -f "$lib")
  # Debian 12 merges /lib into /usr/lib; dpkg knows a file under the name its package used.
  package=""
  for candidate in "$lib" "$real" "${real#/usr}" "/usr${real}"; do
    package=$(dpkg -S "$candidate" 2>/dev/null | head -n 1 | cut -d: -f1) && [ -n "$package" ] && break
  done
  [ -n "$package" ] || { echo "no package holds $lib" >&2; exit 1; }
  echo "$package" >>"$packages"
done
sort -u "$packages"
