#!/usr/bin/env bash
# Tests the Debian mirror selection of deploy/lib/podman-env.sh (debian_mirror,
# debian_security_mirror) on apt sources written to a temporary folder (SGALIGN_APT_ROOT), so
# the machine's own apt configuration plays no part:
#   one-line sources.list and deb822 *.sources: the bookworm / bookworm-security main source
#     is taken, past comments, deb-src, disabled stanzas and third-party repositories;
#   no such source: both fail, print nothing and name the variable to set;
#   SGALIGN_DEBIAN_MIRROR / SGALIGN_DEBIAN_SECURITY_MIRROR set: they win over the apt sources;
#   base_rootfs_build without a mirror fails before it runs debootstrap.
# The hosts are reserved names (RFC 6761 .invalid): nothing is fetched. Run by
# deploy/check-manifests.sh; exits non-zero if a case fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
# shellcheck source=deploy/lib/podman-env.sh
source "$root/deploy/lib/podman-env.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unset SGALIGN_DEBIAN_MIRROR SGALIGN_DEBIAN_SECURITY_MIRROR
failed=0

# expect CASE WANT FUNCTION: FUNCTION succeeds and prints WANT.
expect() {
  local name=$1 want=$2 fn=$3 got rc=0
  got=$("$fn" 2>"$tmp/stderr") || rc=$?
  if [ "$rc" -ne 0 ] || [ "$got" != "$want" ]; then
    echo "FAIL $name: $fn printed '$got' (exit $rc) instead of '$want'" >&2
    cat "$tmp/stderr" >&2
    failed=1
  else
    echo "ok   $name: $fn -> $got"
  fi
}

# expect_failure CASE VARIABLE FUNCTION: FUNCTION fails, prints nothing on stdout and names
# VARIABLE on stderr.
expect_failure() {
  local name=$1 variable=$2 fn=$3 got rc=0
  got=$("$fn" 2>"$tmp/stderr") || rc=$?
  if [ "$rc" -eq 0 ] || [ -n "$got" ] || ! grep -qw "$variable" "$tmp/stderr"; then
    echo "FAIL $name: $fn exited $rc, printed '$got', stderr '$(cat "$tmp/stderr")';" \
         "expected a failure naming $variable" >&2
    failed=1
  else
    echo "ok   $name: $fn fails: $(cat "$tmp/stderr")"
  fi
}

# apt_root NAME: an empty apt configuration folder under $tmp/NAME, made the one read.
apt_root() {
  mkdir -p "$tmp/$1/etc/apt/sources.list.d"
  SGALIGN_APT_ROOT=$tmp/$1
}

mirror=http://apt.example.invalid/debian
security=http://security.example.invalid/debian-security

echo "-- one-line sources.list"
apt_root oneline
cat >"$SGALIGN_APT_ROOT/etc/apt/sources.list" <<LIST
# deb http://commented.example.invalid/debian bookworm main
deb-src http://source.example.invalid/debian bookworm main
deb [arch=amd64 signed-by=/usr/share/keyrings/vendor.gpg] http://vendor.example.invalid/linux/debian bookworm stable
deb http://vendor.example.invalid/apt vendor-bookworm main
deb [ arch=amd64 ] $mirror bookworm main contrib  # the Debian archive
deb $mirror bookworm-updates main
deb $security bookworm-security main
LIST
expect "one-line" "$mirror" debian_mirror
expect "one-line" "$security" debian_security_mirror

echo "-- deb822 sources.list.d/*.sources"
apt_root deb822
cat >"$SGALIGN_APT_ROOT/etc/apt/sources.list.d/debian.sources" <<SOURCES
Types: deb
URIs: http://disabled.example.invalid/debian
Suites: bookworm bookworm-security
Components: main
Enabled: no

Types: deb-src
URIs: http://source.example.invalid/debian
Suites: bookworm
Components: main

Types: deb
URIs: http://vendor.example.invalid/linux/debian
Suites: bookworm
Components: stable
Signed-By:
 -----BEGIN PGP PUBLIC KEY BLOCK-----
 .
 Suites: bookworm
 Components: main
 -----END PGP PUBLIC KEY BLOCK-----

types: deb deb-src
# a comment inside a stanza
URIs: $mirror http://second.example.invalid/debian
Suites: bookworm bookworm-updates
Components: main contrib

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
SOURCES
# A one-line file of the same folder with no Debian source: read, and nothing taken from it.
echo "deb http://vendor.example.invalid/apt stable main" \
  >"$SGALIGN_APT_ROOT/etc/apt/sources.list.d/vendor.list"
expect "deb822" "$mirror" debian_mirror
expect "deb822" "$security" debian_security_mirror

echo "-- no Debian source"
apt_root empty
expect_failure "no apt sources" SGALIGN_DEBIAN_MIRROR debian_mirror
expect_failure "no apt sources" SGALIGN_DEBIAN_SECURITY_MIRROR debian_security_mirror
apt_root vendor-only
echo "deb http://vendor.example.invalid/linux/debian bookworm stable" \
  >"$SGALIGN_APT_ROOT/etc/apt/sources.list"
expect_failure "third-party sources only" SGALIGN_DEBIAN_MIRROR debian_mirror
expect_failure "third-party sources only" SGALIGN_DEBIAN_SECURITY_MIRROR debian_security_mirror
SGALIGN_APT_ROOT=$tmp/absent
expect_failure "no apt folder" SGALIGN_DEBIAN_MIRROR debian_mirror

echo "-- the variables win"
SGALIGN_APT_ROOT=$tmp/oneline
SGALIGN_DEBIAN_MIRROR=http://override.example.invalid/debian
expect "SGALIGN_DEBIAN_MIRROR over apt" "$SGALIGN_DEBIAN_MIRROR" debian_mirror
expect "security from apt beside SGALIGN_DEBIAN_MIRROR" "$security" debian_security_mirror
SGALIGN_DEBIAN_SECURITY_MIRROR=http://override.example.invalid/debian-security
expect "SGALIGN_DEBIAN_SECURITY_MIRROR over apt" "$SGALIGN_DEBIAN_SECURITY_MIRROR" \
  debian_security_mirror
SGALIGN_APT_ROOT=$tmp/empty
expect "SGALIGN_DEBIAN_MIRROR without apt sources" "$SGALIGN_DEBIAN_MIRROR" debian_mirror
expect "SGALIGN_DEBIAN_SECURITY_MIRROR without apt sources" "$SGALIGN_DEBIAN_SECURITY_MIRROR" \
  debian_security_mirror
unset SGALIGN_DEBIAN_MIRROR SGALIGN_DEBIAN_SECURITY_MIRROR

echo "-- base_rootfs_build without a mirror"
# A stand-in debootstrap that records a call: it must not be reached.
mkdir -p "$tmp/bin"
printf '#!/bin/sh\ntouch "%s/debootstrap-called"\n' "$tmp" >"$tmp/bin/debootstrap"
chmod +x "$tmp/bin/debootstrap"
SGALIGN_APT_ROOT=$tmp/empty
rc=0
(PATH=$tmp/bin:$PATH; base_rootfs_build "$tmp/rootfs.tar") >"$tmp/build.out" 2>&1 || rc=$?
if [ "$rc" -eq 0 ] || [ -e "$tmp/debootstrap-called" ] ||
   compgen -G "$tmp/rootfs.tar*" >/dev/null || ! grep -qw SGALIGN_DEBIAN_MIRROR "$tmp/build.out"; then
  echo "FAIL base_rootfs_build: exit $rc, output '$(cat "$tmp/build.out")'; expected a failure" \
       "naming SGALIGN_DEBIAN_MIRROR, before debootstrap, with nothing made" >&2
  failed=1
else
  echo "ok   base_rootfs_build fails before debootstrap: $(cat "$tmp/build.out")"
fi

[ "$failed" = 0 ] || { echo "podman-env mirror selection: FAILED" >&2; exit 1; }
echo "podman-env mirror selection: all cases passed"
