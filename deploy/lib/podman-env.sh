# Sourced by deploy/podman-test.sh: podman configuration for machines without a container
# daemon, registry or systemd, and the local Debian 12 base image.
#
#   podman_configure DIR    writes DIR/containers.conf and exports CONTAINERS_CONF
#   debian_mirror           the Debian mirror: $SGALIGN_DEBIAN_MIRROR, else the one the
#                           machine's apt sources name for bookworm; fails if neither
#   debian_security_mirror  the same for bookworm-security ($SGALIGN_DEBIAN_SECURITY_MIRROR)
#   base_image_import TAG   imports a debootstrap minbase bookworm rootfs as TAG; the rootfs
#                           tarball is cached in $SGALIGN_DEPLOY_CACHE (refreshed after
#                           $SGALIGN_BASE_MAX_AGE_DAYS days, or always with SGALIGN_REFRESH_BASE=1)

podman_configure() {
  local dir=$1 nofile nproc
  nofile=$(ulimit -Hn)
  nproc=$(ulimit -Hu)
  # Default ulimits above the machine's hard limits make every container start fail.
  [ "$nofile" = unlimited ] && nofile=1048576
  if [ "$nproc" = unlimited ] || [ "$nproc" -gt 32768 ]; then nproc=32768; fi
  cat >"$dir/containers.conf" <<CONF
[containers]
default_ulimits = ["nofile=${nofile}:${nofile}", "nproc=${nproc}:${nproc}"]

[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
CONF
  export CONTAINERS_CONF=$dir/containers.conf
}

# The apt sources read: ${SGALIGN_APT_ROOT}/etc/apt/sources.list, then the *.list (one-line)
# and *.sources (deb822) files of ${SGALIGN_APT_ROOT}/etc/apt/sources.list.d by name, as apt
# reads them. SGALIGN_APT_ROOT is empty (the machine's own /etc/apt) but for tests.
#
# apt_source_uri SUITE prints the first URI of an enabled `deb` source (not deb-src) that has
# SUITE and the component main, or nothing. The suite, not the URL's path, tells the Debian
# archive from the other repositories a machine may have (a third-party repository named
# .../debian with suite bookworm has its own components, not main).
apt_source_uri() {
  local suite=$1 etc=${SGALIGN_APT_ROOT:-}/etc/apt file
  for file in "$etc/sources.list" "$etc"/sources.list.d/*; do
    [ -f "$file" ] || continue
    case $file in
      *.list)
        # deb [options] URI SUITE COMPONENT...; everything from a # on is a comment.
        awk -v suite="$suite" '
          { sub(/#.*/, "") }
          $1 == "deb" {
            i = 2
            if ($i ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
            if ($(i + 1) != suite) next
            for (j = i + 2; j <= NF; j++) if ($j == "main") { print $i; next }
          }' "$file" ;;
      *.sources)
        # Stanzas of Field: value lines, separated by blank lines; a line that starts with
        # a space continues the field before it; # lines are comments.
        awk -v suite="$suite" '
          function has(list, word,   n, a, k) {
            n = split(list, a)
            for (k = 1; k <= n; k++) if (a[k] == word) return 1
            return 0
          }
          function flush(   a) {
            if (has(f["types"], "deb") && has(f["suites"], suite) && has(f["components"], "main") &&
                tolower(f["enabled"]) != "no" && split(f["uris"], a) > 0) print a[1]
            split("", f); field = ""
          }
          /^#/ { next }
          /^[ \t]*$/ { flush(); next }
          /^[ \t]/ { if (field != "") f[field] = f[field] " " $0; next }
          index($0, ":") > 0 {
            field = tolower(substr($0, 1, index($0, ":") - 1))
            value = substr($0, index($0, ":") + 1)
            sub(/^[ \t]+/, "", value); sub(/[ \t]+$/, "", value)
            f[field] = value
          }
          END { flush() }' "$file" ;;
    esac
  done | sed -n 1p
}

# The Debian mirror that debootstrap and the image's apt use: SGALIGN_DEBIAN_MIRROR when set,
# else the apt sources' bookworm main source. The repository names no mirror of its own, so
# with neither there is no mirror: the message says which variable to set, and it fails.
debian_mirror() {
  local uri=${SGALIGN_DEBIAN_MIRROR:-}
  [ -n "$uri" ] || uri=$(apt_source_uri bookworm)
  if [ -z "$uri" ]; then
    echo "no Debian mirror: the apt sources in ${SGALIGN_APT_ROOT:-}/etc/apt have no bookworm" \
         "source with main; set SGALIGN_DEBIAN_MIRROR to the URL of a Debian archive mirror" >&2
    return 1
  fi
  echo "$uri"
}

# The same for the security archive (suite bookworm-security): SGALIGN_DEBIAN_SECURITY_MIRROR,
# else the apt sources' bookworm-security main source, else a failure. It is not derived from
# the main mirror: a mirror of the Debian archive need not carry the security archive.
debian_security_mirror() {
  local uri=${SGALIGN_DEBIAN_SECURITY_MIRROR:-}
  [ -n "$uri" ] || uri=$(apt_source_uri bookworm-security)
  if [ -z "$uri" ]; then
    echo "no Debian security mirror: the apt sources in ${SGALIGN_APT_ROOT:-}/etc/apt have no" \
         "bookworm-security source with main; set SGALIGN_DEBIAN_SECURITY_MIRROR to the URL" \
         "of a Debian security archive mirror" >&2
    return 1
  fi
  echo "$uri"
}

# Builds the minbase rootfs tarball at $1 (the same sources as the official slim image:
# bookworm, bookworm-updates, bookworm-security; apt caches and lists stripped).
base_rootfs_build() {
  local tarball=$1 mirror security rootfs
  # Both before anything is made, so that a missing mirror fails with its message only.
  mirror=$(debian_mirror) || return 1
  security=$(debian_security_mirror) || return 1
  rootfs=$(mktemp -d "${tarball}.rootfs.XXXXXX")
  echo "debootstrap --variant=minbase bookworm from $mirror"
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"${tarball}.log" 2>&1 ||
    { tail -n 20 "${tarball}.log"; rm -rf "$rootfs"; return 1; }
  rm -f "$rootfs/etc/apt/sources.list"
  cat >"$rootfs/etc/apt/sources.list.d/debian.sources" <<SRC
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/cache/apt/*.bin \
         "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/log/*.log "$rootfs"/var/log/apt/*
  tar --numeric-owner -C "$rootfs" -cf "${tarball}.tmp" .
  mv "${tarball}.tmp" "$tarball"
  rm -rf "$rootfs"
}

base_image_import() {
  local tag=$1 cache=${SGALIGN_DEPLOY_CACHE:?} max_age=${SGALIGN_BASE_MAX_AGE_DAYS:-14}
  local tarball=$cache/debian-bookworm-minbase.tar
  mkdir -p "$cache"
  if [ "${SGALIGN_REFRESH_BASE:-0}" = 1 ] || [ ! -s "$tarball" ] ||
     [ -n "$(find "$tarball" -mtime "+$max_age" 2>/dev/null)" ]; then
    base_rootfs_build "$tarball"
  else
    echo "base rootfs from cache: $tarball"
  fi
  podman import --quiet - "$tag" <"$tarball" >/dev/null
}
