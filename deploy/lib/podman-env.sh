# Sourced by deploy/podman-test.sh: podman configuration for machines without a container
# daemon, registry or systemd, and the local Debian 12 base image.
#
#   podman_configure DIR    writes DIR/containers.conf and exports CONTAINERS_CONF
#   debian_mirror           the Debian mirror named in the machine's apt sources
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

debian_mirror() {
  local uri
  uri=$( {
    grep -hsE '^[[:space:]]*URIs:' /etc/apt/sources.list.d/*.sources | awk '{for (i = 2; i <= NF; i++) print $i}'
    grep -hsE '^[[:space:]]*deb[[:space:]]' /etc/apt/sources.list /etc/apt/sources.list.d/*.list |
      awk '{for (i = 2; i <= NF; i++) if ($i ~ /^[a-z+]+:\/\//) { print $i; break }}'
  } | grep -E '/debian/?$' | head -n 1)
  echo "${uri:-http://deb.debian.org/debian}"
}

debian_security_mirror() {
  local uri
  uri=$( {
    grep -hsE '^[[:space:]]*URIs:' /etc/apt/sources.list.d/*.sources | awk '{for (i = 2; i <= NF; i++) print $i}'
    grep -hsE '^[[:space:]]*deb[[:space:]]' /etc/apt/sources.list /etc/apt/sources.list.d/*.list |
      awk '{for (i = 2; i <= NF; i++) if ($i ~ /^[a-z+]+:\/\//) { print $i; break }}'
  } | grep -E '/debian-security/?$' | head -n 1)
  echo "${uri:-http://deb.debian.org/debian-security}"
}

# Builds the minbase rootfs tarball at $1 (the same sources as the official slim image:
# bookworm, bookworm-updates, bookworm-security; apt caches and lists stripped).
base_rootfs_build() {
  local tarball=$1 mirror security rootfs
  mirror=$(debian_mirror)
  security=$(debian_security_mirror)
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
